"""`knee-sim run`: replay, contact and wear nodes in one process on one executor (no launch).

Plays the bag through the graph over real DDS (loopback), looping it until the progressive steps
have their cycles, records every output topic to DIR/outputs.mcap and writes the same summary,
worn meshes and pictures as `knee-sim simulate`.
"""
import argparse

from . import simulate

DISCOVERY_S = 5.0     # the longest wait for the graph's publishers to match their readers
IDLE_END_S = 3.0      # after the bag ends, the graph counts as done once idle this long
BACKLOG = 500         # samples in flight between replay and contact node before the replay waits
AHEAD_CYCLES = 2      # cycles framed but not yet analysed before the replay waits
RECORD_WAIT_S = 2.0   # at the end, the longest wait for the last outputs to reach the recorder
STOPPED_RECORD_WAIT_S = 0.3   # the same for a stopped run, whose cycle in flight is never finished
STALL_S = 60.0        # no sample, frame or step for this long: something is wrong, stop
INTRUDER_CHECK_S = 1.0  # how often the graph looks for stream samples it did not publish
CHECK_S = 0.02        # how often the graph's progress and end are looked at


def configure(parser: argparse.ArgumentParser) -> None:
    simulate.configure(parser)
    parser.add_argument('--live', nargs='?', const='127.0.0.1:8765', metavar='[HOST:]PORT',
                        help='serve every topic live to Foxglove at ws://HOST:PORT (default 127.0.0.1:8765)')
    for action in parser._actions:
        if action.dest == 'rate':
            action.help = 'playback rate (bag seconds per wall second, default 1)'


def run(args) -> int:
    if args.converge:
        import sys

        from . import converge
        return converge.run(args, sys.modules[__name__])  # each level is this command once more
    from .outcome import Interrupted, StopRequests, interrupted_early
    with StopRequests(listening=False) as stops:
        try:
            return _run(args, stops)
        except Interrupted as error:
            return interrupted_early('run', error)


