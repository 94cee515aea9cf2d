rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 0
  starting_time:
    nanoseconds_since_epoch: 0
  message_count: 18001
  topics_with_message_count:
  - topic_metadata:
      name: /imu
      type: sensor_msgs/msg/Imu
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: ''
    message_count: 2000
  - topic_metadata:
      name: /joint_states
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: ''
    message_count: 2000
  - topic_metadata:
      name: /foot_contact/left
      type: geometry_msgs/msg/WrenchStamped
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: ''
    message_count: 2000
  - topic_metadata:
      name: /foot_contact/right
      type: geometry_msgs/msg/WrenchStamped
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: ''
    message_count: 2000
  - topic_metadata:
      name: /sim/scenario
      type: std_msgs/msg/String
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: ''
    message_count: 1
  - topic_metadata:
      name: /sim/com
      type: nav_msgs/msg/Odometry
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: ''
    message_count: 2000
  - topic_metadata:
      name: /sim/odom
      type: nav_msgs/msg/Odometry
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: ''
    message_count: 2000
  - topic_metadata:
      name: /odom
      type: nav_msgs/msg/Odometry
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: ''
    message_count: 2000
  - topic_metadata:
      name: /joint_commands
      type: sensor_msgs/msg/JointState
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: ''
    message_count: 2000
  - topic_metadata:
      name: /planner/swing_reference
      type: trajectory_msgs/msg/MultiDOFJointTrajectory
      serialization_format: cdr
      offered_qos_profiles:
      - history: unknown
        depth: 0
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: ''
    message_count: 2000
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - bag_0.mcap
  files:
  - path: bag_0.mcap
    starting_time:
      nanoseconds_since_epoch: 0
    duration:
      nanoseconds: 0
    message_count: 18001
  custom_data:
    biped.recorder: '{"topics": {"/imu": {"received": 2000, "first_sequence": 1, "last_sequence":
      2000, "out_of_order": 0, "publishers": 1, "lost": 0, "missed_before_start":
      0}, "/joint_states": {"received": 2000, "first_sequence": 1, "last_sequence":
      2000, "out_of_order": 0, "publishers": 1, "lost": 0, "missed_before_start":
      0}, "/foot_contact/left": {"received": 2000, "first_sequence": 1, "last_sequence":
      2000, "out_of_order": 0, "publishers": 1, "lost": 0, "missed_before_start":
      0}, "/foot_contact/right": {"received": 2000, "first_sequence": 1, "last_sequence":
      2000, "out_of_order": 0, "publishers": 1, "lost": 0, "missed_before_start":
      0}, "/sim/scenario": {"received": 1, "first_sequence": 1, "last_sequence": 1,
      "out_of_order": 0, "publishers": 1, "lost": 0, "missed_before_start": 0}, "/sim/com":
      {"received": 2000, "first_sequence": 1, "last_sequence": 2000, "out_of_order":
      0, "publishers": 1, "lost": 0, "missed_before_start": 0}, "/sim/odom": {"received":
      2000, "first_sequence": 1, "last_sequence": 2000, "out_of_order": 0, "publishers":
      1, "lost": 0, "missed_before_start": 0}, "/odom": {"received": 2000, "first_sequence":
      1, "last_sequence": 2000, "out_of_order": 0, "publishers": 1, "lost": 0, "missed_before_start":
      0}, "/joint_commands": {"received": 2000, "first_sequence": 1, "last_sequence":
      2000, "out_of_order": 0, "publishers": 1, "lost": 0, "missed_before_start":
      0}, "/planner/swing_reference": {"received": 2000, "first_sequence": 1, "last_sequence":
      2000, "out_of_order": 0, "publishers": 1, "lost": 0, "missed_before_start":
      0}}, "not_found": [], "received": 18001, "lost": 0, "missed_before_start": 0,
      "checked_topics": ["/foot_contact/left", "/foot_contact/right", "/imu", "/joint_commands",
      "/joint_states", "/odom", "/planner/swing_reference", "/sim/com", "/sim/odom",
      "/sim/scenario"], "unchecked_topics": [], "complete": true}'
  ros_distro: jazzy
