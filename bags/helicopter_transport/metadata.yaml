rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    vib_smoother.config: helicopter_slung_load
    vib_smoother.description: helicopter carrying a load 36 m
  duration:
    nanoseconds: 39950000000
  files:
  - duration:
      nanoseconds: 39950000000
    message_count: 1200
    path: helicopter_transport.mcap
    starting_time:
      nanoseconds_since_epoch: 1700000000000000000
  message_count: 1200
  relative_file_paths:
  - helicopter_transport.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 400
    topic_metadata:
      name: /cable_length
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 800
    topic_metadata:
      name: /cmd_vel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/Twist
      type_description_hash: 
        RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a
  version: 9
