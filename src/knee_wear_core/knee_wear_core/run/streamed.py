"""A cycle's element arrays given out frame range by frame range, as soon as the frames and every
frame before them are solved, while the workers solve the rest (ContactPool.submit_cycle's
on_frames).

In a progressive run the next cycle waits for the wear of this one, which the wear node sums
from the element clouds: built and published all at once when the cycle was back, they were a
sequence the workers idled through (a third of a natural-knee step, in the process that also
takes them in). Given out as the segments come back, in frame order, all but the cycle's last
frames go out while the workers still solve; the caller sends the rest once it has the cycle.
Only the per-element arrays the clouds carry are given (views of the cycle's file, valid while
the call lasts: copy what is kept), and only where the workers solve the sliding velocities
with the pressures (joint.paired); elsewhere nothing is given out early.
"""
FIELDS = ('pressure_mpa', 'sliding_velocity_mm_s')


class FramesOut:
    """The frames of a cycle's segments `parts` given to on_frames(frames, {surface: (pressure_mpa
    (k, n), sliding_velocity_mm_s (k, n, 3))}) in order, from the cycle file's views."""

    def __init__(self, on_frames, parts: list, arrays: dict):
        self.on_frames, self.parts, self.arrays = on_frames, parts, arrays
        self.given, self.error = 0, None   # parts given out; what on_frames raised (the caller's to raise)

    @classmethod
    def of(cls, on_frames, parts: list, views: dict | None, surfaces: list) -> 'FramesOut | None':
        """None where nothing can be given early: no on_frames, no cycle file, or a file without the
        fields (the velocities are found in the parent, from the whole cycle)."""
        if on_frames is None or views is None or not all((s, f) in views for s in surfaces for f in FIELDS):
            return None
        return cls(on_frames, parts, {s: tuple(views[(s, f)] for f in FIELDS) for s in surfaces})

    def solved(self, found) -> None:
        """A segment is back (found: the parts back so far). Gives out the frames solved in order
        since the last given, unless they run to the cycle's end: the caller has those at once."""
        k = self.given
        while k < len(self.parts) and self.parts[k] in found:
            k += 1
        if k == self.given or k == len(self.parts) or self.error is not None:
            return
        start, stop = self.parts[self.given].start, self.parts[k - 1].stop
        self.given = k
        try:
            self.on_frames(range(start, stop), {s: (p[start:stop], v[start:stop]) for s, (p, v) in self.arrays.items()})
        except Exception as error:   # raised once the cycle is collected: the workers are not left claiming
            self.error = error
