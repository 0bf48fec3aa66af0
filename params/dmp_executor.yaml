# dmp_executor: hand-over plan -> joint trajectories for the HSR (defaults shown).
dmp_executor:
  ros__parameters:
    control_period: 0.01      # s (the HSR controllers run at 100 Hz)
    # speed and separation monitoring (ISO/TS 15066): the hand may move at speed_far (m/s)
    # beyond separation_far (m) from the receiver (their body or the hand-over point), at
    # speed_near within separation_near, linearly in between
    speed_near: 0.15
    speed_far: 0.35
    separation_near: 0.25
    separation_far: 0.5
    receiver_radius: 0.2      # m around the receiver's detected position
    speed_change_rate: 1.0    # 1/s: how fast a slowed-down stretch changes its speed multiplier
    max_hand_acceleration: 0.8    # m/s² along a path
    velocity_margin: 0.9      # share of each joint velocity limit (and allowed hand speed) a plan may use
    workspace_min: [0.0, -0.8, 0.2]    # hand-over point box in base_footprint (m)
    workspace_max: [1.2, 0.8, 1.35]
    max_time_scale: 6.0       # refuse plans that the limits would make last longer than this x nominal
    keep_upright: true        # keep the held object upright
    arm_weights: [200.0, 5.0, 1.0, 1.0, 1.0]   # IK cost: lift, flex, roll, wrist_flex, wrist_roll
    base_weights: [200.0, 30.0, 5.0]           # IK cost: odom_x, odom_y, odom_t
    joint_state_timeout: 0.2  # s: stale joint states while moving -> hold
    context_timeout: 1.5      # s: receiver unknown/stale while moving -> hold (0 = off)
    goal_tolerance: 0.02      # m: hand this close to the hand-over point = done
    goal_time_tolerance: 2.0  # s after the planned duration before failing
    monitor_rate_hz: 20.0
    urdf_file: ""             # "" = the embedded urdf/hsrb.urdf
    use_robot_description: false  # true: kinematics from /robot_description (urdf_file ignored)
    command_mode: trajectory  # trajectory: whole plan at once; stream: rolling horizon
    horizon: 0.5              # s ahead each streamed command reaches (re-sent at monitor_rate_hz)
    stop_time: 0.2            # s to decelerate to rest on a stop (hold, cancel)
    max_tracking_error: 0.1   # m or rad between command and measurement -> hold
    command_interface: topic  # topic: <controller>/joint_trajectory; action: <controller>/follow_joint_trajectory
    service_mapping: enhanced # action services on DDS: enhanced (rmw_fastrtps), cyclone, basic
