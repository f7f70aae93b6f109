rosbag2_bagfile_information:
  version: 8
  storage_identifier: mcap
  duration:
    nanoseconds: 2000000000
  starting_time:
    nanoseconds_since_epoch: 1704067200000000000
  message_count: 402
  topics_with_message_count:
    - topic_metadata:
        name: "/knee_sim/actuators"
        type: "sensor_msgs/msg/JointState"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 100\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: ""
      message_count: 201
    - topic_metadata:
        name: "/knee_sim/fluoroscopy/patella"
        type: "geometry_msgs/msg/TransformStamped"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 100\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: ""
      message_count: 201
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - "pf_static_test_0.mcap"
  files:
    - path: "pf_static_test_0.mcap"
      starting_time:
        nanoseconds_since_epoch: 1704067200000000000
      duration:
        nanoseconds: 2000000000
      message_count: 402
  custom_data:
    "subject": "parametric patellofemoral joint (stand-in for seed 000 cadaver specimen)"
    "geometry_preset": "patellofemoral"
    "activity": "static contact test"
    "cycles_recorded": "2"
    "cycles_represented": "1"
    "cycle_period_s": "1.0"
    "static_flexion_deg": "30.0"
    "static_force_n": "423.0"
    "units": "{\"flexion\": \"rad\", \"axial_force\": \"N\", \"translation\": \"m\", \"rotation\": \"quaternion\"}"
    "sources": "[\"seed 000 (computational wear simulation of patellofemoral articular cartilage during in vitro testing), Table 1: static contact test, Tekscan-measured force and area per facet: the total force, 182 + 241 N, at 30 deg flexion\"]"
  ros_distro: jazzy
