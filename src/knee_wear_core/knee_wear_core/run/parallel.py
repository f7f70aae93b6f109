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
import sys

from ..errors import require  # nothing heavy: a spawned worker imports this module first
from .lifeline import start_method  # noqa: F401  (the pool's: how its workers start)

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

REPLACEMENTS = 2
"""Rounds of a cycle whose lost segments are solved again on replacement workers; a cycle whose
segments are still missing after them is refused (WorkerLost), and the run stops."""

_joints = {}   # in a worker: recipe -> the joint it builds


class WorkerLost(RuntimeError):
    """A contact worker ended, and so did the replacements started for it."""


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
        from . import slab
        slab.remove_stale()   # the cycle files of a run killed outright before
        self.workers = workers
        context = multiprocessing.get_context(start_method())
        self._warmed = False
        self._slabs = set()      # the files of cycles being solved
        self._spare = None       # (layout key, slab.create's result) made ahead for the next cycle
        self._files, self._made = None, {}   # slab.CycleFiles: the files back from their cycles; files made per layout
        self._reserving = None   # the thread making the first cycle's file (reserve)
        self._pending = {}       # connection -> True until its worker has claimed past the cycle's last segment
        # the segments of the cycle in flight claimed so far, in a file a spawned replacement opens too
        from .ahead import Claims
        self._claims = Claims(workers)
        self._located, self._token = None, 0   # (cycle, token) handed out to locate ahead (locate)
        self._frames_out = None  # run.streamed.FramesOut of the cycle in flight
        self._connections, self._processes = [None] * workers, [None] * workers
        self._recipe, self._cycle = recipe, None   # what a replacement worker is given
        for index in range(workers):
            self._start_worker(index, context)
        from .painters import Painters
        self._painters = Painters(min(workers, PAINTERS), context, _start_painter)
        if recipe is not None:
            self.warm(recipe)

    def _start_worker(self, index: int, context) -> None:
        from .lifeline import started_here
        mine, theirs = context.Pipe()
        process = context.Process(target=_serve, args=(theirs, index, self._claims, started_here()),
                                  name=f'contact worker {index}', daemon=True)
        process.start()
        theirs.close()
        self._connections[index], self._processes[index] = mine, process

    def _replace(self, index: int) -> None:
        """A new worker in place of a dead one, told the recipe: spawned when this process has
        threads (start_method), so it takes some seconds to import and build its joint."""
        old = self._processes[index]
        old.join(timeout=1)
        print(f'contact worker {index} ended unexpectedly (exit code {old.exitcode}): replaced', file=sys.stderr)
        self._pending.pop(self._connections[index], None)
        self._connections[index].close()
        self._start_worker(index, multiprocessing.get_context(start_method()))
        if self._recipe is not None:
            _send(self._connections[index], ('warm', self._recipe))  # one dead at once is found as the others are

    def _replace_dead(self) -> None:
        for index, process in enumerate(self._processes):
            if not process.is_alive():
                self._replace(index)

    def warm(self, recipe) -> None:
        """Each worker builds the joint of this recipe as soon as it has started up (a pool made
        without a recipe builds none before this: submit_cycle calls it if need be)."""
        self._warmed, self._recipe = True, recipe
        for connection in self._connections:
            _send(connection, ('warm', recipe))

    def run_cycle(self, joint, cycle):
        """joint.run_cycle_with_results(cycle), at the damage joint holds now, on the workers."""
        return self.submit_cycle(joint, cycle)()

    def submit_cycle(self, joint, cycle, on_frames=None):
        """Start run_cycle; returns the call that waits for it (the caller may work meanwhile).
        on_frames: given the frames solved in order while the rest are solved (run.streamed)."""
        from . import slab
        from .streamed import FramesOut
        from ..joint.model import segments
        require(joint.recipe is not None, 'a contact pool solves only joints made by pipeline.build_joint')
        require(not any(self._pending.values()), 'a contact pool solves one cycle at a time: finish the last first')
        self._replace_dead()
        if not self._warmed:
            self.warm(joint.recipe)
        damage = {s.name: (s.elements.wear_depth_mm, s.elements.creep_mm) for s in joint.surfaces}
        parts = segments(len(cycle))
        key = _layout_key(joint, len(cycle))
        shared = self._take_spare(key)
        spec = shared[0] if shared is not None else None
        if spec is not None:
            self._slabs.add(spec)
            slab.write_damage(spec, shared[1], damage)
            damage = None  # the workers read it from the file
        starts = joint.segment_starts(cycle)
        token = self._located[1] if self._located is not None and self._located[0] is cycle else None
        self._located = None
        self._cycle = (joint.recipe, cycle, starts, damage, spec, token)
        self._frames_out = FramesOut.of(on_frames, parts, spec.views(shared[1]) if spec is not None else None,
                                        [s.name for s in joint.surfaces])
        self._hand_out(parts)
        if self._made.get(key, 0) <= slab.CycleFiles.KEPT and not self._cycle_files().has_free(key):
            self._make_spare(key)  # while the workers solve: reserving a file zeroes it (190 MB a natural knee's cycle)

        def finish():
            nonlocal shared
            try:
                done = self._collect(parts)
            except BaseException:
                if spec is not None:
                    slab.release(spec)
                    self._slabs.discard(spec)
                raise
            finally:
                given, self._frames_out = self._frames_out, None   # its views let go of the file
            if given is not None and given.error is not None:
                raise given.error
            if spec is None:
                return joint.assemble(cycle, done)
            rows = slab.read_rows(spec, shared[1], parts, done)
            self._slabs.discard(spec)
            self._cycle_files().give_back(key, shared)  # the next cycles reuse it once its arrays are let go
            shared = None   # only the arrays hold it now
            return joint.assemble(cycle, done, rows)
        return finish

    def locate(self, joint, cycle) -> bool:
        """Begin finding the cycle's contact that no damage changes (run.ahead), on the workers now,
        while the caller sums the last cycle's wear; submit_cycle of this same cycle then finishes
        it. False (nothing begun) for a joint or cycle that cannot be located ahead, or while a
        cycle is in flight."""
        from ..joint.model import segments
        if joint.recipe is None or not joint.locates(cycle) or \
                any(self._pending.values()):
            return False
        if not self._warmed:
            self.warm(joint.recipe)
        self._token += 1
        self._located = (cycle, self._token)
        parts = segments(len(cycle))
        self._claims.reset_located(len(parts))
        for connection in self._connections:
            _send(connection, ('locate', joint.recipe, cycle, parts, self._token))
        return True

    def reserve(self, joint, frames: int) -> None:
        """Make the first cycle's file now, on a thread of its own (the kernel zeroes its pages, 0.15 s
        a natural knee's, while the caller sets up its graph), rather than as the first cycle is handed out."""
        import threading
        if self._spare is None and self._reserving is None:
            key = _layout_key(joint, frames)
            self._reserving = threading.Thread(target=self._make_spare, args=(key,), name='cycle file', daemon=True)
            self._reserving.start()

    def _take_spare(self, key):
        """The file made ahead for a cycle of this layout, or one back from an earlier cycle and
        free, or a new one (slab.create)."""
        if self._reserving is not None:
            self._reserving.join()
            self._reserving = None
        spare, self._spare = self._spare, None
        if spare is not None and spare[0] == key:
            return spare[1]
        _discard(spare)
        return self._cycle_files().take(key, lambda: self._create(key))

    def _make_spare(self, key) -> None:
        self._spare = (key, self._create(key))

    def _create(self, key):
        from . import slab
        self._made[key] = self._made.get(key, 0) + 1
        return slab.create(key[0], dict(key[1]), dict(key[2]))

    def _cycle_files(self):
        if self._files is None:
            from . import slab
            self._files = slab.CycleFiles()
        return self._files

    def _hand_out(self, parts: list) -> None:
        """The cycle's segments `parts` to every worker, which claim them one by one."""
        recipe, cycle, starts, damage, spec, token = self._cycle
        self._claims.reset(len(parts))   # no worker is claiming: every one reported the last cycle done
        for connection in self._connections:
            self._pending[connection] = True
            _send(connection, ('cycle', recipe, cycle, parts, starts, damage, spec, token))

    def _collect(self, parts: list) -> list:
        """Every segment's results, in segment order; a worker's error is raised here.

        A worker that dies (its pipe ends at once, whatever killed it) is replaced, and the
        segments it had claimed and not finished are solved again, on every worker: segments do
        not depend on who solves them, so the results are the same bit for bit. Waits until
        every worker has claimed past the last segment, so none is still claiming when the next
        cycle resets the counter."""
        found, failure, lost = {}, None, []
        for _ in range(REPLACEMENTS + 1):
            failure, lost = self._gather(found, failure)
            missing = [part for part in parts if part not in found]
            if failure is not None or not lost:
                break
            for index in lost:
                self._replace(index)
            if missing:
                self._hand_out(missing)
        else:
            failure = WorkerLost(f'contact workers {sorted(set(lost))} ended unexpectedly, and so did their '
                                 f'replacements ({len(missing)} segments of the cycle unsolved)')
        if failure is not None:
            raise failure
        return [found[part] for part in parts]

    def _gather(self, found: dict, failure) -> tuple:
        """Replies until no worker is left claiming: (the first error, the indices of workers that died)."""
        from multiprocessing.connection import wait
        lost = []
        while any(self._pending.values()):
            for connection in wait([c for c, left in self._pending.items() if left]):
                try:
                    kind, part, payload, last = connection.recv()
                except (EOFError, OSError):  # the worker is gone
                    self._pending[connection] = False
                    lost.append(self._connections.index(connection))
                    continue
                self._pending[connection] = not last
                if kind == 'error':
                    failure = failure or payload
                elif kind == 'done':
                    found[part] = payload
                    if self._frames_out is not None:
                        self._frames_out.solved(found)
        return failure, lost

    def submit_call(self, function, *args):
        """A picture to draw (a module-level function and picklable arguments) on the painter
        processes, whose plotting stack is imported (PAINTERS); returns its painters.Drawing."""
        return self._painters.submit(function, *args)

    def close(self) -> None:
        """Stop the workers; one still solving a cycle nobody finished is ended at once."""
        from . import slab
        if self._reserving is not None:
            self._reserving.join()
            self._reserving = None
        for spec in list(self._slabs):  # cycles begun and never finished
            slab.release(spec)
        _discard(self._spare)
        self._spare = None
        if self._files is not None:
            self._files.close()
        for connection, process in zip(self._connections, self._processes):
            if self._pending.get(connection):
                process.kill()   # it ignores SIGTERM (_ignore_stop_signals)
                continue
            _send(connection, ('stop', None))
        for connection, process in zip(self._connections, self._processes):
            process.join(timeout=5)
            if process.is_alive():
                process.kill()
                process.join()
            connection.close()
        self._pending.clear()
        self._painters.shutdown()
        self._claims.close()


