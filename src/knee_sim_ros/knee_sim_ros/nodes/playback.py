"""Bag time to wall time for replay, under rate changes, pauses and seeks (no ROS).

The schedule depends only on the start wall time, the rate history and the bag, so two replay
instances given the same start time publish every message at the same wall time.
"""
from dataclasses import dataclass

from knee_wear_core.errors import require


@dataclass
class PlaybackClock:
    anchor_bag_ns: int
    anchor_wall_ns: int
    rate: float = 1.0
    paused: bool = False

    def __post_init__(self):
        check_rate(self.rate)

    def bag_now(self, wall_ns: int) -> int:
        if self.paused:
            return self.anchor_bag_ns
        return self.anchor_bag_ns + int(round((wall_ns - self.anchor_wall_ns) * self.rate))

    def wall_at(self, bag_ns: int) -> int | None:
        """Wall time at which bag_ns plays, None while paused."""
        if self.paused:
            return None
        return self.anchor_wall_ns + int(round((bag_ns - self.anchor_bag_ns) / self.rate))

    def set_rate(self, rate: float, wall_ns: int) -> None:
        check_rate(rate)
        self._reanchor(wall_ns)
        self.rate = rate

    def pause(self, wall_ns: int) -> None:
        self._reanchor(wall_ns)
        self.paused = True

    def resume(self, wall_ns: int) -> None:
        self.anchor_wall_ns = wall_ns
        self.paused = False

    def jump(self, bag_ns: int, wall_ns: int) -> None:
        """Seek: bag_ns plays now (or first, once resumed)."""
        self.anchor_bag_ns, self.anchor_wall_ns = bag_ns, wall_ns

    def _reanchor(self, wall_ns: int) -> None:
        self.anchor_bag_ns = self.bag_now(wall_ns)
        self.anchor_wall_ns = wall_ns


def check_rate(rate: float) -> None:
    require(rate > 0 and rate == rate and rate != float('inf'), f'rate must be a finite number > 0, got {rate}')


def parse_remaps(entries) -> dict[str, str]:
    """'from:=to' pairs, as ros2 bag play --remap takes them."""
    table = {}
    for entry in entries:
        source, sep, target = entry.partition(':=')
        require(bool(sep and source and target), f'remap entry {entry!r} is not of the form /from:=/to')
        table[source] = target
    return table
