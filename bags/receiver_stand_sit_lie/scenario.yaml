name: receiver_stand_sit_lie
description: 'One receiver 1 m in front of the robot: stands (0-20 s), sits down (transition 20-21.5 s), sits (21.5-36.5 s), lies down (36.5-38 s), lies (38-50 s). One hand-over per posture (each span is longer than its hand-over at the 0.15 m/s hand speed limit).'
spans:
- start: 0.0
  end: 20.0
  label: standing
- start: 20.0
  end: 21.5
  label: transition
- start: 21.5
  end: 36.5
  label: sitting
- start: 36.5
  end: 38.0
  label: transition
- start: 38.0
  end: 50.0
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
