rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    vib_smoother.config: link_sloshing
    vib_smoother.description: a link carrying a liquid container, and back
  duration:
    nanoseconds: 9950000000
  files:
  - duration:
      nanoseconds: 9950000000
    message_count: 200
    path: container_link.mcap
    starting_time:
      nanoseconds_since_epoch: 1700000000000000000
  message_count: 200
  relative_file_paths:
  - container_link.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 200
    topic_metadata:
      name: /cmd_vel
      offered_qos_profiles: []
      serialization_format: cdr
      type: geometry_msgs/msg/Twist
      type_description_hash: 
        RIHS01_9c45bf16fe0983d80e3cfe750d6835843d265a9a6c46bd2e609fcddde6fb8d2a
  version: 9
