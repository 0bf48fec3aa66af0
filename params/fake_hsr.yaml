# fake_hsr: the kinematic stand-in for the HSR-B (defaults shown).
fake_hsr:
  ros__parameters:
    thread_priority: 0        # SCHED_FIFO priority 1-99 of the node's process (0 = normal scheduler); needs CAP_SYS_NICE or ulimit -r; ros2_control uses 50
    rate_hz: 100.0            # /joint_states and wrist_wrench/raw rate (Hz)
    state_rate_hz: 20.0       # <controller>/state rate (Hz)
    tf_rate_hz: 50.0          # /tf rate (Hz, <= rate_hz); 0 = no /tf nor /tf_static (a robot_state_publisher runs)
    urdf_file: ""             # "" = the embedded urdf/hsrb.urdf
    world_file: ""            # boxes and cylinders in odom (src/robot/world.rs); "" = an empty room
    scan_rate_hz: 20.0        # /scan, the base laser ray-cast in the world (721 beams, +-2.1 rad); 0 = none
    tracking_lag: 0.0         # first-order tracking lag of every joint (s); 0 = ideal
    base_max_velocity: [0.2, 0.2, 0.5]   # odom_x, odom_y (m/s), odom_t (rad/s)
    command_latency: 0.0      # s between a trajectory's arrival and the controller acting on it
    joint_state_noise: 0.0    # std dev of the noise on published joint positions (m or rad)
    joint_state_drop_rate: 0.0  # share of /joint_states messages dropped, [0, 1]
    joint_state_delay: 0.0      # s: each /joint_states message is late by up to this (so also reordered), [0, 1]
    joint_state_duplicate_rate: 0.0  # share of /joint_states messages published twice, [0, 1]
    noise_seed: 1             # seed of the noise/drop generator
    service_mapping: enhanced # follow_joint_trajectory services: enhanced (rmw_fastrtps), cyclone, basic
    initial_pose:             # the carry pose (object in front of the chest); or a name: carry, go, neutral (hsrb_interface's move_to_go / move_to_neutral)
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
    object:                   # the object in the gripper
      mass: 0.3               # kg
      in_gripper: true        # holds one at the start (closing the empty gripper loads the next)
      release_aperture: 0.4   # rad of hand_motor_joint above which it leaves the gripper
    wrist:                    # wrist_wrench/raw, frame wrist_ft_sensor_frame
      bias: [0.8, -0.5, 2.0]  # N
      noise: 0.5              # N per axis
    receiver:                 # the simulated person who takes the object
      behaviour: takes        # takes, never_pulls, grabs_early, bumps
      position: []            # [x, y] in odom; [] = the nearest person of detections_topic
      detections_topic: /person_detections_3d
      reach: 0.65             # m (horizontal): takes the object presented within this
      early_reach: 0.8        # m: grabs_early grabs it on the way within this
      reaction_time: 0.4      # s from presented to the grasp
      pull_force: 5.0         # N
      pull_rise: 0.1          # s
      bump_force: 8.0         # N (bumps: a 50 ms push toward the robot, then takes)
      bump_duration: 0.05     # s
      receivers_file: ""      # a population (params/receivers/*.yaml): the receiver is its
      name: ""                # member `name` ("" = the first), with their preferred point
