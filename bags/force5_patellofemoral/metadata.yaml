rosbag2_bagfile_information:
  version: 8
  storage_identifier: mcap
  duration:
    nanoseconds: 5298000000
  starting_time:
    nanoseconds_since_epoch: 1704067200000000000
  message_count: 3180
  topics_with_message_count:
    - topic_metadata:
        name: "/knee_sim/actuators"
        type: "sensor_msgs/msg/JointState"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 100\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: ""
      message_count: 2650
    - topic_metadata:
        name: "/knee_sim/fluoroscopy/patella"
        type: "geometry_msgs/msg/TransformStamped"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 100\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: ""
      message_count: 530
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - "force5_patellofemoral_0.mcap"
  files:
    - path: "force5_patellofemoral_0.mcap"
      starting_time:
        nanoseconds_since_epoch: 1704067200000000000
      duration:
        nanoseconds: 5298000000
      message_count: 3180
  custom_data:
    "subject": "parametric patellofemoral joint (stand-in for seed 000 cadaver specimen)"
    "specimen": "patellofemoral joint, patella mounted facing up on the axial actuator"
    "geometry_preset": "patellofemoral"
    "machine": "AMTI Force 5, flexion displacement control, axial (quadriceps-side) force control pressing the patella onto the trochlea"
    "body_weight_kg": "69.98"
    "activity": "gait"
    "cycles_recorded": "5"
    "cycles_represented": "375000"
    "cycle_period_s": "1.06"
    "sample_rate_hz": "500"
    "variation_seed": "4"
    "dropped_artefact_frames_s": "[1.2706]"
    "patella_pose": "derived, not measured: the preset patella on its trochlear arc (geometry.patella_pose) rotated by the recorded flexion channel at the same stamps (femur on the flexion actuator against the patella on the axial actuator), zero gap; the axial force sets the contact"
    "units": "{\"flexion\": \"rad\", \"axial_force\": \"N\", \"translation\": \"m\", \"rotation\": \"quaternion\"}"
    "resolution": "{\"flexion\": 1e-06, \"axial_force\": 0.001}"
    "sources": "[\"data/profiles/jam_walking_model_tf_pf_contact.csv: OpenSim-JAM walking model output, knee_flex_r and patellar contact force magnitude (opensim-jam-org/jam-resources 73306a0, Apache-2.0)\"]"
  ros_distro: jazzy
