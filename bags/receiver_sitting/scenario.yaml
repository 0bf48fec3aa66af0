name: receiver_sitting
description: A receiver sitting 1.0 m in front of the robot for 10 s. One hand-over for a sitting receiver.
spans:
- start: 0.0
  end: 10.0
  label: sitting
receiver:
- 1.0
- 0.0
receiver_velocity:
- 0.0
- 0.0
rate_hz: 15.0
noise: 0.05
dropout: 0.03
clutter: false
seed: 12
start_ns: 1760000000000000000
occlusion: 0.03
bystanders: []
expected:
  postures:
  - sitting
  plans:
  - sitting
  min_plans: 1
  replay_rate: 2.0
  settle: 2.0
