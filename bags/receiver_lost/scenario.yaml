name: receiver_lost
description: 'The receiver stands (0-4 s), then walks out of view mid-hand-over (nobody there from 4 s; a bystander 3.6 m away stays in view). The suite may take its stale timeout (1 s: the transition span 4-5 s) to call the receiver lost; then the posture is unknown and the arm holds.'
spans:
- start: 0.0
  end: 4.0
  label: standing
- start: 4.0
  end: 5.0
  label: transition
- start: 5.0
  end: 10.0
  label: absent
receiver:
- 1.0
- 0.078
receiver_velocity:
- 0.0
- 0.0
rate_hz: 15.0
noise: 0.05
dropout: 0.03
clutter: true
seed: 16
start_ns: 1760000000000000000
occlusion: 0.03
bystanders: []
expected:
  postures:
  - standing
  - unknown
  plans:
  - standing
  min_plans: 1
  replay_rate: 1.0
  settle: 1.0
