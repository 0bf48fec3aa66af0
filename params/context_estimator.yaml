# context_estimator: person detections -> receiver context (defaults shown).
# The method is documented in src/perception/estimation.rs.
context_estimator:
  ros__parameters:
    thread_priority: 0        # SCHED_FIFO priority 1-99 of the node's process (0 = normal scheduler); needs CAP_SYS_NICE or ulimit -r; ros2_control uses 50
    detections_2d_topic: /person_detections      # vision_msgs/msg/Detection2DArray
    detections_3d_topic: /person_detections_3d   # vision_msgs/msg/Detection3DArray
    context_topic: /handover/receiver_context    # hsr_handover_msgs/msg/ReceiverContext
    class_id: person          # only detections of this class count
    min_score: 0.3            # minimum hypothesis score
    use_2d: true
    use_3d: true              # with 3-D, the 3-D track defines the receiver (and its position)
    input: detections         # detections (the topics above) | ros4hri (REP 155 bodies) | both
    bodies_tracked_topic: /humans/bodies/tracked  # hri_msgs/msg/IdsList; per body <ns>/<id>/posture, frames on /tf
    ros4hri:                  # how REP 155 input counts (input: ros4hri or both)
      posture_confidence: 0.8 # probability given to a body's stated posture (BodyPosture)
      posture_weight: 0.5     # one second of BodyPosture against one of boxes
      max_frame_age: 0.5      # s: an older body_<id> / head_<id> frame is not used
      eye_height_fraction: 0.936  # standing eye height / stature: stature = head_<id> height / this
      reach_out: 0.25         # m: a wrist (l_wrist_<id>, r_wrist_<id>) this far ahead of body_<id> toward the robot is held out...
      reach_out_dwell: 0.3    # s: ...when held this long
    robot_frame: base_footprint   # frame of the 3-D detections and the receiver position
    thresholds:               # kappa = height / width (spec §2): each posture from its value
      standing: 1.65          # up to the next higher one
      sitting: 0.6
      lying: 0.0
      max_ratio: 5.0          # above: implausible for a whole person (unknown)
    filter:
      time_constant: 0.3      # s, forgetting of the evidence average
      switch_support: 0.6     # share of recent evidence a new posture needs...
      switch_margin: 0.2      # ...its lead over the reported one...
      switch_dwell: 0.1       # ...held for this long (s)
      kappa_hysteresis: 0.04  # relative widening of the reported posture's kappa interval
      kappa_noise: 0.05       # relative noise of a measured kappa (soft votes)
      stale_timeout: 1.0      # s without seeing the receiver -> lost, posture unknown
      disagreement_timeout: 1.0   # s of confident 2-D/3-D disagreement -> unknown
      trend_window: 0.8       # s, fit of ln(kappa)'s trend (0 = no pass-through gate)
      pass_through_slope: 0.8 # 1/s: sitting is not reported while ln(kappa) still heads past it
    evidence:
      truncated_weight: 0.5   # weight of an image box cut by the image border
      border_margin: 2.0      # px: a box side this close to the border is cut
      occlusion_drop: 0.25    # sudden relative shrink that marks a box as occluded
      occluded_weight: 0.2    # weight of an occluded box
      size_window: 0.5        # s, window of the receiver's median box size
    camera:
      image_width: 640.0      # px (0 = unknown: no border check)
      image_height: 480.0
      frame: ''               # expected frame of the image detections ('' = any)
    tracking:
      reacquire_after: 0.5    # s the receiver may be out of view before another is chosen
      association_gate: 0.6   # m: same person if within this of the last position (no ids)
      min_iou: 0.3            # image boxes: same person if overlapping this much (no ids)
      max_receiver_distance: 3.0  # m: farther people are not receivers
    publish_rate_hz: 5.0      # periodic publication (also on every change)
    fragility: 0.0            # object/situation in [0, 1] (operator's setting)
    counter_present: false
