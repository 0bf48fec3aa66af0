name: posture_change_during_handover
description: 'The receiver stands (0-4 s), sits down while the robot is handing over (transition 4-5.5 s) and sits (5.5-14 s): the standing hand-over is replaced by a sitting one.'
spans:
- start: 0.0
  end: 4.0
  label: standing
- start: 4.0
  end: 5.5
  label: transition
- start: 5.5
  end: 14.0
  label: sitting
receiver:
- 1.0
- 0.078
receiver_velocity:
- 0.0
- 0.0
rate_hz: 15.0
noise: 0.05
dropout: 0.03
clutter: false
seed: 14
start_ns: 1760000000000000000
occlusion: 0.03
bystanders: []
expected:
  postures:
  - standing
  - sitting
  plans:
  - standing
  - sitting
  min_plans: 1
  replay_rate: 1.0
  settle: 2.0
