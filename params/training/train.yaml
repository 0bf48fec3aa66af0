# Training config of `handover train` (not a ROS node): model-based C-REPS for the
# hand-over policy. Units: metres, seconds. See src/learning/training.rs, src/learning/rewards.rs.
seed: 1                       # of seeds 1-4 (all within 0.6 cm), the one on every held-out duration target
iterations: 45                # x samples_per_iteration = learning roll-outs (4,500)
samples_per_iteration: 100   # 13 body-aware features need them: at 40 the weighted fit stalls 7 cm off
threads: 2                    # roll-outs in parallel (results do not depend on it)
creps:
  epsilon: 1.0                # KL bound
  min_eta: 1.0e-8
  ridge: 1.0e-4               # relative, pulls toward the previous policy
  reuse_iterations: 3         # importance-weighted re-use of the last 3 iterations
  covariance_prior: 30.0      # pseudo-samples of the previous Sigma
  max_dual_iterations: 100
policy:
  # phi(c) = [standing, sitting, lying, receiver_x, receiver_y, fragility, counter] and, per
  # posture, the receiver's stature and head height as deviations from the 1.7 m adult's
  features: posture_body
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
  # (and on their body: the point's height, and the time to get there)
  depends_on:
    goal_: [posture, receiver_x, receiver_y, posture*stature, posture*head_height]
    tau: [posture, receiver_x, receiver_y, fragility, posture*stature, posture*head_height]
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
  body:                       # receivers of every size (src/perception/anthropometry.rs)
    stature: [1.0, 2.0]       # m, a child to a tall adult
    seat: [0.38, 0.50]        # m, a low chair to a wheelchair
    bed: [0.45, 0.70]         # m
targets:
  # preferred hand-over point = (receiver_x - reach, receiver_y, height); duration = s from
  # the carry pose to the hand-over point (within the executor's goal tolerance). The
  # heights are the 1.7 m adult's (on a 0.45 m chair, a 0.6 m bed) and follow the body:
  # 0.588 S standing, seat + 0.147 S seated, bed + 0.1 m lying
  follow_body: true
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
