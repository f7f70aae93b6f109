"""What a pair's bounded rays found at a pose, kept for the next time the very same pose comes.

Where each element's ray meets the target (ContactPair.locate) depends on the pose and on the
unworn geometry alone: damage enters only the pressures. A progressive study replays one
measured cycle step after step (knee-sim run and simulate loop a bag of fewer cycles than
steps, as wear simulators repeat one gait cycle), so every step poses the joint at the same
frames, bit for bit, and casts the same rays again: more than half of a natural knee's frame.
The pose's bytes are the key, so only an identical pose is answered from here; a recording
of many distinct cycles finds nothing kept and costs what it did. Kept by the bytes the hits
hold, least recently used first out.
"""
from collections import OrderedDict

import numpy as np

KEPT_BYTES = 256 * 2 ** 20
"""Per pair: each side of the natural knee keeps 21-25 MB for its 101 frames, their velocities
included (one process, every frame kept)."""


def pose_key(pose) -> bytes:
    return np.ascontiguousarray(pose, dtype=float).tobytes()


class LocatedAt:
    """One pair's hits by pose, for one geometry (the arrays and ray engine they were found with,
    by identity: a copy of the pair given other elements or another target keeps its own)."""

    def __init__(self, geometry: tuple, kept_bytes: int = KEPT_BYTES):
        self.geometry, self.kept_bytes = geometry, kept_bytes
        self._hits, self.bytes = OrderedDict(), 0

    def found_with(self, geometry: tuple) -> bool:
        return len(geometry) == len(self.geometry) and all(a is b for a, b in zip(geometry, self.geometry))

    def get(self, key: bytes):
        hits = self._hits.get(key)
        if hits is not None:
            self._hits.move_to_end(key)
        return hits

    def __contains__(self, key: bytes) -> bool:
        return key in self._hits

    def put(self, key: bytes, hits) -> None:
        size = _size(hits)
        if size > self.kept_bytes or key in self._hits:
            return
        self._hits[key] = hits
        self.bytes += size
        while self.bytes > self.kept_bytes:
            self.bytes -= _size(self._hits.popitem(last=False)[1])

    def __len__(self) -> int:
        return len(self._hits)


def _size(hits) -> int:
    """The bytes of the hits' arrays and of the sliding velocities joint.merge keeps with them
    later (Hits.velocities: a (k, 3) float64 row a hit, the size of the opposing points), so that
    the kept hits stay within their bytes once their velocities are in."""
    arrays = sum(value.nbytes for value in vars(hits).values() if isinstance(value, np.ndarray))
    return arrays + hits.target_points_mm.nbytes
