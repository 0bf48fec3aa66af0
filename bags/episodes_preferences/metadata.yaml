rosbag2_bagfile_information:
  version: 5
  storage_identifier: mcap
  duration:
    nanoseconds: 59000000000
  starting_time:
    nanoseconds_since_epoch: 9650000000
  message_count: 60
  topics_with_message_count:
  - topic_metadata:
      name: /handover/episodes
      type: hsr_handover_msgs/msg/HandoverEpisode
      serialization_format: cdr
      offered_qos_profiles: |-
        - history: 1
          depth: 100
          reliability: 1
          durability: 1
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
    message_count: 60
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - episodes_preferences_0.mcap
  files:
  - path: episodes_preferences_0.mcap
    starting_time:
      nanoseconds_since_epoch: 9650000000
    duration:
      nanoseconds: 59000000000
    message_count: 60
