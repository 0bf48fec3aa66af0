name: detections_with_clutter
description: 'A sitting receiver 1.2 m away with a standing bystander at (1.9, 0.9) m, a passer-by walking between them and the robot (3-6 s), a chair, more occlusions and dropped frames: the receiver stays the one sitting.'
spans:
- start: 0.0
  end: 8.0
  label: sitting
receiver:
- 1.2
- -0.1
receiver_velocity:
- 0.0
- 0.0
rate_hz: 15.0
noise: 0.05
dropout: 0.06
clutter: true
seed: 17
start_ns: 1760000000000000000
occlusion: 0.08
bystanders:
- id: '4'
  label: standing
  position:
  - 1.9
  - 0.9
  velocity:
  - 0.0
  - 0.0
  from: 0.0
  until: 8.0
- id: '5'
  label: standing
  position:
  - 0.8
  - 1.5
  velocity:
  - 0.0
  - -1.0
  from: 3.0
  until: 6.0
expected:
  postures:
  - sitting
  plans:
  - sitting
  min_plans: 1
  replay_rate: 2.0
  settle: 2.0
