"""Sliding velocity of the opposing surface at each element, from the recorded pose history.

The element is fixed in the casting frame; the target moves with pose T(t) (target frame in
casting frame). The target's material point X in contact with the element (the ray's hit point,
in the target frame) moves at v = dT/dt X. dT/dt comes from finite differences of the 4x4
transforms at the recorded timestamps; frames are often unevenly spaced (dropped or resampled
frames), so the three-point formulas for non-uniform grids are used (second order on any
spacing). Ends are one-sided second-order differences, or wrap round when the cycle is periodic.
The Archard sum needs a duration per frame: trapezoid weights, so that a constant p |v| over
the cycle integrates exactly to p |v| T.
"""
import numpy as np

from .cycle import check_times


def derivative_stencil(times_s, period_s: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(indices (F, 3), weights (F, 3)) with df/dt(t_i) = sum_k weights[i, k] f[indices[i, k]]."""
    t = check_times(times_s)
    count = len(t)
    if period_s is not None:
        return _periodic_stencil(t, float(period_s))
    if count == 2:
        w = 1.0 / (t[1] - t[0])
        return np.array([[0, 1, 1], [0, 0, 1]]), np.array([[-w, w, 0.0], [-w, 0.0, w]])
    index = np.arange(count)
    prev, nxt = np.clip(index - 1, 0, count - 1), np.clip(index + 1, 0, count - 1)
    indices = np.stack([prev, index, nxt], axis=1)
    h1, h2 = t[1:-1] - t[:-2], t[2:] - t[1:-1]
    weights = np.zeros((count, 3))
    weights[1:-1] = _central(h1, h2)
    indices[0], weights[0] = [0, 1, 2], _forward(t[1] - t[0], t[2] - t[1])
    indices[-1], weights[-1] = [count - 3, count - 2, count - 1], _backward(t[-2] - t[-3], t[-1] - t[-2])
    return indices, weights


def _central(h1, h2) -> np.ndarray:
    """Weights of f[i-1], f[i], f[i+1] for f'(t_i), h1 = t_i - t_{i-1}, h2 = t_{i+1} - t_i."""
    return np.stack([-h2 / (h1 * (h1 + h2)), (h2 - h1) / (h1 * h2), h1 / (h2 * (h1 + h2))], axis=-1)


def _forward(h1, h2) -> np.ndarray:
    """Weights of f0, f1, f2 for f'(t0)."""
    return np.array([-(2 * h1 + h2) / (h1 * (h1 + h2)), (h1 + h2) / (h1 * h2), -h1 / (h2 * (h1 + h2))])


def _backward(h1, h2) -> np.ndarray:
    """Weights of f[n-3], f[n-2], f[n-1] for f'(t[n-1]), h1, h2 the last two steps."""
    return np.array([h2 / (h1 * (h1 + h2)), -(h1 + h2) / (h1 * h2), (h1 + 2 * h2) / (h2 * (h1 + h2))])


def _periodic_stencil(t: np.ndarray, period_s: float):
    count = len(t)
    index = np.arange(count)
    prev, nxt = (index - 1) % count, (index + 1) % count
    before = np.concatenate([[t[-1] - period_s], t[:-1]])
    after = np.concatenate([t[1:], [t[0] + period_s]])
    return np.stack([prev, index, nxt], axis=1), _central(t - before, after - t)


def frame_durations_s(times_s, period_s: float | None = None) -> np.ndarray:
    """Trapezoid weight of each frame; they add up to the cycle duration."""
    t = check_times(times_s)
    if period_s is not None:
        before = np.concatenate([[t[-1] - period_s], t[:-1]])
        after = np.concatenate([t[1:], [t[0] + period_s]])
        return (after - before) / 2
    edges = np.concatenate([[t[0]], (t[:-1] + t[1:]) / 2, [t[-1]]])
    return np.diff(edges)


def pose_rates(times_s, poses, period_s: float | None = None) -> np.ndarray:
    """dT/dt per frame (F, 4, 4), per mm and s."""
    indices, weights = derivative_stencil(times_s, period_s)
    poses = np.asarray(poses, float)
    return np.einsum('fk,fkij->fij', weights, poses[indices])


def sliding_velocity(times_s, poses, target_points_mm, normals, period_s: float | None = None,
                     where=None) -> np.ndarray:
    """Tangential velocity (mm/s) of the opposing material point at each element, (F, n, 3).

    target_points_mm (F, n, 3): the target's material point under each element per frame, in
    the target frame (NaN where the element's ray met no target: its velocity is reported as 0,
    since no opposing point slides there). normals (n, 3): element normals, casting frame.
    where (F, n), optional: compute only there (e.g. pressure > 0), 0 elsewhere; the wear sums
    need no more, and contact covers a small part of the surface at any instant.
    """
    rates = pose_rates(times_s, poses, period_s)
    points = np.asarray(target_points_mm, float)
    mask = ~np.isnan(points[..., 0])
    if where is not None:
        mask &= np.asarray(where, bool)
    frame, element = np.nonzero(mask)
    out = np.zeros(points.shape)
    out[frame, element] = _tangential(rates[frame], points[frame, element], normals[element])
    return out


def sliding_velocity_at(rate: np.ndarray, target_points_mm: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """sliding_velocity of some elements at one frame, (k, 3): rate is that frame's dT/dt (4, 4)
    (pose_rates), target_points_mm and normals the elements' (k, 3). The same arithmetic entry by
    entry, so a joint that computes its velocities frame by frame (joint.paired) gets its numbers."""
    return _tangential(np.broadcast_to(rate, (len(normals), 4, 4)), target_points_mm, normals)


def _tangential(rates, x, n) -> np.ndarray:
    """The velocity dT/dt X of each entry's material point X, less its part along the normal n."""
    velocity = np.einsum('kij,kj->ki', rates[:, :3, :3], x) + rates[:, :3, 3]
    velocity -= np.einsum('ki,ki->k', velocity, n)[:, None] * n
    return velocity
