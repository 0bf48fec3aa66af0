# ROS4HRI scenario ros4hri_two_bodies: what the suite should make of this bag (src/perception/body_scenarios.rs)
name: ros4hri_two_bodies
description: a standing receiver at 1.2 m and a seated bystander at 2.3 m
receiver: r1
postures:
- standing
stature: 1.75
hand: null
duration: 30.0
