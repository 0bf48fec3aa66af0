# ROS4HRI scenario ros4hri_wheelchair: what the suite should make of this bag (src/perception/body_scenarios.rs)
name: ros4hri_wheelchair
description: a wheelchair user (seat 0.50 m, stature 1.65 m) seated throughout
receiver: w1
postures:
- sitting
stature: null
hand: null
duration: 40.0
