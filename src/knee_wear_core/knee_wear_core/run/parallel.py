"""A cycle's contact segments solved side by side in worker processes.

One Python process runs its Python on one core at a time, and most of a contact frame is
numpy calls on a few thousand elements that hold the interpreter lock, so threads would queue
behind the node's own work (the 1 kHz streams, the executor); processes do not. A worker
builds the joint again from the recipe it was built from (Joint.recipe, a PipelineConfig), once,
then takes a cycle and solves its segments, returning each one's FrameResults. Each worker
claims the next unsolved segment from a counter they share as it finishes one, so a worker the
machine slows (a busy parent, a noisy neighbour) solves fewer, and none waits while segments are
left. The damage goes in and the per-element arrays come back through a file both sides map
(knee_wear_core.run.slab), not pickled through the pipe. The segments are the same however many
workers there are and whichever solves them (knee_wear_core.joint.model.SEGMENTS), so the results are
too, bit for bit.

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

from ..errors import require  # nothing heavy: a spawned worker imports this module first

DEFAULT_WORKERS = 2
"""Worker processes by default (PipelineConfig.contact_workers): this machine class has two cores."""
MAX_WORKERS = 64

NICENESS = 5
"""Workers yield the CPU to their parent: in knee-sim run it takes in the 1 kHz streams and runs
the executor that carries each cycle's results on, work the next cycle waits for."""

PAINTERS = 2
"""Processes that draw the pictures at the end (submit_call): they import the plotting stack as
they start, at PAINTER_NICENESS, so its half second of CPU each comes out of the idle time of a
run rather than out of the workers' first cycle (imported in a worker, it took the interpreter
lock from the solve: the first step of knee-sim run came 0.62 s after the replay began, against
0.53 s with painters)."""
PAINTER_NICENESS = 19

_joints = {}   # in a worker: recipe -> the joint it builds


class ContactPool:
    """Worker processes solving contact segments of joints built by pipeline.build_joint.

    Each worker has a pipe of its own: the calling thread writes a cycle straight into it and
    reads the results straight out of it. (Through a ProcessPoolExecutor, a segment passed two
    of the parent's threads each way; in knee-sim run, with the streams and the executor busy
    in the parent, that took 20 ms a cycle before a worker began.) The workers share a counter
    of the cycle's segments claimed, so they need no word from the parent between segments.
    One cycle is in flight at a time: submit_cycle again only once the last one is finished."""

    def __init__(self, workers: int, recipe=None):
        """recipe: the config of the joint to build in every worker as it starts; without it the
        workers import and wait for warm(), so a pool can start before its config is known."""
        require(workers >= 1, f'a contact pool needs at least one worker, got {workers}')
        self.workers = workers
        context = multiprocessing.get_context(start_method())
        self._warmed = False
        self._slabs = set()      # the files of cycles being solved
        self._spare = None       # (layout key, slab.create's result) made ahead for the next cycle
        self._pending = {}       # connection -> True until its worker has claimed past the cycle's last segment
        self._claims = context.Value('i', 0)   # the segments of the cycle in flight claimed so far
        self._connections, self._processes = [], []
        for index in range(workers):
            mine, theirs = context.Pipe()
            process = context.Process(target=_serve, args=(theirs, index, self._claims), name=f'contact worker {index}',
                                      daemon=True)
            process.start()
            theirs.close()
            self._connections.append(mine)
            self._processes.append(process)
        painters = min(workers, PAINTERS)
        self._painters = ProcessPoolExecutor(painters, mp_context=context, initializer=_start_painter)
        for _ in range(painters):
            self._painters.submit(int)  # start them now, to import while the run goes on
        if recipe is not None:
            self.warm(recipe)

    def warm(self, recipe) -> None:
        """Each worker builds the joint of this recipe as soon as it has started up (a pool made
        without a recipe builds none before this: submit_cycle calls it if need be)."""
        self._warmed = True
        for connection in self._connections:
            connection.send(('warm', recipe))

    def run_cycle(self, joint, cycle):
        """joint.run_cycle_with_results(cycle), at the damage joint holds now, on the workers."""
        return self.submit_cycle(joint, cycle)()

    def submit_cycle(self, joint, cycle):
        """Start run_cycle; returns the call that waits for it (the caller may work meanwhile)."""
        from . import slab
        from ..joint.model import segments
        require(joint.recipe is not None, 'a contact pool solves only joints made by pipeline.build_joint')
        require(not any(self._pending.values()), 'a contact pool solves one cycle at a time: finish the last first')
        if not self._warmed:
            self.warm(joint.recipe)
        damage = {s.name: (s.elements.wear_depth_mm, s.elements.creep_mm) for s in joint.surfaces}
        parts = segments(len(cycle))
        key = (len(cycle), tuple((s.name, len(s.elements)) for s in joint.surfaces))
        shared = self._take_spare(key)
        spec = shared[0] if shared is not None else None
        if spec is not None:
            self._slabs.add(spec)
            slab.write_damage(spec, shared[1], damage)
            damage = None  # the workers read it from the file
        starts = joint.segment_starts(cycle)
        with self._claims.get_lock():   # no worker is claiming: every one reported the last cycle done
            self._claims.value = 0
        for connection in self._connections:
            self._pending[connection] = True
            connection.send(('cycle', joint.recipe, cycle, parts, starts, damage, spec))
        self._make_spare(key)  # while the workers solve: reserving the file zeroes 25 MB

        def finish():
            try:
                done = self._collect(parts)
            finally:
                if spec is not None:
                    slab.release(spec)
                    self._slabs.discard(spec)
            if spec is None:
                return joint.assemble(cycle, done)
            return joint.assemble(cycle, done, slab.read_rows(spec, shared[1], parts, done))
        return finish

    def _take_spare(self, key):
        """The file made ahead for a cycle of this layout, or a new one (slab.create)."""
        from . import slab
        spare, self._spare = self._spare, None
        if spare is not None and spare[0] == key:
            return spare[1]
        _discard(spare)
        return slab.create(key[0], dict(key[1]))

    def _make_spare(self, key) -> None:
        from . import slab
        self._spare = (key, slab.create(key[0], dict(key[1])))

    def _collect(self, parts: list) -> list:
        """Every segment's results, in segment order; a worker's error is raised here.

        Waits until every worker has claimed past the last segment, so none is still claiming
        when the next cycle resets the counter."""
        from multiprocessing.connection import wait
        found, failure = {}, None
        while any(self._pending.values()):
            for connection in wait([c for c, left in self._pending.items() if left]):
                try:
                    kind, part, payload, last = connection.recv()
                except (EOFError, OSError):  # the worker is gone
                    index = self._connections.index(connection)
                    self._pending[connection] = False
                    failure = failure or RuntimeError(
                        f'contact worker {index} ended unexpectedly (exit code {self._processes[index].exitcode})')
                    continue
                self._pending[connection] = not last
                if kind == 'error':
                    failure = failure or payload
                elif kind == 'done':
                    found[part] = payload
        if failure is not None:
            raise failure
        return [found[part] for part in parts]

    def submit_call(self, function, *args):
        """A picture to draw (a module-level function and picklable arguments) on the painter
        processes, whose plotting stack is imported (PAINTERS); returns its Future."""
        return self._painters.submit(function, *args)

    def close(self) -> None:
        """Stop the workers; one still solving a cycle nobody finished is ended at once."""
        from . import slab
        for spec in list(self._slabs):  # cycles begun and never finished
            slab.release(spec)
        _discard(self._spare)
        self._spare = None
        for connection, process in zip(self._connections, self._processes):
            if self._pending.get(connection):
                process.terminate()
                continue
            try:
                connection.send(('stop', None))
            except OSError:
                pass
        for connection, process in zip(self._connections, self._processes):
            process.join(timeout=5)
            if process.is_alive():
                process.terminate()
                process.join()
            connection.close()
        self._pending.clear()
        self._painters.shutdown(wait=True, cancel_futures=True)