def _send(connection, message) -> None:
    """To a worker; one that has died is found out by its pipe's end (_gather, _replace_dead)."""
    try:
        connection.send(message)
    except OSError:
        pass


def _serve(connection, index: int, claims, parent: dict) -> None:
    """A worker: build joints on ('warm', recipe); on ('cycle', ...) claim and solve segments
    one at a time, sending each one's results back as it is done (with whether it was this
    worker's last), until ('stop', None) or the pipe closes, or the parent ends (lifeline)."""
    from .lifeline import bind_to_parent
    bind_to_parent(**parent)
    _ignore_stop_signals(signal.SIGTERM)
    os.nice(NICENESS)
    from . import slab
    from .ahead import Located
    from ..experiments import studies  # noqa: F401  (the engines' imports are most of a cold start)
    located = Located()
    while True:
        try:
            kind, *message = connection.recv()
        except EOFError:
            return
        if kind == 'stop':
            return
        if kind == 'warm':
            if message[0] is not None:  # the BVHs and culls too, built now rather than in the first frame
                warm_joint(joint_for(message[0]))
            continue
        if kind == 'locate':
            _locate(located, claims, index, connection.poll, *message)
            continue
        recipe, cycle, parts, starts, damage, spec, token = message
        found, mine, others = located.take(token, parts, claims, index)
        mine = mine + _known(recipe, cycle, parts, (*mine, *others))
        claimed, loaded = claims.claim(len(parts), mine, others, index), False
        if claimed >= len(parts):
            connection.send(('none', None, None, True))
        while claimed < len(parts):
            part = parts[claimed]
            try:
                joint = joint_for(recipe)
                if not loaded:  # the cycle's damage, once, however many segments this worker solves
                    joint.set_damage(damage if damage is not None else slab.read_damage(spec))
                    loaded = True
                reply = ('done', part, _run_segment(joint, cycle, part, starts.get(part.start), spec,
                                                    found.pop(part.start, None)))
            except Exception as error:  # the parent raises it; a worker keeps serving
                reply = ('error', part, _picklable(error))
            claimed = claims.claim(len(parts), mine, others, index)  # before replying: the last reply means it claims no more
            connection.send((*reply, claimed >= len(parts)))


