rosbag2_bagfile_information:
  version: 8
  storage_identifier: mcap
  duration:
    nanoseconds: 5755000000
  starting_time:
    nanoseconds_since_epoch: 1704067200000000000
  message_count: 1002
  topics_with_message_count:
    - topic_metadata:
        name: "/knee_sim/fluoroscopy"
        type: "geometry_msgs/msg/TransformStamped"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 100\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: ""
      message_count: 501
    - topic_metadata:
        name: "/knee_sim/actuators"
        type: "sensor_msgs/msg/JointState"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 100\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: ""
      message_count: 501
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - "dm_fluoro_gait_0.mcap"
  files:
    - path: "dm_fluoro_gait_0.mcap"
      starting_time:
        nanoseconds_since_epoch: 1704067200000000000
      duration:
        nanoseconds: 5755000000
      message_count: 1002
  custom_data:
    "subject": "DM"
    "specimen": "in vivo right total knee arthroplasty (Sixth Grand Challenge)"
    "geometry_preset": "dm"
    "body_weight_kg": "69.98"
    "activity": "gait"
    "cycles_recorded": "5"
    "cycles_represented": "1000000"
    "cycle_period_s": "1.151"
    "stance_fraction": "0.624"
    "axial_force": "vertical GRF of one right stance, time-normalised to stance, scaled to 0.25..3.0 body weight; 0.25 body weight in swing (seed 004)"
    "fluoroscopy_frames_per_cycle": "100"
    "fluoroscopy_rate_hz": "86.881"
    "control": "measured in vivo kinematics"
    "units": "{\"axial_force\": \"N\", \"translation\": \"m\", \"rotation\": \"quaternion\"}"
    "resolution": "{\"axial_force\": 0.001, \"translation\": 1e-07}"
    "sources": "[\"data/dm_tka/fluoroscopic_gait_6dof.csv: DM single-plane fluoroscopy, one gait cycle (Grand Challenge, Fregly et al. 2012; opensim-jam-org/jam-resources 73306a0, Apache-2.0)\", \"data/dm_tka/DM_ngait_og1_grf.sto + DM_ngait_og1_external_loads.xml: DM overground ground reaction forces, FP1 = right foot (calcn_r)\"]"
  ros_distro: jazzy
