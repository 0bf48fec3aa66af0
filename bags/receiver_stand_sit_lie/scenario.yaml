name: receiver_stand_sit_lie
description: 'One receiver 1 m in front of the robot: stands (0-15 s), sits down (transition 15-16.5 s), sits (16.5-31.5 s), lies down (31.5-33 s), lies (33-45 s). One hand-over per posture.'
spans:
- start: 0.0
  end: 15.0
  label: standing
- start: 15.0
  end: 16.5
  label: transition
- start: 16.5
  end: 31.5
  label: sitting
- start: 31.5
  end: 33.0
  label: transition
- start: 33.0
  end: 45.0
  label: lying
receiver:
- 1.0
- 0.078
receiver_velocity:
- 0.0
- 0.0
rate_hz: 15.0
noise: 0.03
dropout: 0.02
clutter: false
seed: 7
start_ns: 1760000000000000000
occlusion: 0.0
bystanders: []
expected:
  postures:
  - standing
  - sitting
  - lying
  plans:
  - standing
  - sitting
  - lying
  min_plans: 3
  replay_rate: 1.0
  settle: 25.0
