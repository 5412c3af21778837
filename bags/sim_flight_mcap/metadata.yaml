rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data: null
  duration:
    nanoseconds: 280500000000
  files:
  - duration:
      nanoseconds: 280500000000
    message_count: 2244
    path: sim_flight_mcap.mcap
    starting_time:
      nanoseconds_since_epoch: 1599999999750000000
  message_count: 2244
  relative_file_paths:
  - sim_flight_mcap.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1599999999750000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 1121
    topic_metadata:
      name: /camera/image_raw/compressed
      offered_qos_profiles: []
      serialization_format: cdr
      type: sensor_msgs/msg/CompressedImage
      type_description_hash: 
        RIHS01_15640771531571185e2efc8a100baf923961a4d15d5569652e6cb6691e8e371a
  - message_count: 1123
    topic_metadata:
      name: /odom
      offered_qos_profiles: []
      serialization_format: cdr
      type: nav_msgs/msg/Odometry
      type_description_hash: 
        RIHS01_3cc97dc7fb7502f8714462c526d369e35b603cfc34d946e3f2eda2766dfec6e0
  version: 9
