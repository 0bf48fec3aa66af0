# A population of receivers with their own preferences, for testing the suite's learning
# from its hand-overs (fake_hsr receivers_file, handover simulate/demo --receivers). Their
# preferred points differ from the thesis targets (standing (0.4, 0.078, 1.0), sitting (0.5,
# 0.078, 0.7), lying (0.7, 0.078, 0.7) m for a receiver 1 m ahead) by 13-16 cm: a taller
# adult, a shorter person seated, someone lying who likes the object nearer to the robot.
# Format: src/robot/population.rs. The learning loop's tests were tuned on this one.
receivers:
  - name: tall_adult
    posture: standing
    height: 1.92
    position: [1.0, 0.078]
    preferred: {toward_robot: 0.55, sideways: 0.0, height: 1.15}
    reach_time: {base: 0.3, per_m: 4.0}
    max_distance: 0.3
  - name: short_sitter
    posture: sitting
    height: 1.5
    position: [1.05, 0.0]
    preferred: {toward_robot: 0.45, sideways: 0.0, height: 0.58}
    reach_time: {base: 0.3, per_m: 4.0}
    max_distance: 0.3
  - name: in_bed_likes_it_near
    posture: lying
    height: 1.75
    position: [1.0, 0.15]
    preferred: {toward_robot: 0.42, sideways: 0.05, height: 0.75}
    reach_time: {base: 0.3, per_m: 4.0}
    max_distance: 0.3
