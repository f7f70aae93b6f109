"""Parameter overrides and the list of output topics, for running the graph in one process."""
from rclpy.parameter import Parameter

from .pipeline import surface_topic


def as_parameters(values: dict) -> list[Parameter]:
    return [Parameter(name, value=value) for name, value in values.items()]


def output_topics(joint) -> dict:
    """topic -> (class, type name, latched) of everything contact_node and wear_node publish."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import TransformStamped, WrenchStamped
    from sensor_msgs.msg import PointCloud2
    from shape_msgs.msg import Mesh
    from visualization_msgs.msg import Marker
    topics = {'/knee_sim/contact/solved_pose': (TransformStamped, 'geometry_msgs/msg/TransformStamped', False)}
    for surface in joint.surfaces:
        name = surface.name
        topics[surface_topic(name, 'elements')] = (PointCloud2, 'sensor_msgs/msg/PointCloud2', False)
        topics[surface_topic(name, 'summary')] = (DiagnosticArray, 'diagnostic_msgs/msg/DiagnosticArray', False)
        topics[surface_topic(name, 'wrench')] = (WrenchStamped, 'geometry_msgs/msg/WrenchStamped', False)
        topics[surface_topic(name, 'mesh', 'wear')] = (Mesh, 'shape_msgs/msg/Mesh', True)
        topics[surface_topic(name, 'marker', 'wear')] = (Marker, 'visualization_msgs/msg/Marker', True)
        topics[surface_topic(name, 'damage', 'wear')] = (PointCloud2, 'sensor_msgs/msg/PointCloud2', True)
    return topics
