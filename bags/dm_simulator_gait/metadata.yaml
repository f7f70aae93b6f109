rosbag2_bagfile_information:
  version: 8
  storage_identifier: mcap
  duration:
    nanoseconds: 5754000000
  starting_time:
    nanoseconds_since_epoch: 1704067200000000000
  message_count: 5755
  topics_with_message_count:
    - topic_metadata:
        name: "/knee_sim/actuators"
        type: "sensor_msgs/msg/JointState"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 100\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: ""
      message_count: 5755
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - "dm_simulator_gait_0.mcap"
  files:
    - path: "dm_simulator_gait_0.mcap"
      starting_time:
        nanoseconds_since_epoch: 1704067200000000000
      duration:
        nanoseconds: 5754000000
      message_count: 5755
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
    "machine": "knee simulator, displacement control of flexion, AP and IE; axial force control"
    "sample_rate_hz": "1000"
    "variation_seed": "4"
    "control": "{\"flexion\": \"displacement\", \"ap_translation\": \"displacement\", \"ie_rotation\": \"displacement\", \"axial_force\": \"force\"}"
    "joint_coordinates": "Grood-Suntay of the DM femoral component in the insert frame: R = Ry(ie_rotation) Rx(aa_rotation) Rz(-flexion), ap_translation along x (anterior); aa, si, ml free (docs/streams.md)"
    "units": "{\"flexion\": \"rad\", \"ap_translation\": \"m\", \"ie_rotation\": \"rad\", \"axial_force\": \"N\", \"translation\": \"m\", \"rotation\": \"quaternion\"}"
    "resolution": "{\"flexion\": 1e-06, \"ap_translation\": 1e-07, \"ie_rotation\": 1e-06, \"axial_force\": 0.001}"
    "sources": "[\"data/dm_tka/fluoroscopic_gait_6dof.csv: DM single-plane fluoroscopy, one gait cycle (Grand Challenge, Fregly et al. 2012; opensim-jam-org/jam-resources 73306a0, Apache-2.0)\", \"data/dm_tka/DM_ngait_og1_grf.sto + DM_ngait_og1_external_loads.xml: DM overground ground reaction forces, FP1 = right foot (calcn_r)\"]"
  ros_distro: jazzy
