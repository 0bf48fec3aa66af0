# dmp_executor: hand-over plan -> joint trajectories for the HSR (defaults shown).
dmp_executor:
  ros__parameters:
    control_period: 0.01      # s (the HSR controllers run at 100 Hz)
    ee_speed_limit: 0.15      # max hand speed near the receiver (m/s)
    velocity_margin: 0.9      # share of each joint velocity limit a plan may use
    workspace_min: [0.0, -0.8, 0.2]    # hand-over point box in base_footprint (m)
    workspace_max: [1.2, 0.8, 1.35]
    max_time_scale: 6.0       # refuse plans that need more slow-down than this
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
