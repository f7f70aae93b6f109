rosbag2_bagfile_information:
  version: 8
  storage_identifier: mcap
  duration:
    nanoseconds: 1240000000
  starting_time:
    nanoseconds_since_epoch: 1704067200000000000
  message_count: 250
  topics_with_message_count:
    - topic_metadata:
        name: "/knee_sim/fluoroscopy"
        type: "geometry_msgs/msg/TransformStamped"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 100\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: ""
      message_count: 125
    - topic_metadata:
        name: "/knee_sim/fluoroscopy/patella"
        type: "geometry_msgs/msg/TransformStamped"
        serialization_format: cdr
        offered_qos_profiles: "- history: 1\n  depth: 100\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false"
        type_description_hash: ""
      message_count: 125
  compression_format: ""
  compression_mode: ""
  relative_file_paths:
    - "lenhart2015_natural_gait_0.mcap"
  files:
    - path: "lenhart2015_natural_gait_0.mcap"
      starting_time:
        nanoseconds_since_epoch: 1704067200000000000
      duration:
        nanoseconds: 1240000000
      message_count: 250
  custom_data:
    "units": "{\"translation\": \"m\", \"rotation\": \"quaternion\"}"
    "time_offset_s": "1.1"
    "poses": "{\"/knee_sim/fluoroscopy\": \"femur_distal_r in tibia_proximal_r (lenhart2015.osim)\", \"/knee_sim/fluoroscopy/patella\": \"patella_r in femur_distal_r (lenhart2015.osim)\"}"
    "subject": "lenhart2015"
    "specimen": "in vivo natural right knee (Lenhart et al. 2015 model, Smith et al. 2018 contact)"
    "activity": "gait"
    "cycles_recorded": "1"
    "cycles_represented": "10000"
    "cycle_period_s": "1.24"
    "cycle": "one gait cycle: the motion's 125 rows, 1.10-2.34 s (period = its span)"
    "frames": "{\"/knee_sim/fluoroscopy\": \"femur (femur_distal_r) in the tibia (tibia_proximal_r)\", \"/knee_sim/fluoroscopy/patella\": \"patella (patella_r) in the femur (femur_distal_r)\"}"
    "resolution": "translations 1e-7 m, quaternion components 1e-8"
    "sources": "[\"data/lenhart2015/fluoro_kinematics.mot: measured gait kinematics of every model coordinate (clnsmith/opensim-jam a88276f, Apache-2.0)\", \"data/lenhart2015/lenhart2015.osim: knee_r and pf_r CustomJoints\", \"fluoro_kinematics.mot (sha256 8c4071e21bef04640c2d699199c5ce7ba759ae4a1d63289961bf2832ed21553c)\", \"lenhart2015.osim (sha256 5aec93fad5de757efe7264e12ff576e51bed451bcea03443fce611e7ae128595)\"]"
    "experiment": "{\"shipped\": \"lenhart2015\", \"mesh_sha256\": {\"tibia_cartilage.stl\": \"16311e540ac646f64e9fd1ec0b8f964cd11c47a4a16c95ee9290932b861d2f68\", \"femur_cartilage.stl\": \"a3d35ac3c874514768b1a9d8271636d80d1f72a8efb6024d1ff9f0c2d07bfb6c\", \"patella_cartilage.stl\": \"f894273c548a1214cdd904881e466cc64ccf567f918979181eacd5c3a11fec89\"}}"
  ros_distro: jazzy
