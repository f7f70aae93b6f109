"""The ROS 2 nodes (`ros2 run knee_sim_ros replay_node | contact_node | wear_node`) and what they share."""
