# ROS4HRI scenario ros4hri_tall_adult: what the suite should make of this bag (src/perception/body_scenarios.rs)
name: ros4hri_tall_adult
description: an adult of 1.95 m stands, then lies down on a bed
receiver: t1
postures:
- standing
- lying
stature: 1.95
hand: null
duration: 40.0
