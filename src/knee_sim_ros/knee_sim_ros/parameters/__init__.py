"""Parameters: the nodes' declared parameters, the pipeline's settings as ROS parameters, parameter files."""
