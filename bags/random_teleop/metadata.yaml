rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    vib_smoother.config: bridge_crane
    vib_smoother.description: random teleoperation with pauses
  duration:
    nanoseconds: 89950000000
  files:
  - duration:
      nanoseconds: 89950000000
    message_count: 2700
    path: random_teleop.mcap
    starting_time:
      nanoseconds_since_epoch: 1700000000000000000
  message_count: 2700
  relative_file_paths:
  - random_teleop.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 900
    topic_metadata:
      name: /cable_length
      offered_qos_profiles: []
      serialization_format: cdr
      type: std_msgs/msg/Float64
      type_description_hash: 
        RIHS01_705ba9c3d1a09df43737eb67095534de36fd426c0587779bda2bc51fe790182a
  - message_count: 1800
    topic_metadata:
      name: /cmd_vel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/Twist
      type_description_hash: 
        RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a
  version: 9
