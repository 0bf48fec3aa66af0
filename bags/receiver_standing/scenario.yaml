name: receiver_standing
description: A receiver standing 1.1 m in front of the robot for 10 s (image boxes cut by the frame, occlusions, dropped frames). One hand-over for a standing receiver.
spans:
- start: 0.0
  end: 10.0
  label: standing
receiver:
- 1.1
- 0.1
receiver_velocity:
- 0.0
- 0.0
rate_hz: 15.0
noise: 0.05
dropout: 0.03
clutter: false
seed: 11
start_ns: 1760000000000000000
occlusion: 0.03
bystanders: []
expected:
  postures:
  - standing
  plans:
  - standing
  min_plans: 1
  replay_rate: 2.0
  settle: 2.0
