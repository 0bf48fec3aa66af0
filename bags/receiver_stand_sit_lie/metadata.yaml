rosbag2_bagfile_information:
  version: 5
  storage_identifier: mcap
  duration:
    nanoseconds: 49933333333
  starting_time:
    nanoseconds_since_epoch: 1760000000000000000
  message_count: 1468
  topics_with_message_count:
  - topic_metadata:
      name: /person_detections
      type: vision_msgs/msg/Detection2DArray
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: 1
          depth: 5
          reliability: 2
          durability: 2
          deadline:
            sec: 2147483647
            nsec: 4294967295
          lifespan:
            sec: 2147483647
            nsec: 4294967295
          liveliness: 1
          liveliness_lease_duration:
            sec: 2147483647
            nsec: 4294967295
          avoid_ros_namespace_conventions: false
    message_count: 734
  - topic_metadata:
      name: /person_detections_3d
      type: vision_msgs/msg/Detection3DArray
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: 1
          depth: 5
          reliability: 2
          durability: 2
          deadline:
            sec: 2147483647
            nsec: 4294967295
          lifespan:
            sec: 2147483647
            nsec: 4294967295
          liveliness: 1
          liveliness_lease_duration:
            sec: 2147483647
            nsec: 4294967295
          avoid_ros_namespace_conventions: false
    message_count: 734
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - receiver_stand_sit_lie_0.mcap
  files:
  - path: receiver_stand_sit_lie_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1760000000000000000
    duration:
      nanoseconds: 49933333333
    message_count: 1468
