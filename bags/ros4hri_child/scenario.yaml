# ROS4HRI scenario ros4hri_child: what the suite should make of this bag (src/perception/body_scenarios.rs)
name: ros4hri_child
description: a child of 1.20 m stands, sits on a low chair, stands again
receiver: c1
postures:
- standing
- sitting
- standing
stature: 1.2
hand: null
duration: 45.0
