# Training config of `handover train` (not a ROS node): model-based C-REPS for the
# hand-over policy. Units: metres, seconds. See src/learning/training.rs, src/learning/rewards.rs.
seed: 3                       # of seeds 1-4 (all within 0.4 cm), the one on every duration target
iterations: 45                # x samples_per_iteration = learning roll-outs (1,800)
samples_per_iteration: 40
threads: 2                    # roll-outs in parallel (results do not depend on it)
creps:
  epsilon: 1.0                # KL bound
  min_eta: 1.0e-8
  ridge: 1.0e-4               # relative, pulls toward the previous policy
  reuse_iterations: 3         # importance-weighted re-use of the last 3 iterations
  covariance_prior: 30.0      # pseudo-samples of the previous Sigma
  max_dual_iterations: 100
policy:
  # phi(c) = [standing, sitting, lying, receiver_x, receiver_y, fragility, counter]
  features: posture_affine
  # dw: lifts of the shape (m) over basis functions 0-9, 10-25, 26-40 (the first window
  # lets the hand rise early: the robot's start pose holds the object just below the height
  # a counter in front of a lying receiver must be cleared at)
  outputs: [goal_x, goal_y, goal_z, tau, dw_z_0-9, dw_z_10-25, dw_z_26-40]
  # start: spec §2's context-unaware hand-over point, a slow DMP, the demonstrated shape
  initial_mean: [0.5, 0.078, 0.8, 4.0, 0.0, 0.0, 0.0]
  initial_std: [0.1, 0.1, 0.1, 2.0, 0.05, 0.05, 0.05]
  # structure of A (which context entries each output may use): the hand-over point
  # depends on who and where the receiver is, the speed also on the object's fragility,
  # the shape (lift over the counter) on the counter
  depends_on:
    goal_: [posture, receiver_x, receiver_y]
    tau: [posture, receiver_x, receiver_y, fragility]
    dw_: [posture, counter]
robot:
  # the executor's params (limits, speed and separation monitoring, carry pose): the
  # rehearsal plans with them and starts at the carry pose, so the policy predicts what
  # dmp_executor does. A test fails if the shipped policy was trained with other ones.
  executor_params: ../dmp_executor.yaml
  # IK position tolerance of the rehearsed executor (m; null = dmp_executor's own default,
  # so the rehearsal predicts exactly what the executor does).
  ik_position_tolerance: null
  path_dt: 0.02               # s, Cartesian path sampling for PWTD / DLJ / clearance
contexts:
  receiver_x: [0.9, 1.2]      # m, base_footprint, uniform
  receiver_y: [-0.1, 0.25]
  counter_probability: 0.5
  training_receiver: [1.0, 0.078]   # spec §2's training receiver
targets:
  # preferred hand-over point = (receiver_x - reach, receiver_y, height); duration = s from
  # the carry pose to the hand-over point (within the executor's goal tolerance)
  standing: {reach: 0.6, height: 1.0, duration: 2.5}
  sitting: {reach: 0.5, height: 0.7, duration: 3.0}
  lying: {reach: 0.3, height: 0.7, duration: 3.5}
  fragility_extra_duration: 3.0     # s added at fragility 1 (fragile/full object, frail receiver)
  # counter box x in [receiver_x - near, receiver_x - far], top height, clearance above it
  counter: {near: 0.45, far: 0.32, top: 0.62, clearance: 0.05}
rewards:                      # R = -sum(weight * cost); costs in src/learning/rewards.rs
  position: 1.0               # per cm^2 of hand-over position error
  shape: 0.5                  # per cm^2 of PWTD to the demonstrated shape
  jerk: 1.0                   # per unit of DLJ below the demonstrated shape's
  clearance: 10.0             # per cm^2 of path inside counter box + clearance
  duration: 4.0               # per (10 %)^2 of duration error
  speed_limit: 1.0            # per (10 %)^2 of executor slow-down for its limits
  refused: 1000.0             # plan refused (unreachable, joint limit, workspace, too slow): worse than any plan the robot runs
