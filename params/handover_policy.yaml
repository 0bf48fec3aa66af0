# handover_policy: receiver context + hand-over task -> hand-over plan (defaults shown).
handover_policy:
  ros__parameters:
    thread_priority: 0        # SCHED_FIFO priority 1-99 of the node's process (0 = normal scheduler); needs CAP_SYS_NICE or ulimit -r; ros2_control uses 50
    policy_file: ""           # "" = the shipped params/models/handover_policy.yaml (install share dir or source tree)
    replan_distance: 0.15     # re-plan when the receiver moved more than this (m)
    min_confidence: 0.5       # ignore less confident posture estimates
    plan_without_task: false  # true: plan for every context, not only for an active hand-over goal
    exploration: 0.0          # 0 = the policy's mean; up to 1 = draws from its full Sigma (each goal one draw, in its plan and episode)
    exploration_box: 0.05     # m: a draw keeps the hand-over point within this of the mean's
    exploration_seed: 1       # seed of the draws
    meet_hand: true           # a receiver holding out their hand (context reaching_out) is met there, not at the policy's point
    meet_hand_max_shift: 0.4  # m: ...at most this far from the policy's point