def _known(recipe, cycle, parts, taken) -> list:
    """Indices of the parts, but those `taken`, whose contact this worker's joint has kept from
    an earlier step (contact.located), found again at once."""
    joint = _joints.get(recipe)
    if joint is None:
        return []
    return [i for i, part in enumerate(parts) if i not in taken and joint.has_located(cycle, part)]


def _locate(located, claims, index: int, waiting, recipe, cycle, parts, token) -> None:
    """A worker: find the contact of the segments it claims of a cycle handed out ahead (run.ahead),
    until a message is waiting (waiting(): the cycle itself has come, and with it the damage; what
    is not found by then is solved as usual). A failure is left for the cycle itself to raise."""
    located.begin(token, parts)
    joint = joint_for(recipe)
    known = [i for i, part in enumerate(parts) if joint.has_located(cycle, part)]
    claimed = claims.claim_to_locate(len(parts), index, known)
    while claimed < len(parts):
        part = parts[claimed]
        try:
            located.frames[part.start] = joint.locate_frames(cycle, part, until=waiting)
        except Exception:
            claims.located_by[claimed] = 0
        if waiting():
            return
        claimed = claims.claim_to_locate(len(parts), index, known)


def _discard(spare) -> None:
    """A file made ahead (ContactPool._make_spare) that no cycle will use: unlinked and unmapped."""
    if spare is not None and spare[1] is not None:
        from . import slab
        slab.release(spare[1][0])
        spare[1][1].close()


