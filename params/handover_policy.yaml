# Hand-over policy used by handover_policy: omega = a + A phi(c).
# Hand-set first version (C-REPS training replaces it): the hand-over position for each
# posture is the original work's target (spec §2) for a receiver at (1.0, 0.078) in
# base_footprint, moved with the receiver; tau grows with the object's fragility.
# phi(c) = [standing, sitting, lying, receiver_x, receiver_y, fragility, counter]
frame: base_footprint
features: posture_affine
outputs: [goal_x, goal_y, goal_z, tau]
a: [0.0, 0.0, 0.0, 0.0]
A:
  #  standing sitting lying  rx   ry   frag  counter
  - [-0.6,   -0.5,  -0.3,  1.0, 0.0, 0.0,  0.0]   # goal_x (m): posture target + (rx - 1.0)
  - [ 0.0,    0.0,   0.0,  0.0, 1.0, 0.0,  0.0]   # goal_y (m): follows the receiver
  - [ 1.0,    0.7,   0.7,  0.0, 0.0, 0.0,  0.0]   # goal_z (m): standing high, seated/lying low
  - [ 2.0,    2.0,   2.5,  0.0, 0.0, 1.5,  0.0]   # tau (s): slower for lying and fragile
dmp: handover_dmp.yaml
provenance:
  method: hand-set from the original work's targets (spec §2)
