"""A cycle's contact segments solved side by side in worker processes.

One Python process runs its Python on one core at a time, and most of a contact frame is
numpy calls on a few thousand elements that hold the interpreter lock, so threads would queue
behind the node's own work (the 1 kHz streams, the executor); processes do not. A worker builds the joint again from the recipe it was
built from (Joint.recipe, a PipelineConfig), once, then takes (cycle, segment, damage) and
returns the segment's FrameResults, their per-element arrays written into a file the parent maps
(knee_wear_core.slab) rather than pickled through the pipe. The segments are the same however many workers there are
(knee_wear_core.joint.SEGMENTS), so the results are too, bit for bit.

Workers are forked when the parent has no thread but its main one (on Linux): a command makes
its pool once it has imported the engines and before it starts rclpy, so the workers begin with
those imports done (half a second of CPU each on a two-core machine) instead of repeating them.
A process with other threads (DDS, a test run) spawns its workers instead, since a fork copies
no thread and perhaps a held lock; spawned workers import the engines as soon as they start.
"""
import multiprocessing
import os
import signal
from concurrent.futures import ProcessPoolExecutor

from .errors import require  # nothing heavy: a spawned worker imports this module first

DEFAULT_WORKERS = 2
"""Worker processes by default (PipelineConfig.contact_workers): this machine class has two cores."""
MAX_WORKERS = 64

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
        context = multiprocessing.get_context(start_method())
        self._recipes = context.SimpleQueue()   # one per worker, taken as it starts up
        self._warmed = False
        self._slabs = set()   # the files of cycles being solved
        self._executor = ProcessPoolExecutor(workers, mp_context=context, initializer=_start,
                                             initargs=(self._recipes,))
        if recipe is not None:
            self.warm(recipe)
        for _ in range(workers):
            self._executor.submit(int)  # start the processes now, not at the first cycle

    def warm(self, recipe) -> None:
        """Each worker builds the joint of this recipe as soon as it has started up (a pool made
        without a recipe takes no work before this: submit_cycle calls it if need be). None
        lets the workers start with no joint."""
        self._warmed = True
        for _ in range(self.workers):
            self._recipes.put(recipe)

    def run_cycle(self, joint, cycle):
        """joint.run_cycle_with_results(cycle), at the damage joint holds now, on the workers."""
        return self.submit_cycle(joint, cycle)()

    def submit_cycle(self, joint, cycle):
        """Start run_cycle; returns the call that waits for it (the caller may work meanwhile)."""
        from . import slab
        from .joint import segments
        require(joint.recipe is not None, 'a contact pool solves only joints made by pipeline.build_joint')
        if not self._warmed:
            self.warm(joint.recipe)
        damage = {s.name: (s.elements.wear_depth_mm, s.elements.creep_mm) for s in joint.surfaces}
        parts = segments(len(cycle))
        shared = slab.create(len(cycle), {s.name: len(s.elements) for s in joint.surfaces})
        spec = shared[0] if shared is not None else None
        if spec is not None:
            self._slabs.add(spec)
        futures = [self._executor.submit(_run_segment, joint.recipe, cycle, part, damage, spec) for part in parts]

        def finish():
            try:
                done = [future.result() for future in futures]
            finally:
                if spec is not None:
                    slab.release(spec)
                    self._slabs.discard(spec)
            if spec is None:
                return joint.assemble(cycle, done)
            for part, results in zip(parts, done):
                slab.read_rows(spec, shared[1], part, results)
            return joint.assemble(cycle, done, slab.whole_blocks(spec, shared[1], parts, done))
        return finish

    def submit_call(self, function, *args):
        """Other work for the workers (a module-level function and picklable arguments), e.g. the
        pictures at the end of a run, when the contact is done; returns its Future."""
        if not self._warmed:  # workers still waiting for a recipe: let them start without one
            self.warm(None)
        return self._executor.submit(function, *args)

    def close(self) -> None:
        from . import slab
        for spec in list(self._slabs):  # cycles begun and never finished
            slab.release(spec)
        for _ in range(self.workers):
            self._recipes.put(None)  # releases workers still waiting for a recipe
        self._executor.shutdown(wait=True, cancel_futures=True)


def start_method() -> str:
    """'fork' in a single-threaded process on Linux, else 'spawn' (see the module docstring)."""
    try:
        alone = len(os.listdir('/proc/self/task')) == 1
    except FileNotFoundError:   # not Linux
        return 'spawn'
    return 'fork' if alone and 'fork' in multiprocessing.get_all_start_methods() else 'spawn'


def _start(recipes) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    os.nice(NICENESS)
    from . import pipeline, studies  # noqa: F401  (the engines' imports are most of a cold start)
    recipe = recipes.get()
    if recipe is not None:
        _joint_for(recipe)
        import threading

        from .report import import_plotting   # for the pictures at the end (submit_call), meanwhile
        threading.Thread(target=import_plotting, name='import plotting', daemon=True).start()


def _joint_for(recipe):
    if recipe not in _joints:
        from .pipeline import build_joint
        joint = _joints[recipe] = build_joint(recipe)
        joint.primary.pair.engine  # noqa: B018 (the BVH, built now rather than in the first frame)
    return _joints[recipe]


def _run_segment(recipe, cycle, part: range, damage: dict, spec=None):
    joint = _joint_for(recipe)
    joint.set_damage(damage)
    results = joint.run_frames(cycle, part)
    if spec is not None:
        from . import slab
        slab.write_rows(spec, part, results)  # the per-element arrays go back through the file
    return results
