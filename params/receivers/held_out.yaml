# A second population no test was tuned on (see preferences.yaml): a child, a person in a
# wheelchair, and someone in bed who likes the object farther out, 11-16 cm from the thesis
# targets, with other reach times.
receivers:
  - name: child
    posture: standing
    height: 1.25
    position: [1.1, 0.1]
    preferred: {toward_robot: 0.52, sideways: -0.04, height: 0.86}
    reach_time: {base: 0.4, per_m: 5.0}
    max_distance: 0.3
  - name: wheelchair
    posture: sitting
    height: 1.7
    position: [0.95, -0.05]
    preferred: {toward_robot: 0.55, sideways: 0.03, height: 0.82}
    reach_time: {base: 0.35, per_m: 3.0}
    max_distance: 0.3
  - name: in_bed_likes_it_far
    posture: lying
    height: 1.65
    position: [1.15, 0.2]
    preferred: {toward_robot: 0.2, sideways: 0.0, height: 0.64}
    reach_time: {base: 0.3, per_m: 4.5}
    max_distance: 0.3
