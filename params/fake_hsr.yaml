# fake_hsr: the kinematic stand-in for the HSR-B (defaults shown).
fake_hsr:
  ros__parameters:
    rate_hz: 100.0            # /joint_states rate (Hz)
    state_rate_hz: 20.0       # <controller>/state rate (Hz)
    urdf_file: ""             # "" = the embedded urdf/hsrb.urdf
    tracking_lag: 0.0         # first-order tracking lag of every joint (s); 0 = ideal
    base_max_velocity: [0.2, 0.2, 0.5]   # odom_x, odom_y (m/s), odom_t (rad/s)
    command_latency: 0.0      # s between a trajectory's arrival and the controller acting on it
    joint_state_noise: 0.0    # std dev of the noise on published joint positions (m or rad)
    joint_state_drop_rate: 0.0  # share of /joint_states messages dropped, [0, 1]
    noise_seed: 1             # seed of the noise/drop generator
    service_mapping: enhanced # follow_joint_trajectory services: enhanced (rmw_fastrtps), cyclone, basic
    initial_pose:             # holding the object in front of the chest
      odom_x: 0.0
      odom_y: 0.0
      odom_t: 0.0
      arm_lift_joint: 0.05
      arm_flex_joint: -0.7
      arm_roll_joint: 0.0
      wrist_flex_joint: -0.87
      wrist_roll_joint: 0.0
      head_pan_joint: 0.0
      head_tilt_joint: -0.3
      hand_motor_joint: 0.0
