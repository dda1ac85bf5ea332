rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    vib_smoother.config: sloshing_tank
    vib_smoother.description: a liquid tank moved 0.8 m and back
  duration:
    nanoseconds: 19950000000
  files:
  - duration:
      nanoseconds: 19950000000
    message_count: 400
    path: tank_transfer.mcap
    starting_time:
      nanoseconds_since_epoch: 1700000000000000000
  message_count: 400
  relative_file_paths:
  - tank_transfer.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 400
    topic_metadata:
      name: /cmd_vel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/Twist
      type_description_hash: 
        RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a
  version: 9
