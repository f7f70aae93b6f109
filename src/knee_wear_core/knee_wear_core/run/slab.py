"""A cycle's per-element contact arrays in one memory-mapped file that the workers write into.

A worker's results for a quarter cycle are 6 MB of per-element arrays (pressure,
interpenetration, target face and point of every element at every frame); pickled through the
pool's pipe they were copied four times and unpickled in the parent, which in knee-sim run is
also the process taking in the 1 kHz streams. Here the parent makes one file per cycle (on
tmpfs where there is one), each worker maps it and writes its frames' rows in place, and the
parent's FrameResults become views of its own mapping: the numbers are the same bytes, nothing
is pickled but the small per-frame values. The file is unlinked once the cycle is back; the
mapping lives as long as any result array does.
"""
import mmap
import os
import tempfile
from dataclasses import dataclass

import numpy as np

PER_ELEMENT = {'pressure_mpa': ('<f8', ()), 'interpenetration_mm': ('<f8', ()),
               'target_face': ('<i8', ()), 'target_points_mm': ('<f8', (3,))}
"""The FrameResult fields with one row per element, their dtype and trailing shape."""
DAMAGE = ('wear_depth_mm', 'creep_mm')
"""Each surface's damage the cycle is solved on, (elements,) float64, written by the parent:
in the file, the workers need not unpickle it once per segment."""

_TMPFS = '/dev/shm'


@dataclass(frozen=True)
class Block:
    surface: str
    field: str
    offset: int
    shape: tuple
    dtype: str


@dataclass(frozen=True)
class SlabSpec:
    """Where a cycle's arrays are: the file and, per surface and field, its (frames, elements, ...) block."""

    path: str
    size: int
    blocks: tuple
    damage: tuple = ()   # per surface and DAMAGE field, its (elements,) block

    def views(self, buffer) -> dict:
        return _views(self.blocks, buffer)

    def damage_views(self, buffer) -> dict:
        return _views(self.damage, buffer)


def _views(blocks, buffer) -> dict:
    return {(b.surface, b.field): np.ndarray(b.shape, np.dtype(b.dtype), buffer, b.offset) for b in blocks}


def layout(path: str, frames: int, elements: dict[str, int], fields: dict | None = None) -> SlabSpec:
    """fields: the per-element fields the joint's results keep, if not PER_ELEMENT (joint.paired)."""
    blocks, damage, offset = [], [], 0

    def add(into, surface, field, shape, dtype):
        nonlocal offset
        into.append(Block(surface, field, offset, shape, dtype))
        offset += -(-int(np.prod(shape)) * np.dtype(dtype).itemsize // 64) * 64
    for surface, count in elements.items():
        for field, (dtype, tail) in (fields or PER_ELEMENT).items():
            add(blocks, surface, field, (frames, count, *tail), dtype)
        for field in DAMAGE:
            add(damage, surface, field, (count,), '<f8')
    return SlabSpec(path, max(offset, 1), tuple(blocks), tuple(damage))


def write_damage(spec: SlabSpec, mapping: mmap.mmap, damage: dict[str, tuple]) -> None:
    """Parent side: each surface's (wear_depth_mm, creep_mm) into the file, before the segments go."""
    for (surface, field), view in spec.damage_views(mapping).items():
        view[:] = damage[surface][DAMAGE.index(field)]


def read_damage(spec: SlabSpec) -> dict[str, tuple]:
    """Worker side: write_damage's arrays, copied out (the file goes when the cycle is back)."""
    with open(spec.path, 'rb') as stream:
        blocks = {(b.surface, b.field): np.frombuffer(os.pread(stream.fileno(), 8 * b.shape[0], b.offset), '<f8')
                  for b in spec.damage}
    return {surface: tuple(blocks[(surface, field)].copy() for field in DAMAGE)
            for surface in dict.fromkeys(b.surface for b in spec.damage)}


def create(frames: int, elements: dict[str, int], fields: dict | None = None) -> tuple[SlabSpec, mmap.mmap] | None:
    """A zeroed file for one cycle, mapped here; None when there is no room for it (the caller
    then lets the results travel pickled). The space is reserved now, so a full tmpfs is a
    refusal here rather than a SIGBUS in a worker mid-write."""
    directory = _TMPFS if os.path.isdir(_TMPFS) else None
    fd, path = tempfile.mkstemp(prefix=f'knee-sim-cycle-{os.getpid()}-', dir=directory)
    spec = layout(path, frames, elements, fields)
    try:
        if hasattr(os, 'posix_fallocate'):
            os.posix_fallocate(fd, 0, spec.size)
        else:
            os.ftruncate(fd, spec.size)
        # mapped in full now (the pool makes the file ahead, while the workers solve), so reading
        # the cycle back, on which the next cycle waits, takes no page faults
        populate = getattr(mmap, 'MAP_POPULATE', 0)
        return spec, mmap.mmap(fd, spec.size, flags=mmap.MAP_SHARED | populate)
    except OSError:
        os.unlink(path)
        return None
    finally:
        os.close(fd)


def write_rows(spec: SlabSpec, rows: range, results: dict[str, list]) -> None:
    """Worker side: put each result's per-element arrays at its frame's row, and drop them from
    the result (it travels back without them). An array of another dtype or shape stays put."""
    fd = os.open(spec.path, os.O_RDWR)
    try:
        mapping = mmap.mmap(fd, spec.size)
    finally:
        os.close(fd)
    for (surface, field), view in spec.views(mapping).items():
        for row, result in zip(rows, results[surface]):
            value = getattr(result, field)
            if isinstance(value, np.ndarray) and value.dtype == view.dtype and value.shape == view.shape[1:]:
                view[row] = value
                setattr(result, field, None)
    view = None  # no array may still use the mapping when it closes
    mapping.close()


def read_rows(spec: SlabSpec, mapping: mmap.mmap, parts: list[range], done: list[dict]) -> dict:
    """Parent side: give back each segment's results the rows the workers wrote (views of the
    mapping). Returns surface -> field -> the cycle's (frames, elements, ...) block for each field
    that every result took from the file: stacking those would only copy the block."""
    whole = {}
    for (surface, field), view in spec.views(mapping).items():
        every = True
        for rows, results in zip(parts, done):
            for row, result in zip(rows, results[surface]):
                if getattr(result, field) is None:
                    setattr(result, field, view[row])
                else:
                    every = False   # the worker kept it (another dtype or shape)
        if every and sum(len(rows) for rows in parts) == len(view):
            whole.setdefault(surface, {})[field] = view
    return whole


def release(spec: SlabSpec) -> None:
    """The name goes; the memory stays while any array still maps it."""
    try:
        os.unlink(spec.path)
    except FileNotFoundError:
        pass
