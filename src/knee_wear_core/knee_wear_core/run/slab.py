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
import sys
import tempfile
import uuid
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

try:
    import fcntl
except ImportError:   # not POSIX: no locks, and stale files are left
    fcntl = None

PER_ELEMENT = {'pressure_mpa': ('<f8', ()), 'interpenetration_mm': ('<f8', ()),
               'target_face': ('<i8', ()), 'target_points_mm': ('<f8', (3,))}
"""The FrameResult fields with one row per element, their dtype and trailing shape."""
DAMAGE = ('wear_depth_mm', 'creep_mm')
"""Each surface's damage the cycle is solved on, (elements,) float64, written by the parent:
in the file, the workers need not unpickle it once per segment."""

_TMPFS = '/dev/shm'
PREFIX = 'knee-sim-cycle-'
"""A cycle file's name: PREFIX, the pid of the process that made it, '-', a random part (the
pool's claims file, run.ahead.Claims, has 'claims-' before it)."""


def _directory() -> str:
    return _TMPFS if os.path.isdir(_TMPFS) else tempfile.gettempdir()


def named(kind: str = '') -> tuple[int, str]:
    """A new empty file, open, named as remove_stale reads names: PREFIX, this pid, kind, a random part."""
    return tempfile.mkstemp(prefix=f'{PREFIX}{os.getpid()}-{kind}', dir=_directory())


@contextmanager
def held(fd: int):
    """An exclusive flock of fd for the block: the kernel lets it go if the process dies in it."""
    if fcntl is not None:
        fcntl.flock(fd, fcntl.LOCK_EX)
    try:
        yield
    finally:
        if fcntl is not None:
            fcntl.flock(fd, fcntl.LOCK_UN)


def remove(path: str) -> None:
    """The name goes, if it is still there."""
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass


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
    token: str = ''      # this file's own: a path may be used again once unlinked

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
    return SlabSpec(path, max(offset, 1), tuple(blocks), tuple(damage), uuid.uuid4().hex)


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
    refusal here rather than a SIGBUS in a worker mid-write. The file stays open here, locked
    shared, until release: remove_stale tells a live run's file by that lock."""
    fd, path = named()
    spec = layout(path, frames, elements, fields)
    try:
        if fcntl is not None:
            fcntl.flock(fd, fcntl.LOCK_SH)
        if hasattr(os, 'posix_fallocate'):
            os.posix_fallocate(fd, 0, spec.size)
        else:
            os.ftruncate(fd, spec.size)
        # mapped in full now (the pool makes the file ahead, while the workers solve), so reading
        # the cycle back, on which the next cycle waits, takes no page faults
        populate = getattr(mmap, 'MAP_POPULATE', 0)
        mapping = mmap.mmap(fd, spec.size, flags=mmap.MAP_SHARED | populate)
    except OSError:
        os.unlink(path)
        os.close(fd)
        return None
    _open[spec.token] = fd
    return spec, mapping


_open = {}
"""This process's cycle files by SlabSpec.token: their descriptors, open (and locked) until release."""


def remove_stale(directory: str | None = None) -> list[str]:
    """Unlink the cycle files that no live run holds; returns their paths. A parent killed
    outright (SIGKILL, the kernel's out-of-memory killer) unlinks none of its own, and on tmpfs
    each holds its size of memory until the machine restarts: 152 MB a natural knee's, several
    at a time. A pool removes them as it starts (ContactPool). A file is stale when the
    pid in its name runs no process and nobody holds its lock: a run in another pid namespace
    sharing /dev/shm (a container) still holds the lock on its own. The pool's claims file
    (run.ahead.Claims) is locked only while a worker claims, so another namespace's would lose
    its name, which only a replacement worker opens."""
    if fcntl is None:
        return []
    directory = directory or _directory()
    try:
        names = os.listdir(directory)
    except OSError:
        return []
    removed = []
    for name in names:
        pid = name[len(PREFIX):].split('-', 1)[0] if name.startswith(PREFIX) else ''
        if pid.isdigit() and int(pid) > 0 and not _alive(int(pid)) and _unlink_unlocked(os.path.join(directory, name)):
            removed.append(os.path.join(directory, name))
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # another user's
        return True
    return True


def _unlink_unlocked(path: str) -> bool:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:   # gone already, or not ours to open
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        os.unlink(path)
        return True
    except OSError:   # held by a live run, or not ours to remove
        return False
    finally:
        os.close(fd)


class Mapped:
    """A worker's mappings of the cycle files it has written into, kept while the parent reuses
    the files (CycleFiles): mapping one anew each segment faulted in its pages again, some
    47,000 a natural knee's cycle."""

    KEPT = 4

    def __init__(self):
        self._open = {}

    def get(self, spec: SlabSpec) -> mmap.mmap:
        mapping = self._open.pop(spec.token, None)
        if mapping is None:
            fd = os.open(spec.path, os.O_RDWR)
            try:
                mapping = mmap.mmap(fd, spec.size)
            finally:
                os.close(fd)
        self._open[spec.token] = mapping   # most recently used last
        while len(self._open) > self.KEPT:
            self._open.pop(next(iter(self._open))).close()
        return mapping


_MAPPED = Mapped()


def write_rows(spec: SlabSpec, rows: range, results: dict[str, list]) -> None:
    """Worker side: put each result's per-element arrays at its frame's row, and drop them from
    the result (it travels back without them). An array of another dtype or shape stays put."""
    for (surface, field), view in spec.views(_MAPPED.get(spec)).items():
        for row, result in zip(rows, results[surface]):
            value = getattr(result, field)
            if isinstance(value, np.ndarray) and value.dtype == view.dtype and value.shape == view.shape[1:]:
                view[row] = value
                setattr(result, field, None)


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


class CycleFiles:
    """The parent's cycle files, reused: a file whose cycle is back and whose arrays nobody holds
    any more takes the next cycle of its layout. Reserving a new one zeroed its pages, 0.15 s of
    kernel time a natural-knee cycle (190 MB) in the process that takes in the streams; the
    workers write every row of every field a cycle uses (read_rows gives back only those), so
    what a reused file held before is never read."""

    KEPT = 3

    def __init__(self):
        self._idle = []   # [key, spec, mapping] of files whose cycle is back

    def take(self, key, create) -> tuple[SlabSpec, mmap.mmap] | None:
        """A free file of this layout key, else create()'s."""
        for entry in self._idle:
            if entry[0] == key and _unused(entry[2]):
                self._idle.remove(entry)
                return entry[1], entry[2]
        return create()

    def has_free(self, key) -> bool:
        return any(entry[0] == key and _unused(entry[2]) for entry in self._idle)

    def give_back(self, key, shared) -> None:
        """A cycle's file once its results are assembled (its arrays may still be in use)."""
        self._idle.append([key, *shared])
        while len(self._idle) > self.KEPT:
            _, spec, _ = self._idle.pop(0)
            release(spec)   # its memory goes with the last array of it

    def close(self) -> None:
        for _, spec, _ in self._idle:
            release(spec)
        self._idle = []


def _unused(mapping: mmap.mmap) -> bool:
    """No array maps it: each of its views holds the mapping (the list entry, this call's argument
    and getrefcount's own are the rest)."""
    return sys.getrefcount(mapping) <= 3


def release(spec: SlabSpec) -> None:
    """The name goes; the memory stays while any array still maps it."""
    remove(spec.path)
    fd = _open.pop(spec.token, None)
    if fd is not None:
        os.close(fd)
