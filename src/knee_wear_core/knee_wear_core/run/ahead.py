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
import multiprocessing

MOST_SEGMENTS = 64
"""The most segments a cycle is handed out in (joint.model.SEGMENTS are fewer)."""


class Claims:
    """Shared flags of the segments handed out (claimed or not), of those taken to locate, and who
    located each; made spawn-ready, since a replacement worker may be spawned."""

    def __init__(self, workers: int = 1):
        self.workers = workers
        context = multiprocessing.get_context('spawn')
        self.claimed = context.Array('b', MOST_SEGMENTS)
        self.located_by = context.Array('b', MOST_SEGMENTS, lock=False)   # worker index + 1, 0: nobody
        self.locating = context.Array('b', MOST_SEGMENTS)

    def reset(self, count: int) -> None:
        """Before a cycle's segments go out; no worker is claiming (every one reported the last done)."""
        if count > MOST_SEGMENTS:
            raise ValueError(f'a cycle in {count} segments: at most {MOST_SEGMENTS}')
        with self.claimed.get_lock():
            self.claimed[:count] = bytes(count)

    def reset_located(self, count: int) -> None:
        if count > MOST_SEGMENTS:
            raise ValueError(f'a cycle in {count} segments: at most {MOST_SEGMENTS}')
        with self.locating.get_lock():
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
        with self.claimed.get_lock():
            for index in (*mine, *(i for i in self.share(count, worker) if i not in mine and i not in others), *others):
                if not self.claimed[index]:
                    self.claimed[index] = 1
                    return index
        return count

    def claim_to_locate(self, count: int, worker: int, known=()) -> int:
        """The next segment of `count` nobody took to locate (count: none is left), those this
        worker has found before (`known`) first."""
        with self.locating.get_lock():
            for index in (*known, *self.share(count, worker)):
                if not self.locating[index]:
                    self.locating[index] = 1
                    self.located_by[index] = worker + 1
                    return index
        return count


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
