rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    vib_smoother.config: pendulum_sloshing
    vib_smoother.description: a crane-hung liquid container moved 4 m
  duration:
    nanoseconds: 24950000000
  files:
  - duration:
      nanoseconds: 24950000000
    message_count: 500
    path: container_crane.mcap
    starting_time:
      nanoseconds_since_epoch: 1700000000000000000
  message_count: 500
  relative_file_paths:
  - container_crane.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 500
    topic_metadata:
      name: /cmd_vel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/Twist
      type_description_hash: 
        RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a
  version: 9
