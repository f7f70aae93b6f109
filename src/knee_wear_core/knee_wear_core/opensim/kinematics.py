"""Body poses from a model and coordinate values, for a whole motion at once ((N, 4, 4) arrays, m)."""
import numpy as np

from ..errors import require
from .model import GROUND, Joint, Model


def axis_rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations about one unit axis (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    c, s = np.cos(angles)[:, None, None], np.sin(angles)[:, None, None]
    return np.eye(3) * c + s * k + (1.0 - c) * np.outer(axis, axis)


def joint_motion(joint: Joint, values: dict[str, np.ndarray], count: int) -> np.ndarray:
    """X_FM of each frame: rotations in turn about moving axes, translations along F's axes."""
    motion = np.tile(np.eye(4), (count, 1, 1))
    for axis in joint.axes:
        q = values[axis.coordinate] if axis.coordinate is not None else np.zeros(count)
        amount = np.broadcast_to(axis.function(q), (count,))
        if axis.kind == 'rotation':
            motion[:, :3, :3] = motion[:, :3, :3] @ axis_rotations(axis.axis, amount)
        else:
            motion[:, :3, 3] += amount[:, None] * axis.axis
    return motion


def child_in_parent(joint: Joint, values: dict[str, np.ndarray], count: int) -> np.ndarray:
    """X_parent_child = X_parent_F X_FM inverse(X_child_M)."""
    child_inverse = np.linalg.inv(joint.child_offset)
    return joint.parent_offset @ joint_motion(joint, values, count) @ child_inverse


def ancestry(model: Model, body: str) -> list[str]:
    """The body, its parent, ..., up to ground."""
    chain = [body]
    while chain[-1] != GROUND:
        chain.append(model.joint_of(chain[-1]).parent_body)
        require(len(chain) <= len(model.bodies) + 1, f'{model.path}: the joints form a loop at {body}')
    return chain


def pose_in_ancestor(model: Model, body: str, ancestor: str, values: dict[str, np.ndarray],
                     count: int) -> np.ndarray:
    """X_ancestor_body through the joints between them."""
    pose = np.tile(np.eye(4), (count, 1, 1))
    while body != ancestor:
        joint = model.joint_of(body)
        pose = child_in_parent(joint, values, count) @ pose
        body = joint.parent_body
    return pose


def joints_between(model: Model, base: str, target: str) -> tuple[str, list[Joint]]:
    """The common ancestor of two bodies and the joints on the path between them."""
    model.require_body(base)
    model.require_body(target)
    up_base, up_target = ancestry(model, base), ancestry(model, target)
    common = next(body for body in up_base if body in up_target)
    path = [model.joint_of(b) for b in up_base[:up_base.index(common)]]
    path += [model.joint_of(b) for b in up_target[:up_target.index(common)]]
    return common, path


def relative_pose(model: Model, base: str, target: str, values: dict[str, np.ndarray],
                  count: int | None = None) -> np.ndarray:
    """X_base_target (count, 4, 4): the target body in the base body's frame, from the joints between them only.

    count defaults to the length of the coordinate values (1 where the path has no coordinates).
    """
    count = count if count is not None else len(next(iter(values.values()))) if values else 1
    common, _ = joints_between(model, base, target)
    base_pose = pose_in_ancestor(model, base, common, values, count)
    return np.linalg.inv(base_pose) @ pose_in_ancestor(model, target, common, values, count)


def body_poses(model: Model, bodies, values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Each named body in ground."""
    return {body: relative_pose(model, GROUND, body, values) for body in bodies}


def coordinate_values(model: Model, motion, base: str, target: str) -> dict[str, np.ndarray]:
    """The motion's values of every coordinate on the path between two bodies (SI)."""
    _, joints = joints_between(model, base, target)
    values = {}
    for joint in joints:
        for axis in joint.axes:
            if axis.coordinate is not None:
                values[axis.coordinate] = motion.coordinate(joint.name, axis.coordinate, axis.kind == 'rotation')
    return values
