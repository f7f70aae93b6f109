"""A cycle's contact segments solved side by side in worker processes.

One Python process runs its Python on one core at a time, and most of a contact frame is
numpy calls on a few thousand elements that hold the interpreter lock, so threads would queue
behind the node's own work (the 1 kHz streams, the executor); processes do not. A worker builds the joint again from the recipe it was
built from (Joint.recipe, a PipelineConfig), once, then takes (cycle, segment, damage) and
returns the segment's FrameResults. The segments are the same however many workers there are
(knee_wear_core.joint.SEGMENTS), so the results are too, bit for bit. Workers are spawned, not
forked (the parent may be running DDS threads), and import the engines as soon as they start,
so a pool made early is warm by the first cycle.
"""
import multiprocessing
import os
import signal
from concurrent.futures import ProcessPoolExecutor

from .errors import require  # nothing heavy: a command makes its pool before it imports the engines

DEFAULT_WORKERS = 2
MAX_WORKERS = 64
"""Worker processes by default (PipelineConfig.contact_workers): this machine class has two cores."""

NICENESS = 5
"""Workers yield the CPU to their parent: in knee-sim run it takes in the 1 kHz streams and runs
the executor that carries each cycle's results on, work the next cycle waits for."""

_joints = {}   # in a worker: recipe -> the joint it builds


class ContactPool:
    """Worker processes solving contact segments of joints built by pipeline.build_joint."""

    def __init__(self, workers: int, recipe=None):
        """recipe: the config of the joint to build in every worker as it starts; without it the
        workers import and wait for warm(), so a pool can start before its config is known."""
        require(workers >= 1, f'a contact pool needs at least one worker, got {workers}')
        self.workers = workers
        context = multiprocessing.get_context('spawn')
        self._recipes = context.SimpleQueue()   # one per worker, taken as it starts up
        self._warmed = False
        self._executor = ProcessPoolExecutor(workers, mp_context=context, initializer=_start,
                                             initargs=(self._recipes,))
        if recipe is not None:
            self.warm(recipe)
        for _ in range(workers):
            self._executor.submit(int)  # start the processes now, not at the first cycle

    def warm(self, recipe) -> None:
        """Each worker builds the joint of this recipe as soon as it has started up (a pool made
        without a recipe takes no work before this: submit_cycle calls it if need be)."""
        self._warmed = True
        for _ in range(self.workers):
            self._recipes.put(recipe)

    def run_cycle(self, joint, cycle):
        """joint.run_cycle_with_results(cycle), at the damage joint holds now, on the workers."""
        return self.submit_cycle(joint, cycle)()

    def submit_cycle(self, joint, cycle):
        """Start run_cycle; returns the call that waits for it (the caller may work meanwhile)."""
        from .joint import segments
        require(joint.recipe is not None, 'a contact pool solves only joints made by pipeline.build_joint')
        if not self._warmed:
            self.warm(joint.recipe)
        damage = {s.name: (s.elements.wear_depth_mm, s.elements.creep_mm) for s in joint.surfaces}
        futures = [self._executor.submit(_run_segment, joint.recipe, cycle, part, damage)
                   for part in segments(len(cycle))]
        return lambda: joint.assemble(cycle, [future.result() for future in futures])

    def close(self) -> None:
        for _ in range(self.workers):
            self._recipes.put(None)  # releases workers still waiting for a recipe
        self._executor.shutdown(wait=True, cancel_futures=True)


def _start(recipes) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    os.nice(NICENESS)
    from . import pipeline, studies  # noqa: F401  (the engines' imports are most of a cold start)
    recipe = recipes.get()
    if recipe is not None:
        _joint_for(recipe)


def _joint_for(recipe):
    if recipe not in _joints:
        from .pipeline import build_joint
        joint = _joints[recipe] = build_joint(recipe)
        joint.primary.pair.engine  # noqa: B018 (the BVH, built now rather than in the first frame)
    return _joints[recipe]


def _run_segment(recipe, cycle, part: range, damage: dict):
    joint = _joint_for(recipe)
    joint.set_damage(damage)
    return joint.run_frames(cycle, part)
