# context_estimator: person detections -> receiver context (defaults shown).
context_estimator:
  ros__parameters:
    class_id: person          # only detections of this class count
    min_score: 0.3            # minimum hypothesis score
    thresholds:               # kappa = height / width (spec §2)
      lying_below: 0.6
      standing_from: 1.65
      max_ratio: 5.0
    filter_window: 7          # frames in the majority vote (per source: 2-D, 3-D)
    switch_fraction: 0.7      # share of the window a new posture needs
    stale_timeout: 1.0        # s without detections -> posture unknown
    publish_rate_hz: 5.0      # periodic publication (also on every change)
    robot_frame: base_footprint
    fragility: 0.0            # object/situation in [0, 1] (operator's setting)
    counter_present: false
    use_2d: true
    use_3d: true
