# dmp_executor: serves the ExecuteHandover action and runs each hand-over on the HSR
# (defaults shown). Which parameters can change while the node runs: see the README.
dmp_executor:
  ros__parameters:
    thread_priority: 0        # SCHED_FIFO priority 1-99 of the node's process (0 = normal scheduler); needs CAP_SYS_NICE or ulimit -r; ros2_control uses 50
    action_name: /handover/execute   # hsr_handover_msgs/action/ExecuteHandover
    auto_start: false         # true: start a hand-over by itself whenever a receiver is seen (old behaviour)
    control_period: 0.01      # s (the HSR controllers run at 100 Hz)
    carry_pose: [0.05, -0.7, 0.0, -0.87, 0.0]   # retreat here: arm_lift, arm_flex, arm_roll, wrist_flex, wrist_roll
    object_mass: 0.3          # kg, for the release detector unless the goal gives one
    receiver_timeout: 30.0    # s to wait for a receiver (a goal's 0 = this)
    pull_timeout: 20.0        # s to present and wait for the pull (a goal's 0 = this)
    # speed and separation monitoring (ISO/TS 15066): the hand may move at `far` (m/s)
    # beyond separation_far (m) from the receiver (their body or the hand-over point), at
    # `near` within separation_near, linearly in between
    speed:
      near: 0.15
      far: 0.35
      separation_near: 0.25
      separation_far: 0.5
      receiver_radius: 0.2    # m around the receiver's detected position
      change_rate: 1.0        # 1/s: how fast a slowed-down stretch changes its speed multiplier
      max_acceleration: 0.8   # m/s² of the hand along a path
    velocity_margin: 0.9      # share of each joint velocity limit (and allowed hand speed) a plan may use
    workspace_min: [0.0, -0.8, 0.2]    # hand-over point box in base_footprint (m)
    workspace_max: [1.2, 0.8, 1.35]
    max_time_scale: 6.0       # refuse plans the limits would make last longer than this x nominal
    keep_upright: true        # keep the held object upright
    arm_weights: [200.0, 5.0, 1.0, 1.0, 1.0]   # IK cost: lift, flex, roll, wrist_flex, wrist_roll
    base_weights: [200.0, 30.0, 5.0]           # IK cost: odom_x, odom_y, odom_t
    joint_state_timeout: 0.2  # s: stale joint states -> stop, ABORTED
    context_timeout: 1.5      # s: receiver unknown/stale while approaching or presenting -> retreat (0 = off)
    wrench_timeout: 0.5       # s: stale wrist force while holding the object for a receiver -> retreat
    goal_tolerance: 0.02      # m: hand this close to the hand-over point = presenting
    goal_time_tolerance: 2.0  # s after the planned duration before failing
    monitor_rate_hz: 20.0     # monitoring, feedback, streaming
    urdf_file: ""             # "" = the embedded urdf/hsrb.urdf
    use_robot_description: false  # true: kinematics from /robot_description (urdf_file ignored)
    command_mode: stream      # stream: a rolling horizon (a dead executor stops the arm within it); trajectory: the whole plan at once (the controller runs it to the end)
    horizon: 0.5              # s ahead each streamed command reaches (re-sent at monitor_rate_hz)
    stop_time: 0.2            # s to decelerate to rest on a stop
    max_tracking_error: 0.1   # m or rad between command and measurement -> stop
    command_interface: topic  # topic: <controller>/joint_trajectory; action: <controller>/follow_joint_trajectory
    service_mapping: enhanced # action services on DDS: enhanced (rmw_fastrtps), cyclone, basic
    plan_source: handover_policy  # execute /handover/plan only from this node (relative to this node's namespace, or /ns/name); '' = any
    release:                  # the release detector (src/handover/release.rs)
      detector: pull          # pull (the suite's) or cusum_fz (the original work's one-axis CUSUM)
      drift: 0.75             # N: residual below max(drift, noise_factor x sigma) is no change
      noise_factor: 2.5
      clip: 4.0               # N: a sample adds at most this (a 50 ms bump does not fire)
      threshold: 0.18         # N s: the sequential test fires here
      baseline_window: 0.3    # s after a goal: only learning the wrist force at rest
      adapt_below: 0.5        # the payload model keeps learning while the statistic is below this share of the threshold
      sensor_noise: 0.5       # N per axis, until measured
      mass_std: 0.5           # kg prior uncertainty of the object's mass
      bias_std: 10.0          # N prior uncertainty of the sensor bias
      memory: 3.0             # s forgetting of the payload model
      confirm_time: 0.2       # s the gripper must be measured open before the retreat
      timeout: 3.0            # s for the gripper to open
    base:                     # the base kept clear of the laser's returns on /scan
      footprint_radius: 0.215 # m: the HSR-B is a 430 mm circle
      margin: 0.1             # m the footprint keeps from every return along a planned path
      scan_timeout: 0.5       # s: an older scan while the base moves stops it; 0 = no laser (unchecked)
      scan_beams: 721         # beams a scan must have (0 = any)
    arm:                      # the arm kept clear of the robot itself, the known furniture and the receiver (src/motion/collision.rs)
      margin: 0.05            # m the arm keeps from the scene and the receiver's body along a planned path
      self_margin: 0.005      # m the arm keeps from the robot's own base, torso and head
      receiver_exempt: 0.25   # m: within this of the hand-over point the hand and wrist may come nearer the receiver
      scene_file: ""          # known furniture (a world file: boxes and cylinders in odom); "" = none
    gripper:                  # hand_motor_joint
      open: 1.24              # rad, the URDF's upper limit
      open_time: 1.3          # s (the URDF's 1 rad/s)
      holding_max: 0.6        # rad: above this the gripper holds nothing
