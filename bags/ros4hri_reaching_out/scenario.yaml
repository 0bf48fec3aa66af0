# ROS4HRI scenario ros4hri_reaching_out: what the suite should make of this bag (src/perception/body_scenarios.rs)
name: ros4hri_reaching_out
description: an adult of 1.70 m stands and holds out their right hand 0.4 m toward the robot from 6 s
receiver: h1
postures:
- standing
stature: 1.7
hand:
- 0.8003467707630592
- 0.03334778211512747
- 1.02
duration: 30.0
