name: receiver_lying
description: A receiver lying (bed) 1.3 m in front of the robot for 10 s. One hand-over for a lying receiver.
spans:
- start: 0.0
  end: 10.0
  label: lying
receiver:
- 1.3
- 0.078
receiver_velocity:
- 0.0
- 0.0
rate_hz: 15.0
noise: 0.05
dropout: 0.03
clutter: false
seed: 13
start_ns: 1760000000000000000
occlusion: 0.03
bystanders: []
expected:
  postures:
  - lying
  plans:
  - lying
  min_plans: 1
  replay_rate: 2.0
  settle: 2.0
