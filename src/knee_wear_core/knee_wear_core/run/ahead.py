"""Segments claimed by the pool's workers, and the contact they found ahead of a cycle's damage.

In a progressive run the next cycle waits for the wear of the last one: while the wear is summed
and sent back (a third of a second a natural-knee step, in the parent), the workers would idle.
Most of a kinematic frame's contact does not depend on the damage at all: where each element's
ray meets the other surface (joint.paired.PairedJoint.locate_frames, 56 % of a natural knee's
frame). So the pool hands out the next cycle as soon as it is framed, and the workers find that
part of its segments then (ContactPool.locate); when the damage comes, each worker finishes first
the segments it located itself, then those nobody located, and last those another worker holds,
so little is found twice. A worker keeps what it found by pose (contact.located), so where a
looped cycle comes round again each worker first takes the segments it has found before, which
it finds again at once. The numbers are those of solving the cycle in one go, bit for bit.
"""
import mmap
import os
import weakref

from . import slab

MOST_SEGMENTS = 64
"""The most segments a cycle is handed out in (joint.model.SEGMENTS are fewer)."""


class Claims:
    """Shared flags of the segments handed out (claimed or not), of those taken to locate, and who
    located each, in a small file every process maps.

    A worker changes them under an exclusive flock of the file, which the kernel lets go when
    the process dies, whatever killed it. (Under a multiprocessing lock, a worker killed while
    it held the lock left it held for good: the other worker and the replacement waited on it,
    and the run stopped for want of progress.) Each process takes the lock through a file
    description of its own: one inherited across a fork is the parent's, and a flock does not
    exclude the holders of one description. The file is named as the cycle files are
    (run.slab.PREFIX and this pid), so a run killed outright leaves it for the next to remove."""

    def __init__(self, workers: int = 1):
        self.workers = workers
        fd, self.path = slab.named('claims-')
        os.ftruncate(fd, 3 * MOST_SEGMENTS)
        os.close(fd)
        self._pid = None
        self._attach()
        weakref.finalize(self, _remove, self.path, os.getpid())

    def __getstate__(self) -> dict:   # a spawned worker opens the file itself
        return {'workers': self.workers, 'path': self.path}

    def __setstate__(self, state: dict) -> None:
        self.workers, self.path, self._pid = state['workers'], state['path'], None
        self._attach()

    def _attach(self) -> None:
        """This process's own description and mapping of the file (again after a fork)."""
        if self._pid == os.getpid():
            return
        if self._pid is not None:   # forked: the parent's description, which holds the parent's lock
            os.close(self._fd)
        self._fd = os.open(self.path, os.O_RDWR)
        self._map = mmap.mmap(self._fd, 3 * MOST_SEGMENTS)
        view = memoryview(self._map)
        self.claimed, self.located_by, self.locating = (view[i * MOST_SEGMENTS:(i + 1) * MOST_SEGMENTS]
                                                        for i in range(3))
        self._pid = os.getpid()

    def _held(self):
        self._attach()
        return slab.held(self._fd)

    def close(self) -> None:
        """The file's name goes (the pool, as it stops); the mappings go with their processes."""
        _remove(self.path, os.getpid())

    def reset(self, count: int) -> None:
        """Before a cycle's segments go out; no worker is claiming (every one reported the last done)."""
        if count > MOST_SEGMENTS:
            raise ValueError(f'a cycle in {count} segments: at most {MOST_SEGMENTS}')
        with self._held():
            self.claimed[:count] = bytes(count)

    def reset_located(self, count: int) -> None:
        if count > MOST_SEGMENTS:
            raise ValueError(f'a cycle in {count} segments: at most {MOST_SEGMENTS}')
        with self._held():
            self.locating[:count] = bytes(count)
            self.located_by[:count] = bytes(count)

    def share(self, count: int, worker: int) -> list[int]:
        """The segments a worker takes, but for those it found before: every workers-th from its
        own index first (a cycle's frames come back in order, for run.streamed, and the next
        cycles find each worker the same segments known), then the rest in order."""
        return [*range(worker % self.workers, count, self.workers),
                *(i for i in range(count) if i % self.workers != worker % self.workers)]

    def claim(self, count: int, mine=(), others=(), worker: int = 0) -> int:
        """The index of the next unclaimed segment of `count` (count: none is left): the worker's
        own located ones (`mine`) first, then its share, those another worker located (`others`) last."""
        with self._held():
            for index in (*mine, *(i for i in self.share(count, worker) if i not in mine and i not in others), *others):
                if not self.claimed[index]:
                    self.claimed[index] = 1
                    return index
        return count

    def claim_to_locate(self, count: int, worker: int, known=()) -> int:
        """The next segment of `count` nobody took to locate (count: none is left), those this
        worker has found before (`known`) first."""
        with self._held():
            for index in (*known, *self.share(count, worker)):
                if not self.locating[index]:
                    self.locating[index] = 1
                    self.located_by[index] = worker + 1
                    return index
        return count


def _remove(path: str, owner: int) -> None:
    if os.getpid() == owner:   # never from a forked worker's copy of the object
        slab.remove(path)


class Located:
    """A worker's contact found ahead: of one cycle (its token), per segment start."""

    def __init__(self):
        self.token, self.parts, self.frames = None, [], {}

    def begin(self, token: int, parts: list) -> None:
        self.token, self.parts, self.frames = token, parts, {}

    def take(self, token, parts: list, claims: Claims, worker: int) -> tuple[dict, list, list]:
        """(frames found per segment start, indices of parts this worker located, indices another
        located) for a cycle of this token; nothing for another cycle. Forgets them."""
        if token is None or token != self.token:
            self.begin(None, [])
            return {}, [], []
        frames, theirs = self.frames, {p.start for i, p in enumerate(self.parts)
                                      if claims.located_by[i] not in (0, worker + 1)}
        self.begin(None, [])
        mine = sorted((i for i, part in enumerate(parts) if part.start in frames),
                      key=lambda i: -len(frames[parts[i].start]) / len(parts[i]))   # the most found first, then in order
        others = [i for i, part in enumerate(parts) if part.start in theirs and part.start not in frames]
        return frames, mine, others
