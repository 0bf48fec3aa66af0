# ROS4HRI scenario ros4hri_lost_and_found: what the suite should make of this bag (src/perception/body_scenarios.rs)
name: ros4hri_lost_and_found
description: a seated receiver leaves the detector's view for 5 s and comes back, same id
receiver: l1
postures:
- sitting
- unknown
- sitting
stature: null
hand: null
duration: 35.0