def _picklable(error: Exception) -> Exception:
    import pickle
    try:
        pickle.dumps(error)
        return error
    except Exception:
        return RuntimeError(f'{type(error).__name__}: {error}')


def _ignore_stop_signals(*numbers) -> None:
    """Ctrl-C (the terminal sends it to the whole group), SIGHUP and (workers) SIGTERM are the
    parent's to handle: it stops its children itself, once the outputs are safe. (Painters keep
    SIGTERM: their executor ends its processes by it.)"""
    for number in (signal.SIGINT, signal.SIGHUP, *numbers):
        signal.signal(number, signal.SIG_IGN)


def _start_painter(parent: dict) -> None:
    from .lifeline import bind_to_parent
    bind_to_parent(**parent)
    _ignore_stop_signals()
    os.nice(PAINTER_NICENESS)
    from .report import import_plotting
    import_plotting()


def joint_for(recipe):
    """In a worker or painter: the joint of this recipe, built on first use and kept."""
    if recipe not in _joints:
        _joints[recipe] = recipe.build_joint()
    return _joints[recipe]


def _layout_key(joint, frames: int) -> tuple:
    """What a cycle's shared file is laid out by: frames, each surface's elements, the fields kept."""
    from . import slab
    return (frames, tuple((s.name, len(s.elements)) for s in joint.surfaces),
            tuple(getattr(joint, 'per_element', slab.PER_ELEMENT).items()))   # joint.paired keeps fewer


def warm_joint(joint, rays: bool = True) -> None:
    """Build what each pair the joint solves builds on first use: its ray engine (the target's
    BVH; rays) and, with bounded rays, its cull (contact.nearby). A natural knee has four sides,
    0.5 s of building that the first cycle waited for when only the primary's BVH was warmed."""
    pairs = [side.pair for side in joint.sides] if hasattr(joint, 'sides') else [s.pair for s in joint.surfaces]
    for pair in pairs:
        if rays:
            pair.engine  # noqa: B018
    for nearby in sorted((pair.nearby for pair in pairs if pair.proximity == 'nearest'), key=lambda n: -n.margin_mm):
        nearby.field  # noqa: B018  (the widest first: it serves the others of its mesh)


def _run_segment(joint, cycle, part: range, start, spec=None, located=None):
    """start: the free DOFs to begin from (Joint.segment_starts); spec: the cycle's shared file;
    located: the segment's contact found ahead (PairedJoint.locate_frames)."""
    from . import slab
    results = joint.run_frames(cycle, part, start) if located is None else \
        joint.run_frames(cycle, part, start, located=located)
    if spec is not None:
        slab.write_rows(spec, part, results)  # the per-element arrays go back through the file
    return results
