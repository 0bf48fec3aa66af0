name: receiver_moving
description: 'A standing receiver walks towards the robot from (1.8, 0.4) m to about (1.1, 0.05) m over 12 s: the hand-over is re-planned as they move.'
spans:
- start: 0.0
  end: 12.0
  label: standing
receiver:
- 1.8
- 0.4
receiver_velocity:
- -0.06
- -0.03
rate_hz: 15.0
noise: 0.05
dropout: 0.03
clutter: false
seed: 15
start_ns: 1760000000000000000
occlusion: 0.03
bystanders: []
expected:
  postures:
  - standing
  plans:
  - standing
  min_plans: 3
  replay_rate: 1.0
  settle: 2.0