def _run(args, stops) -> int:
    import time
    start = time.perf_counter()
    from knee_wear_core.run import pipeline  # noqa: F401 (studies: what build_joint and the workers use)
    from knee_wear_core.experiments import studies  # noqa: F401
    from knee_wear_core.errors import require
    from knee_wear_core.run.report import start_pictures, start_triangulations, write_outputs

    from . import outcome
    from ..live import graph as live_graph
    from ..live.server import parse_address
    if args.live:
        parse_address(args.live)  # a bad address is refused before the run begins
    from .workers import EarlyPool
    from .setup import prepare
    args = outcome.resumed(args)
    job = prepare(args)
    with EarlyPool(args) as early:  # after those imports, before rclpy's: forked, the workers share them
        from ..nodes.entry import freeze_heap
        from .progress import Progress
        begun = outcome.begin(job, args)
        first = begun.step if begun is not None else 0
        job.bag = job.bag.held()  # read once: the cycles are counted, then the replay holds every message
        progress = Progress('run', job.config.step_count)
        pool = early.match(job.config)
        graph = Graph(job, pool, first_cycle=first)
        triangulations = start_triangulations(graph.wear.joint, pool)   # on the painters, idle meanwhile
        drawing, why, live = None, None, None
        try:
            per_pass = pipeline.cycles_in_bag(job.bag, job.config)
            require(per_pass > 0, f'{job.bag.path}: holds no complete cycle')
            graph.add_replay(args.rate, loops=-(-job.config.step_count // per_pass))
            live = live_graph.start(args.live, graph)  # its threads start after the workers are forked
            freeze_heap()
            stops.raising = False  # from here the graph ends at a step of its own (_Watch), recording finalised
            stops.listen()
            why = graph.spin(progress, stops)
            if graph.wear.state.step >= job.config.step_count:  # the painters draw while the graph shuts down
                drawing = start_pictures(job.out, graph.wear.joint, graph.wear.state, graph.curves, pool,
                                         triangulations)
        finally:
            stops.raising = False
            progress.close()
            graph.close()
            if live is not None:
                live.close()
        frames = graph.contact.frames_out + first * job.config.frames_per_cycle
        summary = outcome.mark(pipeline.summary(job.config, graph.wear.joint, graph.wear.state, frames), why)
        summary['wall_time_s'] = time.perf_counter() - start
        recording = job.out / 'outputs.mcap'
        if not summary['complete']:
            return outcome.report('run', job.out, summary, why, stops.signum, outcome.keep(job.out, summary, recording),
                                  resumable=graph.wear.failure is None)   # a step refused is refused again
        written = write_outputs(job.out, graph.wear.joint, graph.wear.state, summary, graph.curves, pool, drawing)
        if args.vtp:  # the final state (simulate --vtp writes every step; the two agree)
            from knee_wear_core.run.vtp_maps import write_step
            write_step(args.vtp, graph.wear.joint, graph.wear.state, graph.curves)
    for path in written:
        print(path)
    print(recording)
    return outcome.report('run', job.out, summary, why, stops.signum, written)


class _Watch:
    """Whether the graph is done: the wear node has its steps, or the bag is played, all of it
    received and the graph idle for IDLE_END_S; or a stop signal came (stops.signum), or a node
    failed, or nothing moved for STALL_S. self.why: what stopped it, None if it finished."""

    def __init__(self, graph, progress, stops=None):
        import time
        self.graph, self.progress, self.stops = graph, progress, stops
        self.idle_since, self.seen, self.changed = None, None, time.monotonic()
        self.next_intruder_check = 0.0
        self.why = None

    def finished(self) -> bool:
        import time
        graph = self.graph
        contact, wear = graph.contact, graph.wear
        self.progress.update(wear.state.step)
        if wear.finished.is_set():
            self.why = graph.intruder()  # a last look: samples not its own make the run untrustworthy
            return True
        if self.stops is not None and self.stops.signum is not None:
            self.why = f'interrupted by {self.stops.name}'
            return True
        failure = contact.failure or wear.failure
        if failure:
            self.why = failure
            return True
        now = time.monotonic()
        if now >= self.next_intruder_check:
            self.next_intruder_check = now + INTRUDER_CHECK_S
            self.why = graph.intruder()
            if self.why:
                contact.get_logger().error(f'{self.why}; stopping')
                return True
        state = (sum(contact.received.values()), contact.frames_out, wear.state.step)
        if state != self.seen:
            self.seen, self.changed = state, now
        elif now - self.changed > STALL_S:
            self.why = f'no progress for {STALL_S:g} s (received, frames, step = {state})'
            contact.get_logger().warning(f'{self.why}; stopping')
            return True
        if not (graph.replay.finished.is_set() and contact.idle.is_set() and graph._all_received()):
            self.idle_since = None
        elif self.idle_since is None:
            self.idle_since = now
        if self.idle_since is not None and now - self.idle_since > IDLE_END_S:
            self.why = 'the bag was played and the graph idle before the last step'
            return True
        return False


class Graph:
    """The three nodes and the recorder, on one EventsExecutor in a private context."""

    def __init__(self, job, pool=None, first_cycle: int = 0):
        """first_cycle: a resumed run's first cycle to solve (its wear state in job.out/state)."""
        import shutil

        import rclpy
        from rclpy.experimental import EventsExecutor
        from rclpy.signals import SignalHandlerOptions

        from ..nodes.contact_node import ContactNode
        from .recorder import OutputRecorder
        from ..nodes.wear_node import WearNode
        from ..parameters.rosgraph import as_parameters, output_topics
        self.context = rclpy.Context()
        # the command's own handlers (commands.outcome) end the graph at a step; rclpy's would
        # shut the context down under the running callbacks
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.executor = EventsExecutor(context=self.context)
        self.nodes, self.replay, self.job = [], None, job
        job.out.mkdir(parents=True, exist_ok=True)
        state_dir = job.out / 'state'
        bag_dir = job.out / 'outputs'
        shutil.rmtree(bag_dir, ignore_errors=True)
        if first_cycle:
            _keep_earlier_recording(job.out)
        params = job.node_parameters
        self.quiet = {'context': self.context, 'start_parameter_services': False}  # fewer entities to wait on
        self.contact = self._add(ContactNode(**self.quiet, pool=pool, parameter_overrides=as_parameters(
            {**params['contact_node'], 'first_cycle': first_cycle, 'state_dir': str(state_dir)})))
        self.wear = self._add(WearNode(**self.quiet, pool=pool, parameter_overrides=as_parameters(
            {**params['wear_node'], 'state_dir': str(state_dir)})))
        sizes = {s.name: len(s.elements) for s in self.wear.joint.surfaces}
        self.topics = output_topics(self.wear.joint)
        self.recorder = self._add(OutputRecorder(bag_dir, self.topics, job.config.frames_per_cycle,
                                                 sizes, **self.quiet))
        self.out = job.out
        self.curves = None
        from knee_wear_core.run import pipeline
        self.streams = set(pipeline.topics(job.config))

    def intruder(self) -> str | None:
        """Why the run cannot be trusted if the contact node took in more samples of a stream than
        the graph's own replay published: another knee-sim run, node or player on the same ROS
        domain, whose messages mix with this run's and change its results unseen. (Messages are
        counted, not publishers: a killed process's publishers stay in discovery for a while.)"""
        import os
        for topic in sorted(self.streams):
            received = self.contact.received.get(topic, 0)   # read first: published only grows
            published = self.replay.published.get(topic, 0) if self.replay is not None else 0
            if received > published + 1:   # one sample may be in flight between publish and its count
                domain = os.environ.get('ROS_DOMAIN_ID', '0')
                return (f'{topic}: {received} samples received, {published} published by this graph\'s replay: '
                        f'another graph or player publishes on ROS domain {domain}, and its messages mix with '
                        f'this run\'s; give each run a domain of its own (export ROS_DOMAIN_ID=N)')
        return None

    def add_replay(self, rate: float, loops: int) -> None:
        """The replay, paused until every publisher of the graph has its readers (spin starts it)."""
        from ..nodes.replay_node import ReplayNode
        from ..parameters.rosgraph import as_parameters
        job = self.job
        replay = {**job.node_parameters['replay_node'], 'bag': str(job.bag.path), 'rate': float(rate),
                  'loop': loops > 1, 'loops': int(loops), 'start_paused': True,
                  # a reliable reader that falls behind must never lose a sample: keep the whole replay
                  'history_depth': int(job.bag.message_count * loops), 'precise_timing': False}
        known = {'bag', 'rate', 'loop', 'loops', 'start_offset', 'delay', 'playback_duration', 'topics', 'remap',
                 'start_paused', 'clock_frequency', 'qos_profile_overrides_path', 'publish_experiment',
                 'history_depth', 'precise_timing'}
        self.replay = self._add(ReplayNode(job.bag, **self.quiet, parameter_overrides=as_parameters(
            {k: v for k, v in replay.items() if k in known})))
        self.replay.backpressure = self._keeping_up

    def _add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin(self, progress, stops=None) -> str | None:
        """Until the wear node has its steps, or the bag is played, all of it received, and the graph idle.

        A stop signal (stops: a commands.outcome.StopRequests) or a node's failure ends it at once;
        a graph that makes no progress at all for STALL_S (no sample, frame or step) is stopped
        with a warning rather than waited on for ever. Returns why it stopped (None: finished).
        """
        import time

        from rclpy.task import Future
        self._start_playback()
        done, watch = Future(), _Watch(self, progress, stops)

        def check():
            if not done.done() and watch.finished():
                done.set_result(True)
        timer = self.wear.create_timer(CHECK_S, check)
        while not done.done():  # the executor's own loop, no Python per event; with no timeout,
            self.executor.spin_until_future_complete(done, timeout_sec=1.0)  # it never returns (Jazzy)
        self.wear.destroy_timer(timer)
        if watch.why is None:
            self.wear.flush()
        else:  # stopped: no new cycle, and no worn geometry of steps the painters have not begun
            self._halt()
        end = time.monotonic() + (RECORD_WAIT_S if watch.why is None else STOPPED_RECORD_WAIT_S)
        while time.monotonic() < end and not self._recorded_everything():
            self.executor.spin_once(timeout_sec=0.01)
        progress.update(self.wear.state.step)
        self.curves = self.recorder.last_cycle()
        return watch.why

    def _start_playback(self) -> None:
        """Play once every stream and output publisher is matched with its readers (volatile
        topics lose what is published before), or after DISCOVERY_S at the latest."""
        import time
        wanted = [(self.replay.publishers_by_topic[t], 1) for t in self.streams if t in self.replay.publishers_by_topic]
        for name, publishers in self.contact.pub.items():
            wanted += [(publishers['elements'], 2), (publishers['summary'], 1), (publishers['wrench'], 1)]
        wanted.append((self.contact.pose_pub, 1))
        end = time.monotonic() + DISCOVERY_S
        while time.monotonic() < end and any(p.get_subscription_count() < n for p, n in wanted):
            self.executor.spin_once(timeout_sec=0.01)
        self.replay.resume()

    def _recorded_everything(self) -> bool:
        """The recorder has every frame output and the wear node's latest latched messages."""
        latest = self.wear.last_published
        return all(self.recorder.last.get(topic) == data for topic, data in latest.items()) and \
            all(self.recorder.counts[topic] >= self.contact.frames_out
                for topic, (_, _, latched) in self.topics.items() if not latched)

    def _keeping_up(self) -> bool:
        """Replay waits while the contact node has more than BACKLOG samples not yet taken from DDS,
        or AHEAD_CYCLES cycles framed and not yet analysed, or while it is between cycles with the
        next one framed (ContactNode.between_cycles): samples taken in sooner than they are needed
        only compete for the interpreter with the cycle being finished, on which the next one
        waits. (Counting cycles begun instead of finished starves slow replays.)"""
        contact = self.contact
        behind = sum(self.replay.published.get(t, 0) - contact.received.get(t, 0) for t in self.streams)
        return behind < BACKLOG and contact.cycles_framed - contact.cycles_out < AHEAD_CYCLES and \
            not contact.between_cycles()

    def _all_received(self) -> bool:
        """Every stream sample the replay published has reached the contact node."""
        return all(self.contact.received.get(topic, 0) >= count for topic, count in self.replay.published.items()
                   if topic in self.streams)

    def _halt(self) -> None:
        """The replay, then the contact node (after the cycle in flight), then the wear node."""
        for node in (self.replay, self.contact):
            if node is not None:
                node.stop()
        self.wear.stop(drop_pending=True)

    def close(self) -> None:
        import os

        import rclpy
        self._halt()
        self.recorder.close()
        for node in self.nodes:
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)
        import shutil
        mcap = self.out / 'outputs' / 'outputs_0.mcap'
        if mcap.is_file():
            os.replace(mcap, self.out / 'outputs.mcap')
        shutil.rmtree(self.out / 'outputs', ignore_errors=True)


def _keep_earlier_recording(out) -> None:
    """A resumed run records to outputs.mcap: the run it continues keeps its recording as
    outputs_part<n>.mcap (n = 1, 2, ... in order)."""
    import os
    earlier = out / 'outputs.mcap'
    if earlier.is_file():
        n = 1
        while (out / f'outputs_part{n}.mcap').exists():
            n += 1
        os.replace(earlier, out / f'outputs_part{n}.mcap')
