rosbag2_bagfile_information:
  version: 8
  storage_identifier: mcap
  duration:
    nanoseconds: 1000000000
  starting_time:
    nanoseconds_since_epoch: 1704067200000000000
  message_count: 11
  topics_with_message_count:
    - topic_metadata:
        name: "/knee_sim/measured/patella/summary"
        type: "diagnostic_msgs/msg/DiagnosticArray"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 100\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: ""
      message_count: 11
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - "pf_static_measured_0.mcap"
  files:
    - path: "pf_static_measured_0.mcap"
      starting_time:
        nanoseconds_since_epoch: 1704067200000000000
      duration:
        nanoseconds: 1000000000
      message_count: 11
  custom_data:
    "subject": "seed 000 patellofemoral specimen, static contact test"
    "measures": "patella"
    "run_to_compare": "pf_static_test"
    "sources": "[\"seed 000 (computational wear simulation of patellofemoral articular cartilage during in vitro testing), Table 1: static contact test, Tekscan-measured force and area per facet\"]"
  ros_distro: jazzy
