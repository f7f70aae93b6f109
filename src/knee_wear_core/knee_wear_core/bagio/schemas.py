"""ros2msg definitions of the types this project writes, with rosbag2's dependency layout.

The texts are the .msg files of ROS 2 Jazzy (common_interfaces 5.3.6, Apache-2.0), comments
included, because rosbag2 stores them so and readers such as Foxglove show them (one trailing
space removed). `schema_text` concatenates a type with its dependencies, depth first, as rosbag2 does.
"""
from ..errors import InputError
from .msgdef import PRIMITIVE_SIZES, STRING_TYPES, parse_fields, short_name

SEPARATOR_LINE = '=' * 80

MSG_TEXT = {
    'sensor_msgs/JointState': """\
# This is a message that holds data to describe the state of a set of torque controlled joints.
#
# The state of each joint (revolute or prismatic) is defined by:
#  * the position of the joint (rad or m),
#  * the velocity of the joint (rad/s or m/s) and
#  * the effort that is applied in the joint (Nm or N).
#
# Each joint is uniquely identified by its name
# The header specifies the time at which the joint states were recorded. All the joint states
# in one message have to be recorded at the same time.
#
# This message consists of a multiple arrays, one for each part of the joint state.
# The goal is to make each of the fields optional. When e.g. your joints have no
# effort associated with them, you can leave the effort array empty.
#
# All arrays in this message should have the same size, or be empty.
# This is the only way to uniquely associate the joint name with the correct
# states.

std_msgs/Header header

string[] name
float64[] position
float64[] velocity
float64[] effort
""",
    'std_msgs/Header': """\
# Standard metadata for higher-level stamped data types.
# This is generally used to communicate timestamped data
# in a particular coordinate frame.

# Two-integer timestamp that is expressed as seconds and nanoseconds.
builtin_interfaces/Time stamp

# Transform frame with which this data is associated.
string frame_id
""",
    'builtin_interfaces/Time': """\
# This message communicates ROS Time defined here:
# https://design.ros2.org/articles/clock_and_time.html

# The seconds component, valid over all int32 values.
int32 sec

# The nanoseconds component, valid in the range [0, 1e9), to be added to the seconds component.
# e.g.
# The time -1.7 seconds is represented as {sec: -2, nanosec: 3e8}
# The time 1.7 seconds is represented as {sec: 1, nanosec: 7e8}
uint32 nanosec
""",
    'geometry_msgs/TransformStamped': """\
# This expresses a transform from coordinate frame header.frame_id
# to the coordinate frame child_frame_id at the time of header.stamp
#
# This message is mostly used by the
# <a href="https://docs.ros.org/en/rolling/p/tf2/">tf2</a> package.
# See its documentation for more information.
#
# The child_frame_id is necessary in addition to the frame_id
# in the Header to communicate the full reference for the transform
# in a self contained message.

# The frame id in the header is used as the reference frame of this transform.
std_msgs/Header header

# The frame id of the child frame to which this transform points.
string child_frame_id

# Translation and rotation in 3-dimensions of child_frame_id from header.frame_id.
Transform transform
""",
    'geometry_msgs/Transform': """\
# This represents the transform between two coordinate frames in free space.

Vector3 translation
Quaternion rotation
""",
    'geometry_msgs/Vector3': """\
# This represents a vector in free space.

# This is semantically different than a point.
# A vector is always anchored at the origin.
# When a transform is applied to a vector, only the rotational component is applied.

float64 x
float64 y
float64 z
""",
    'diagnostic_msgs/DiagnosticArray': """\
# This message is used to send diagnostic information about the state of the robot.
std_msgs/Header header # for timestamp
DiagnosticStatus[] status # an array of components being reported on
""",
    'diagnostic_msgs/DiagnosticStatus': """\
# This message holds the status of an individual component of the robot.

# Possible levels of operations.
byte OK=0
byte WARN=1
byte ERROR=2
byte STALE=3

# Level of operation enumerated above.
byte level
# A description of the test/component reporting.
string name
# A description of the status.
string message
# A hardware unique string.
string hardware_id
# An array of values associated with the status.
KeyValue[] values

""",
    'diagnostic_msgs/KeyValue': """\
# What to label this value when viewing.
string key
# A value to track over time.
string value
""",
    'sensor_msgs/PointCloud2': """\
# This message holds a collection of N-dimensional points, which may
# contain additional information such as normals, intensity, etc. The
# point data is stored as a binary blob, its layout described by the
# contents of the "fields" array.
#
# The point cloud data may be organized 2d (image-like) or 1d (unordered).
# Point clouds organized as 2d images may be produced by camera depth sensors
# such as stereo or time-of-flight.

# Time of sensor data acquisition, and the coordinate frame ID (for 3d points).
std_msgs/Header header

# 2D structure of the point cloud. If the cloud is unordered, height is
# 1 and width is the length of the point cloud.
uint32 height
uint32 width

# Describes the channels and their layout in the binary data blob.
PointField[] fields

bool    is_bigendian # Is this data bigendian?
uint32  point_step   # Length of a point in bytes
uint32  row_step     # Length of a row in bytes
uint8[] data         # Actual point data, size is (row_step*height)

bool is_dense        # True if there are no invalid points
""",
    'sensor_msgs/PointField': """\
# This message holds the description of one point entry in the
# PointCloud2 message format.
uint8 INT8    = 1
uint8 UINT8   = 2
uint8 INT16   = 3
uint8 UINT16  = 4
uint8 INT32   = 5
uint8 UINT32  = 6
uint8 FLOAT32 = 7
uint8 FLOAT64 = 8

# Common PointField names are x, y, z, intensity, rgb, rgba
string name      # Name of field
uint32 offset    # Offset from start of point struct
uint8  datatype  # Datatype enumeration, see above
uint32 count     # How many elements in the field
""",
    'geometry_msgs/Quaternion': """\
# This represents an orientation in free space in quaternion form.

float64 x 0
float64 y 0
float64 z 0
float64 w 1
""",
}


def schema_text(type_name: str) -> str:
    """Full schema for a channel of `type_name` (pkg/msg/Type), dependencies appended."""
    top = short_name(type_name)
    _require_known(top)
    order = _dependencies(top, [])
    parts = [MSG_TEXT[top]]
    for name in order:
        parts.append(f'\n{SEPARATOR_LINE}\nMSG: {name}\n{MSG_TEXT[name]}')
    return ''.join(parts)


def _require_known(name: str) -> None:
    if name not in MSG_TEXT:
        raise InputError(f'no built-in definition of {name}; known: {", ".join(sorted(MSG_TEXT))}')


def _dependencies(name: str, seen: list[str]) -> list[str]:
    for field in parse_fields(name.split('/')[0], MSG_TEXT[name]):
        if field.base in PRIMITIVE_SIZES or field.base in STRING_TYPES or field.base in seen:
            continue
        _require_known(field.base)
        seen.append(field.base)
        _dependencies(field.base, seen)
    return seen


def full_type_name(type_name: str) -> str:
    """'pkg/Type' or 'pkg/msg/Type' to the 'pkg/msg/Type' form rosbag2 puts in topic metadata."""
    parts = type_name.split('/')
    return type_name if len(parts) == 3 else f'{parts[0]}/msg/{parts[-1]}'