def start_method() -> str:
    """'fork' in a single-threaded process on Linux, else 'spawn' (see the module docstring)."""
    try:
        alone = len(os.listdir('/proc/self/task')) == 1
    except FileNotFoundError:   # not Linux
        return 'spawn'
    return 'fork' if alone and 'fork' in multiprocessing.get_all_start_methods() else 'spawn'


def _serve(connection, index: int, claims) -> None:
    """A worker: build joints on ('warm', recipe); on ('cycle', ...) claim and solve segments
    one at a time, sending each one's results back as it is done (with whether it was this
    worker's last), until ('stop', None) or the pipe closes."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    os.nice(NICENESS)
    from . import slab
    from ..experiments import studies  # noqa: F401  (the engines' imports are most of a cold start)
    while True:
        try:
            kind, *message = connection.recv()
        except EOFError:
            return
        if kind == 'stop':
            return
        if kind == 'warm':
            if message[0] is not None:  # the BVH too, built now rather than in the first frame
                joint_for(message[0]).primary.pair.engine  # noqa: B018
            continue
        recipe, cycle, parts, starts, damage, spec = message
        claimed, loaded = _claim(claims), False
        if claimed >= len(parts):
            connection.send(('none', None, None, True))
        while claimed < len(parts):
            part = parts[claimed]
            try:
                joint = joint_for(recipe)
                if not loaded:  # the cycle's damage, once, however many segments this worker solves
                    joint.set_damage(damage if damage is not None else slab.read_damage(spec))
                    loaded = True
                reply = ('done', part, _run_segment(joint, cycle, part, starts.get(part.start), spec))
            except Exception as error:  # the parent raises it; a worker keeps serving
                reply = ('error', part, _picklable(error))
            claimed = _claim(claims)  # before replying: the last reply means this worker claims no more
            connection.send((*reply, claimed >= len(parts)))


def _discard(spare) -> None:
    """A file made ahead (ContactPool._make_spare) that no cycle will use: unlinked and unmapped."""
    if spare is not None and spare[1] is not None:
        from . import slab
        slab.release(spare[1][0])
        spare[1][1].close()


def _claim(claims) -> int:
    """The index of the next segment nobody has claimed (past the last: none is left)."""
    with claims.get_lock():
        index = claims.value
        claims.value = index + 1
    return index


def _picklable(error: Exception) -> Exception:
    import pickle
    try:
        pickle.dumps(error)
        return error
    except Exception:
        return RuntimeError(f'{type(error).__name__}: {error}')


def _start_painter() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.nice(PAINTER_NICENESS)
    from .report import import_plotting
    import_plotting()


def joint_for(recipe):
    """In a worker or painter: the joint of this recipe, built on first use and kept."""
    if recipe not in _joints:
        _joints[recipe] = recipe.build_joint()
    return _joints[recipe]


def _run_segment(joint, cycle, part: range, start, spec=None):
    """start: the free DOFs to begin from (Joint.segment_starts); spec: the cycle's shared file."""
    from . import slab
    results = joint.run_frames(cycle, part, start)
    if spec is not None:
        slab.write_rows(spec, part, results)  # the per-element arrays go back through the file
    return results
