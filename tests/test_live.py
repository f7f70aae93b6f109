"""`knee-sim run --live`: a real WebSocket client on loopback gets what outputs.mcap holds, and a
client that stops reading does not hold the run up.

The client (tests/foxglove_ws.py) speaks the Foxglove WebSocket protocol over the `websockets`
package and decodes what it receives with rosbags from the advertised schema text only.
"""
import asyncio
import json
import os
import re
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from foxglove_ws import channels, connect, message_data, receive_until_closed, same_values, subscribe, typestore_of
from rosgraph import _domain

KNEE_SIM = Path(sys.executable).with_name('knee-sim')
SMALL = ['--steps', '2', '--set', 'grid_per_compartment=12', '--rate', '4']
ELEMENTS = '/knee_sim/contact/tibial_insert/elements'
MESH = '/knee_sim/wear/tibial_insert/mesh'
POSE = '/knee_sim/contact/solved_pose'
STREAM = '/knee_sim/fluoroscopy'
WATCHED = {ELEMENTS, MESH, STREAM, '/tf', '/tf_static'}


class LiveRun:
    """`knee-sim run --live 127.0.0.1:0` (the system picks a free port; the command prints its URL)."""

    def __init__(self, out: Path):
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(_domain()),
                   MPLBACKEND='Agg')
        self.out, self.start = out, time.perf_counter()
        self.job = subprocess.Popen([str(KNEE_SIM), 'run', *SMALL, '--out', str(out), '--live', '127.0.0.1:0'],
                                    env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.lines, self._url = [], threading.Event()
        threading.Thread(target=self._drain, daemon=True).start()
        self._ended = threading.Thread(target=self._wait, daemon=True)
        self._ended.start()

    def _wait(self):  # the command's own wall time, however long a client takes to drain its socket
        self.job.wait()
        self.wall_s = time.perf_counter() - self.start

    def _drain(self):  # read stderr to the end, so the command never blocks on a full pipe
        for line in self.job.stderr:
            self.lines.append(line)
            if 'live view: ws://' in line:  # after the progress bar's carriage return
                self._url.set()

    def url(self) -> str:
        assert self._url.wait(120), ''.join(self.lines)[-3000:]
        return next(re.search(r'live view: (ws://\S+)', line).group(1) for line in self.lines if 'live view: ws://' in line)

    def finish(self) -> dict:
        self.job.stdout.read()
        assert self.job.wait(timeout=300) == 0, ''.join(self.lines)[-3000:]
        self._ended.join()
        assert not any('Traceback' in line for line in self.lines), ''.join(self.lines)[-3000:]
        return json.loads((self.out / 'summary.json').read_text())


def recorded(mcap: Path) -> tuple[dict, dict]:
    """topic -> decoded messages, and topic -> schema text, of outputs.mcap by rosbags."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    messages = {}
    with AnyReader([mcap], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        for connection, _, raw in reader.messages():
            messages.setdefault(connection.topic, []).append(reader.deserialize(raw, connection.msgtype))
        schemas = {c.topic: c.msgdef.data for c in reader.connections}
    return messages, schemas


def by_stamp(messages) -> dict:
    out = {}
    for message in messages:
        out.setdefault((message.header.stamp.sec, message.header.stamp.nanosec), []).append(message)
    return out


def equal_to_one_of(message, candidates) -> bool:
    for candidate in candidates:
        try:
            same_values(message, candidate)
            return True
        except AssertionError:
            pass
    return False


@pytest.fixture(scope='module')
def watched(tmp_path_factory):
    """A short run watched by a client that reads everything it subscribed to."""
    run = LiveRun(tmp_path_factory.mktemp('live') / 'out')

    async def watch():
        ws = await connect(run.url())
        info, advertised = await channels(ws, WATCHED)
        got = await receive_until_closed(ws, await subscribe(ws, advertised, WATCHED))
        return info, advertised, got
    info, advertised, got = asyncio.run(watch())
    summary = run.finish()
    return run, summary, info, advertised, got


def test_a_client_gets_the_clouds_worn_mesh_streams_and_tf_as_outputs_mcap_holds_them(watched):
    run, summary, info, advertised, got = watched
    messages, schemas = recorded(run.out / 'outputs.mcap')
    store = typestore_of(advertised.values())
    decoded = {topic: [store.deserialize_cdr(data, advertised[topic]['schemaName']) for _, data in got[topic]]
               for topic in WATCHED}
    counts = {topic: len(v) for topic, v in decoded.items()}
    print(f'\nreceived {counts}; recorded {ELEMENTS}: {len(messages[ELEMENTS])}, {MESH}: {len(messages[MESH])}')
    for topic in (ELEMENTS, MESH):  # the schema Foxglove gets is the one rosbag2 (and outputs.mcap) holds
        assert advertised[topic]['schema'] == schemas[topic], topic
    assert advertised[ELEMENTS]['schemaName'] == 'sensor_msgs/msg/PointCloud2'
    # element clouds: at least the last cycle's, each the recorded cloud of its stamp, value for value
    assert counts[ELEMENTS] >= 101 and summary['frames'] == len(messages[ELEMENTS]) == 2 * 101
    recorded_clouds = by_stamp(messages[ELEMENTS])
    for cloud in decoded[ELEMENTS]:
        stamp = (cloud.header.stamp.sec, cloud.header.stamp.nanosec)
        assert equal_to_one_of(cloud, recorded_clouds[stamp]), stamp
    assert any(f.name == 'pressure' for f in decoded[ELEMENTS][-1].fields) and decoded[ELEMENTS][-1].width > 0
    # worn mesh (latched): the last one received is the final worn surface recorded
    assert counts[MESH] >= 1 and all(equal_to_one_of(m, messages[MESH]) for m in decoded[MESH])
    same_values(decoded[MESH][-1], messages[MESH][-1])
    # /tf: each holds the solved pose of its stamp; /tf_static came (latched) and places nothing for DM
    poses = by_stamp(messages[POSE])
    assert counts['/tf'] >= 101
    for tf in decoded['/tf']:
        (transform,) = tf.transforms
        stamp = (transform.header.stamp.sec, transform.header.stamp.nanosec)
        assert equal_to_one_of(transform, poses[stamp]), stamp
    assert counts['/tf_static'] >= 1 and decoded['/tf_static'][-1].transforms == []
    # the replayed stream: every sample is one of the bag's
    from knee_wear_core.bagio import open_bag
    from rosbags.typesys import Stores, get_typestore
    bag = open_bag(Path(__file__).resolve().parents[1] / 'bags' / 'dm_fluoro_gait')
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    samples = by_stamp(jazzy.deserialize_cdr(bytes(m.data), m.channel.type) for m in bag.messages([STREAM]))
    assert counts[STREAM] >= 100
    for sample in decoded[STREAM]:
        stamp = (sample.header.stamp.sec, sample.header.stamp.nanosec)
        assert equal_to_one_of(sample, samples[stamp]), stamp


def test_a_client_that_stops_reading_does_not_hold_the_run_up(watched, tmp_path):
    reference, reference_summary = watched[0], watched[1]
    run = LiveRun(tmp_path / 'out')

    async def stall():
        small = socket.create_connection(urlparse_port(run.url()))
        small.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # the kernel holds little for it either
        ws = await connect(run.url(), sock=small, max_queue=1)
        info, advertised = await channels(ws, WATCHED)  # the server advertises every channel at once
        await subscribe(ws, advertised, set(advertised))
        await asyncio.get_running_loop().run_in_executor(None, run.job.wait)  # reads nothing meanwhile
        ws.transport.abort()
    asyncio.run(stall())
    summary = run.finish()
    print(f'\nwall time with a stalled client {run.wall_s:.1f} s, with a reading one {reference.wall_s:.1f} s; '
          f'(same steps and summary)')
    assert {k: v for k, v in summary.items() if k != 'wall_time_s'} == \
        {k: v for k, v in reference_summary.items() if k != 'wall_time_s'}
    assert run.wall_s < 3 * reference.wall_s  # loose: a stalled graph would wait out its 60 s stall limit


def urlparse_port(url: str) -> tuple[str, int]:
    host, port = url.removeprefix('ws://').rsplit(':', 1)
    return host, int(port)


def test_the_bridge_serves_a_graph_started_with_ros2_run(tmp_path):
    """`knee-sim live` beside a replay_node: the stream and the latched experiment metadata, read
    from DDS only once the client subscribes, decode to the bag's messages."""
    import signal
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(_domain()))
    bin_dir = Path(sys.executable).parent
    bag = Path(__file__).resolve().parents[1] / 'bags' / 'dm_fluoro_gait'
    replay = subprocess.Popen([str(bin_dir / 'replay_node'), '--ros-args', '-p', f'bag:={bag}', '-p', 'loop:=true'],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    bridge = subprocess.Popen([str(KNEE_SIM), 'live', '127.0.0.1:0'], env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.PIPE, text=True)
    try:
        url = next(re.search(r'live view: (ws://\S+)', line).group(1) for line in bridge.stderr
                   if 'live view: ws://' in line)
        topics = {STREAM, '/knee_sim/experiment'}

        async def watch():
            ws = await connect(url)
            info, advertised = await channels(ws, topics)
            subscriptions = await subscribe(ws, advertised, topics)
            got = {t: [] for t in topics}
            async with asyncio.timeout(60):
                while len(got[STREAM]) < 200 or not got['/knee_sim/experiment']:
                    frame = await ws.recv()
                    if isinstance(frame, bytes):  # text frames: topics the bridge advertises later
                        subscription, _, payload = message_data(frame)
                        got[subscriptions[subscription]['topic']].append(payload)
            await ws.close()
            return advertised, got
        advertised, got = asyncio.run(watch())
    finally:
        for job in (bridge, replay):
            job.send_signal(signal.SIGINT)
        codes = [job.wait(timeout=30) for job in (bridge, replay)]
    assert codes[0] == 0, f"the bridge ended {codes[0]} on SIGINT: {bridge.stderr.read()[-3000:]}"   # what it said, for the next time
    store = typestore_of(advertised[t] for t in topics)
    from knee_wear_core.bagio import open_bag
    from rosbags.typesys import Stores, get_typestore
    opened = open_bag(bag)
    jazzy = get_typestore(Stores.ROS2_JAZZY)
    samples = by_stamp(jazzy.deserialize_cdr(bytes(m.data), m.channel.type) for m in opened.messages([STREAM]))
    for payload in got[STREAM]:
        sample = store.deserialize_cdr(payload, advertised[STREAM]['schemaName'])
        assert equal_to_one_of(sample, samples[(sample.header.stamp.sec, sample.header.stamp.nanosec)])
    experiment = store.deserialize_cdr(got['/knee_sim/experiment'][0], 'std_msgs/msg/String')
    assert json.loads(experiment.data) == json.loads(json.dumps(opened.metadata, sort_keys=True, default=str))


def test_the_shipped_layout_names_topics_fields_and_summary_keys_the_run_publishes(watched):
    """docs/foxglove_layout.json against a real run's outputs.mcap: every DM topic of its panels is
    recorded, each cloud's colour field is one of its fields, each plot's status and key are in the
    summaries; the patellofemoral topics are ones the graph publishes for those surfaces."""
    from types import SimpleNamespace

    from knee_sim_ros.parameters.rosgraph import output_topics
    layout = json.loads((Path(__file__).resolve().parents[1] / 'docs' / 'foxglove_layout.json').read_text())
    messages, _ = recorded(watched[0].out / 'outputs.mcap')
    pf = output_topics(SimpleNamespace(surfaces=[SimpleNamespace(name=n) for n in ('patella', 'trochlea')]))
    panels = layout['configById']
    shown = {t: v for p in panels.values() if 'topics' in p for t, v in p['topics'].items()}
    assert set(shown) >= {ELEMENTS, '/knee_sim/wear/tibial_insert/marker'}
    for topic, settings in shown.items():
        if 'tibial_insert' not in topic:
            assert topic in pf, topic
            continue
        assert topic in messages, topic
        if 'colorField' in settings:
            assert settings['colorField'] in [f.name for f in messages[topic][-1].fields], topic
    paths = [p['value'] for panel in panels.values() for p in panel.get('paths', [])]
    assert paths
    for value in paths:
        match = re.fullmatch(r'(/[^.]+)\.status\[:\]\{name=="([^"]+)"\}\.values\[:\]\{key=="([^"]+)"\}\.value', value)
        assert match, value
        topic, name, key = match.groups()
        if 'tibial_insert' not in topic:
            assert topic in pf, topic
            continue
        status = next(s for s in messages[topic][-1].status if s.name == name)
        float(next(kv.value for kv in status.values if kv.key == key))
    assert set(panels) <= set(json.dumps(layout["layout"]).split(chr(34)))  # every panel is placed


def test_a_bad_or_busy_address_is_refused_with_a_message_naming_it():
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(_domain()))
    bad = subprocess.run([str(KNEE_SIM), 'run', '--live', 'localhost:port', '--out', '/nonexistent/never'],
                         capture_output=True, text=True, timeout=120, env=env)
    assert bad.returncode == 2 and "--live 'localhost:port'" in bad.stderr, bad.stderr[-2000:]
    with socket.socket() as held:
        held.bind(('127.0.0.1', 0))
        held.listen()
        port = held.getsockname()[1]
        busy = subprocess.run([str(KNEE_SIM), 'live', f'127.0.0.1:{port}'], capture_output=True, text=True,
                              timeout=120, env=env)
    assert busy.returncode == 2 and f'cannot serve on 127.0.0.1:{port}' in busy.stderr, busy.stderr[-2000:]
