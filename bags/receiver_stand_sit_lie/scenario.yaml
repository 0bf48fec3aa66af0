name: receiver_stand_sit_lie
description: 'One receiver 1 m in front of the robot: stands (0-12 s), sits down (transition 12-13.5 s), sits (13.5-25.5 s), lies down (25.5-27 s), lies (27-39 s). One hand-over per posture.'
spans:
- start: 0.0
  end: 12.0
  label: standing
- start: 12.0
  end: 13.5
  label: transition
- start: 13.5
  end: 25.5
  label: sitting
- start: 25.5
  end: 27.0
  label: transition
- start: 27.0
  end: 39.0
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
