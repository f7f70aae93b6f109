"""The TF tree Foxglove's 3D panel places the surfaces with: tf2_msgs/TFMessage on /tf and /tf_static.

tf2_msgs has no PyPI wheel, so its one-line definition is written here and its CDR built with the
project's own codec (knee_wear_core.bagio.cdr) from the schema text Foxglove is given too.
/tf carries the solved pose (the opposing surface's frame in the primary surface's, every frame);
/tf_static places a surface whose elements are in the opposing frame under another name (the
trochlea is the femoral component's frame), identity.
"""
from functools import lru_cache

from knee_wear_core.bagio.cdr import decode, encode
from knee_wear_core.bagio.msgdef import parse_schema

from ..messages.msg_definitions import SEPARATOR, definition

TF_TYPE = 'tf2_msgs/msg/TFMessage'
TF_TOPIC, TF_STATIC_TOPIC = '/tf', '/tf_static'
POSE_TOPIC = '/knee_sim/contact/solved_pose'
_POSE_TYPE = 'geometry_msgs/msg/TransformStamped'
_TF_TEXT = 'geometry_msgs/TransformStamped[] transforms\n'
"""tf2_msgs/msg/TFMessage.msg of ROS 2 Jazzy (geometry2, BSD-3-Clause)."""


@lru_cache(maxsize=None)
def tf_definition() -> str:
    """TFMessage's text and its dependencies, laid out as rosbag2 stores them."""
    return f'{_TF_TEXT}\n{SEPARATOR}\nMSG: geometry_msgs/TransformStamped\n{definition(_POSE_TYPE)}'


@lru_cache(maxsize=None)
def _types():
    return parse_schema(TF_TYPE, tf_definition()), parse_schema(_POSE_TYPE, definition(_POSE_TYPE))


def tf_from_pose(pose_cdr: bytes) -> bytes:
    """A TFMessage holding the one TransformStamped of `pose_cdr` (re-encoded: inside the sequence
    its float64 fields align differently). About 0.1 ms; built only while a client wants /tf."""
    tf_types, pose_types = _types()
    return encode(tf_types, {'transforms': [decode(pose_types, pose_cdr)]})


def pose_frames(pose_cdr: bytes) -> tuple[str, str]:
    """(frame_id, child_frame_id) of a TransformStamped."""
    pose = decode(_types()[1], pose_cdr)
    return pose.header.frame_id, pose.child_frame_id


def static_tf(parent: str, child: str, surfaces, stamp_ns: int = 0) -> bytes:
    """Identity transforms from the opposing frame `child` to each surface named neither `parent`
    nor `child` (a secondary surface: its elements are in the opposing frame)."""
    stamp = {'sec': stamp_ns // 1_000_000_000, 'nanosec': stamp_ns % 1_000_000_000}
    transforms = [{'header': {'stamp': stamp, 'frame_id': child}, 'child_frame_id': name,
                   'transform': {'rotation': {'w': 1.0}}}
                  for name in surfaces if name not in (parent, child)]
    return encode(_types()[0], {'transforms': transforms})


def forward(server, topic: str, data, t_ns: int) -> None:
    """One message to the server; the solved pose also as /tf while a client subscribes to /tf."""
    server.publish(topic, data, t_ns)
    if topic == POSE_TOPIC and server.wanted(TF_TOPIC):
        server.publish(TF_TOPIC, tf_from_pose(bytes(data)), t_ns)
