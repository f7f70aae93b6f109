"""contact_node and wear_node against the engines, launch-free: real rclpy, real DDS on loopback.

A real replay_node plays a shipped bag into the nodes; a probe node records what they publish.
The references are the engines themselves: pipeline.contact_cycle on the analysis cycles that
pipeline.make_framer + pipeline.feed build from the same bag, and pipeline.simulate_bag for the
wear. The ROS side must give the same numbers to 1e-9 relative.
"""
import contextlib
import gc
import json
import os
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TransformStamped
from rcl_interfaces.srv import SetParameters
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph import _domain, parameters, ros_context, spin_until
from sensor_msgs.msg import JointState, PointCloud2
from shape_msgs.msg import Mesh
from visualization_msgs.msg import Marker

from knee_sim_ros.nodes.contact_node import ELEMENT_POINT, ContactNode
from knee_sim_ros.nodes.entry import freeze_heap, spin_once_unless_shut_down
from knee_sim_ros.messages.conversions import cloud, cloud_fields, stamp_ns, transform_to_pose_mm, scatter
from knee_sim_ros.messages.fast_cdr import RawCloud
from knee_sim_ros.parameters.pipeline import surface_topic
from knee_sim_ros.nodes.replay_node import ReplayNode
from knee_sim_ros.nodes.wear_node import DAMAGE_POINT, STATE_FILE, WearNode
from knee_wear_core.run import pipeline
from knee_wear_core.bagio import open_bag
from knee_wear_core.bagio.clouds import point_fields
from knee_wear_core.errors import InputError
from knee_wear_core.joint.simulation import STATE_FIELDS, WearState
from knee_wear_core.wear.worn import worn_mesh

REPO = Path(__file__).resolve().parents[1]
BAGS = REPO / 'bags'
RATE = 4.0                  # bag seconds per wall second
GRID = 16                   # elements per compartment side: small, the numbers are what matters
RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
DATATYPES = {1: '<i1', 2: '<u1', 3: '<i2', 4: '<u2', 5: '<i4', 6: '<u4', 7: '<f4', 8: '<f8'}  # sensor_msgs/PointField
LATE = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                  reliability=ReliabilityPolicy.RELIABLE)


# ---------------------------------------------------------------- the graph and a probe

def add(executor, nodes, node):
    nodes.append(node)
    executor.add_node(node)
    return node


class Probe:
    """Records, per wearing surface, every element cloud and summary contact_node publishes."""

    def __init__(self, context, executor, nodes, surfaces):
        self.node = add(executor, nodes, Node('probe', context=context))
        self.elements = {s: [] for s in surfaces}
        self.summaries = {s: [] for s in surfaces}
        self.poses = []
        for s in surfaces:
            self.node.create_subscription(PointCloud2, surface_topic(s, 'elements'), lambda m, s=s: self.elements[
                s].append((stamp_ns(m.header.stamp), cloud_fields(m))), RELIABLE)
            self.node.create_subscription(DiagnosticArray, surface_topic(s, 'summary'), lambda m, s=s: self.summaries[
                s].append({st.name: {kv.key: float(kv.value) for kv in st.values} for st in m.status}), RELIABLE)
        self.node.create_subscription(TransformStamped, '/knee_sim/contact/solved_pose',
                                      lambda m: self.poses.append(transform_to_pose_mm(m)), RELIABLE)

    def frames(self) -> int:
        """Frames received completely: every surface's cloud and summary, and the pose."""
        return min([len(self.poses)] + [len(v) for v in (*self.elements.values(), *self.summaries.values())])


def start_graph(context, executor, nodes, bag: str, config: dict, wear=True, state_dir=None, rate=RATE):
    """wear_node (optional), contact_node, a probe, then replay_node playing BAGS/bag."""
    extra = {'state_dir': str(state_dir)} if state_dir else {}
    wear_node = add(executor, nodes, WearNode(context=context, parameter_overrides=parameters(**config, **extra))) \
        if wear else None
    contact = add(executor, nodes, ContactNode(context=context, parameter_overrides=parameters(**config)))
    probe = Probe(context, executor, nodes, [s.name for s in contact.joint.surfaces])
    replay = add(executor, nodes, ReplayNode(context=context, parameter_overrides=parameters(
        bag=str(BAGS / bag), rate=rate, start_time_ns=time.time_ns() + 800_000_000)))  # discovery settles first
    return SimpleNamespace(wear=wear_node, contact=contact, probe=probe, replay=replay)


# ---------------------------------------------------------------- the engines' numbers

def engine_cycles(bag: str, config: dict, count: int):
    """The first `count` analysis cycles of the bag and the contact engine's result on each (unworn)."""
    cfg = pipeline.PipelineConfig.from_mapping(config)
    source = open_bag(BAGS / bag)
    framer = pipeline.make_framer(cfg, source.metadata)
    analyses = []
    for raw, msg in source.decoded_messages(pipeline.topics(cfg)):
        analyses += pipeline.feed(framer, raw.channel.topic, msg)
        if len(analyses) >= count:
            break
    joint = pipeline.build_joint(cfg)
    return joint, [(a, pipeline.contact_cycle(joint, pipeline.analysis_to_cycle(cfg, a))) for a in analyses[:count]]


_SIMULATED = {}


def simulated(bag: str, config: dict) -> pipeline.Outcome:
    key = (bag, tuple(sorted(config.items())))
    if key not in _SIMULATED:
        _SIMULATED[key] = pipeline.simulate_bag(open_bag(BAGS / bag), pipeline.PipelineConfig.from_mapping(config))
    return _SIMULATED[key]


def relative(got, want) -> float:
    """max |got - want| over max |want|: 1e-9 relative at the scale of the array."""
    got, want = np.asarray(got, float), np.asarray(want, float)
    assert got.shape == want.shape
    scale = np.max(np.abs(want)) if want.size else 0.0
    return float(np.max(np.abs(got - want)) / scale) if scale > 0 else float(np.max(np.abs(got), initial=0.0))


def assert_same_state(got: WearState, want: WearState) -> float:
    assert got.step == want.step
    assert got.cycles == pytest.approx(want.cycles, rel=1e-12)
    assert set(got.surfaces) == set(want.surfaces)
    worst = 0.0
    for name, s in want.surfaces.items():
        assert np.max(s.damage_mm) > 0, f'{name}: no damage at all, so the comparison proves nothing'
        for key in STATE_FIELDS:
            difference = relative(getattr(got.surfaces[name], key), getattr(s, key))
            assert difference <= 1e-9, f'{name} {key}: {difference:.3g} relative'
            worst = max(worst, difference)
    return worst


def expected_summary(s) -> dict:
    """A summary group in the message's SI units, from the engine's ContactSummary (mm, MPa, N mm)."""
    values = {'total_force_n': s.total_force_n, 'contact_area_m2': s.contact_area_mm2 * 1e-6,
              'peak_pressure_pa': s.peak_pressure_mpa * 1e6, 'mean_pressure_pa': s.mean_pressure_mpa * 1e6,
              'elements_in_contact': s.elements_in_contact}
    for axis, f, m, c in zip('xyz', s.force_n, s.moment_nmm, s.cop_mm):
        values.update({f'force_{axis}_n': f, f'moment_{axis}_nm': m * 1e-3, f'cop_{axis}_m': c * 1e-3})
    return values


# ---------------------------------------------------------------- 1. contact_node = contact engine

@pytest.mark.parametrize('bag, config', [
    ('dm_fluoro_gait', {'contact_mode': 'kinematic'}),
    ('dm_fluoro_gait', {'contact_mode': 'load'}),
    ('dm_simulator_gait', {'contact_mode': 'load', 'pose_source': 'actuators'}),
], ids=['fluoroscopy-kinematic', 'fluoroscopy-load', 'simulator-actuators-load'])
def test_contact_node_publishes_the_contact_engine_numbers(bag, config):
    config = dict(config, grid_per_compartment=GRID, mode='non-progressive')  # one cycle, no wear node needed
    frames = pipeline.PipelineConfig.from_mapping(config).frames_per_cycle
    with ros_context() as (context, executor, nodes):
        graph = start_graph(context, executor, nodes, bag, config, wear=False)
        assert spin_until(executor, lambda: graph.probe.frames() >= frames, 30)
        spin_until(executor, lambda: False, 0.2)
        probe, published = graph.probe, graph.contact.frames_out
    assert published == frames and probe.frames() == frames  # one cycle of frames_per_cycle, nothing more
    joint, [(analysis, contact)] = engine_cycles(bag, config, 1)
    for surface in joint.surfaces:
        engine, e = contact[surface.name], surface.elements
        clouds = probe.elements[surface.name]
        assert [t for t, _ in clouds] == [int(t) for t in analysis.times_ns]  # the same analysis instants
        for i, (_, got) in enumerate(clouds):
            velocity = engine.sliding_velocity_mm_s[i] * 1e-3
            want = {'x': e.centres_mm[:, 0] * 1e-3, 'y': e.centres_mm[:, 1] * 1e-3, 'z': e.centres_mm[:, 2] * 1e-3,
                    'pressure': engine.frames.pressure_mpa[i] * 1e6, 'area': e.areas_mm2 * 1e-6,
                    'sliding_velocity': np.linalg.norm(velocity, axis=1), 'sliding_velocity_x': velocity[:, 0],
                    'sliding_velocity_y': velocity[:, 1], 'sliding_velocity_z': velocity[:, 2],
                    'cycle': np.zeros(len(e))}
            rows = np.flatnonzero(engine.frames.pressure_mpa[i] > 0)  # the cloud holds the loaded elements
            assert set(got) == set(want) | {'index'}
            np.testing.assert_array_equal(got['index'], rows)
            for key, values in want.items():  # what only a viewer draws is float32 (docs/streams.md)
                tolerance = 1e-7 if got[key].dtype == np.float32 else 1e-9
                np.testing.assert_allclose(got[key], values[rows], rtol=tolerance,
                                           atol=tolerance * np.max(np.abs(values), initial=0.0),
                                           err_msg=f'{surface.name} frame {i} {key}')
            assert got['pressure'].dtype == got['sliding_velocity_x'].dtype == np.float64
            result = engine.results[i]
            groups = {'total': result.summary, **result.compartments}
            assert set(probe.summaries[surface.name][i]) == {f'{surface.name}/{g}' for g in groups}
            for group, s in groups.items():
                got_summary = probe.summaries[surface.name][i][f'{surface.name}/{group}']
                assert got_summary['frame'] == i
                for key, value in expected_summary(s).items():
                    assert got_summary[key] == pytest.approx(value, rel=1e-9, abs=1e-12, nan_ok=True), \
                        f'{group} {key} frame {i}'  # nan: the COP of a compartment out of contact
        assert np.max(engine.frames.pressure_mpa) > 1.0  # the cycle really is in contact
    primary = contact[joint.primary.name].results
    for i, pose in enumerate(probe.poses):   # the solved pose: the free DOFs in load mode, the prescribed one else
        np.testing.assert_allclose(pose, primary[i].pose, atol=1e-9)


def test_the_contact_node_is_between_cycles_while_it_holds_the_next_cycle_for_its_damage():
    """knee-sim run holds its replay while the contact node is between cycles, so that no cycle
    of samples queues on the executor ahead of the damage the next cycle waits for. The
    contact thread takes the next cycle out of the queue before it waits: holding it there,
    with none queued behind it, is between cycles too."""
    config = {'contact_mode': 'kinematic', 'grid_per_compartment': 8, 'steps': 2}
    with ros_context() as (context, executor, nodes):
        graph = start_graph(context, executor, nodes, 'dm_fluoro_gait', config, wear=False)  # no damage comes
        contact = graph.contact
        assert spin_until(executor, lambda: contact.cycles_out == 1 and contact.cycles_framed == 2, 30)
        assert spin_until(executor, contact.between_cycles, 2)   # the thread has taken cycle 1 by now
        spin_until(executor, lambda: False, 0.3)
        assert contact.between_cycles()   # and stays so: no damage comes


def test_replay_publish_time_error_at_1khz():
    """The DM simulator bag's 1 kHz actuator stream: publish wall time minus schedule, per message.

    The node is set up as its executable sets it up (entry.freeze_heap after construction) and
    plays once its reader has matched. Only the median is asserted: the tail is the machine's (a
    bare sleep loop on this VM stalls up to 150 ms now and then), and bench/replay.py reports it
    next to that floor."""
    with ros_context() as (context, executor, nodes):
        listener = add(executor, nodes, Node('listener', context=context))
        got = []
        listener.create_subscription(JointState, pipeline.ACTUATOR_TOPIC, got.append, RELIABLE, raw=True)
        replay = add(executor, nodes, ReplayNode(context=context, parameter_overrides=parameters(
            bag=str(BAGS / 'dm_simulator_gait'), playback_duration=2.0, start_paused=True)))
        freeze_heap()
        try:
            publisher = replay.publishers_by_topic[pipeline.ACTUATOR_TOPIC]
            assert spin_until(executor, lambda: publisher.get_subscription_count() > 0, 10)
            replay.resume()
            expected = replay.end - replay.begin
            assert spin_until(executor, lambda: replay.finished.is_set() and len(got) == expected, 15)
        finally:
            gc.unfreeze()
        error_ms = np.array(replay.stats) / 1e6
    median, p99 = np.median(error_ms), np.percentile(error_ms, 99)
    print(f'\n1 kHz replay (dm_simulator_gait, {expected} messages): publish error median {median:.4f} ms, '
          f'p99 {p99:.4f} ms, max {error_ms.max():.3f} ms')
    assert expected > 1900 and len(error_ms) == expected and np.all(error_ms >= 0)  # none early, none lost
    assert median < 5.0   # 0.02-0.04 ms on a fast day, 1.22 ms seen the day this VM ran Python three times slower


# ---------------------------------------------------------------- 2. wear_node = wear engine

@pytest.mark.parametrize('bag, config', [
    ('dm_fluoro_gait', {'steps': 3}),
    ('dm_fluoro_gait', {'mode': 'non-progressive', 'cycles': 250_000.0}),
    ('force5_patellofemoral', {'geometry': 'patellofemoral', 'steps': 2, 'grid_per_compartment': 12}),
], ids=['dm-progressive-3', 'dm-non-progressive', 'patellofemoral-progressive-2'])
def test_wear_node_accumulates_the_wear_engine_damage(bag, config):
    config = {'grid_per_compartment': GRID, **config}  # PF builds its layers slowly: a coarser grid
    cfg = pipeline.PipelineConfig.from_mapping(config)
    with ros_context() as (context, executor, nodes):
        graph = start_graph(context, executor, nodes, bag, config)
        assert spin_until(executor, graph.wear.finished.is_set, 60)
        spin_until(executor, lambda: graph.probe.frames() >= cfg.step_count * cfg.frames_per_cycle, 5)
        state, probe, frames_out = graph.wear.state, graph.probe, graph.contact.frames_out
    outcome = simulated(bag, config)
    worst = assert_same_state(state, outcome.state)
    print(f'\n{bag} {config}: wear_node vs simulate_bag, max relative difference {worst:.2e}')
    assert state.step == cfg.step_count and frames_out == outcome.frames == cfg.step_count * cfg.frames_per_cycle
    assert len(state.surfaces) == (2 if cfg.geometry == 'patellofemoral' else 1)  # PF: both layers wear
    # every cycle, on the geometry worn by the steps before it, gave the engine's contact curves
    for c, want in enumerate(outcome.cycle_summaries):
        for name, curves in want.items():
            cycle = slice(c * cfg.frames_per_cycle, (c + 1) * cfg.frames_per_cycle)
            totals = [s[f'{name}/total'] for s in probe.summaries[name][cycle]]
            assert relative([t['total_force_n'] for t in totals], curves['force_n']) <= 1e-9
            assert relative([t['contact_area_m2'] * 1e6 for t in totals], curves['contact_area_mm2']) <= 1e-9
            assert relative([t['peak_pressure_pa'] / 1e6 for t in totals], curves['peak_pressure_mpa']) <= 1e-9
            count = len(curves['peak_pressure_map_mpa'])
            peak_map = np.max([scatter(f, 'pressure', count) for _, f in probe.elements[name][cycle]], axis=0) / 1e6
            assert relative(peak_map, curves['peak_pressure_map_mpa']) <= 1e-9


# ---------------------------------------------------------------- 3. restart

class Executors:
    """spin_once over several executors (one per context), for spin_until."""

    def __init__(self, *executors):
        self.executors = executors

    def spin_once(self, timeout_sec):
        for executor in self.executors:
            executor.spin_once(timeout_sec=timeout_sec / len(self.executors))


@pytest.mark.parametrize('where', ['same-context', 'new-participant'])
def test_restarted_wear_node_resumes_without_losing_or_repeating_a_step(tmp_path, where):
    """Restart after step 1. new-participant: the new wear node has its own context, so its own DDS
    participant, found by discovery like a restarted `ros2 run wear_node` process."""
    config = {'grid_per_compartment': GRID, 'steps': 3}
    frames = pipeline.PipelineConfig.from_mapping(config).frames_per_cycle
    with ros_context() as (context, executor, nodes), contextlib.ExitStack() as stack:
        graph = start_graph(context, executor, nodes, 'dm_fluoro_gait', config, state_dir=tmp_path)
        name = graph.contact.joint.primary.name
        clouds = graph.probe.elements[name]
        assert spin_until(executor, lambda: graph.wear.state.step == 1, 30)
        saved = WearState.load(tmp_path / STATE_FILE)
        assert saved.step == 1
        first = graph.wear
        nodes.remove(first)
        executor.remove_node(first)
        first.destroy_node()
        # the contact node goes on with cycle 1 on the step-1 geometry, and no wear node hears it
        assert spin_until(executor, lambda: graph.contact.cycles_out == 2 and len(clouds) == 2 * frames, 30)
        context2, executor2, nodes2 = (context, executor, nodes) if where == 'same-context' else \
            stack.enter_context(ros_context())
        both = Executors(*{executor, executor2})
        second = add(executor2, nodes2, WearNode(context=context2, parameter_overrides=parameters(
            **config, state_dir=str(tmp_path))))
        assert (second.state.step, second.state.cycles) == (1, saved.cycles)
        assert spin_until(both, second.finished.is_set, 30)
        spin_until(both, lambda: len(clouds) >= 4 * frames, 30)  # the probe takes one message per spin
        final = second.state
        times = [t for t, _ in clouds]
    # cycle 1 went out twice: once to nobody, once again for the restarted wear node; then cycle 2
    assert len(times) == 4 * frames and times[frames:2 * frames] == times[2 * frames:3 * frames]
    assert (final.step, final.cycles) == (3, pytest.approx(config_cycles(config)))
    worst = assert_same_state(final, simulated('dm_fluoro_gait', config).state)
    assert_same_state(WearState.load(tmp_path / STATE_FILE), final)
    print(f'\nrestart after step 1 ({where}): final state vs uninterrupted simulate_bag, '
          f'max relative difference {worst:.2e}')


def config_cycles(config: dict) -> float:
    cfg = pipeline.PipelineConfig.from_mapping(config)
    return pipeline.total_cycles(cfg, open_bag(BAGS / 'dm_fluoro_gait').metadata)


# ---------------------------------------------------------------- 4. latched geometry

def test_latest_worn_geometry_is_latched_for_a_late_subscriber():
    config = {'grid_per_compartment': 12, 'steps': 2}
    with ros_context() as (context, executor, nodes):
        graph = start_graph(context, executor, nodes, 'dm_fluoro_gait', config)
        assert spin_until(executor, graph.wear.finished.is_set, 30)
        late = add(executor, nodes, Node('late_subscriber', context=context))
        got = {}
        for surface in graph.wear.joint.surfaces:
            for leaf, cls in (('mesh', Mesh), ('marker', Marker), ('damage', PointCloud2)):
                key = (surface.name, leaf)
                late.create_subscription(cls, surface_topic(surface.name, leaf, 'wear'),
                                         lambda m, key=key: got.setdefault(key, []).append(m), LATE)
        assert spin_until(executor, lambda: len(got) == 3 * len(graph.wear.joint.surfaces), 10)
        spin_until(executor, lambda: False, 0.3)
        state, joint = graph.wear.state, graph.wear.joint
    assert state.step == 2
    for surface in joint.surfaces:
        (mesh,), (marker,), (damage,) = (got[(surface.name, leaf)] for leaf in ('mesh', 'marker', 'damage'))
        s = state.surfaces[surface.name]
        casting = surface.pair.casting.mesh
        assert len(mesh.vertices) == len(casting.vertices) and len(mesh.triangles) == len(casting.faces)
        worn = worn_mesh(surface.pair.casting, surface.elements, s.damage_mm)
        np.testing.assert_allclose([[p.x, p.y, p.z] for p in mesh.vertices], worn.vertices * 1e-3, rtol=0, atol=1e-12)
        assert marker.type == Marker.TRIANGLE_LIST and marker.header.frame_id == surface.name
        assert len(marker.points) == len(marker.colors) == 3 * len(casting.faces)
        fields = cloud_fields(damage)
        assert np.all(fields['step'] == state.step)  # the latest step, not an earlier one
        np.testing.assert_allclose(fields['wear_depth'], s.wear_depth_mm * 1e-3, rtol=1e-12)
        np.testing.assert_allclose(fields['creep'], s.creep_mm * 1e-3, rtol=1e-12)
        np.testing.assert_allclose(fields['damage'], s.damage_mm * 1e-3, rtol=1e-12)
        assert np.max(fields['damage']) > 0


# ---------------------------------------------------------------- 5. parameters

BAD = [('geometry', 'knee', "'knee' is not one of"), ('mode', 'sometimes', "got 'sometimes'"),
       ('steps', 0, 'out of range'), ('grid_per_compartment', 1, 'out of range'),
       ('grid_per_compartment', 'twenty', "expecting type 'INTEGER'"), ('steps', 2.5, "expecting type 'INTEGER'"),
       ('contact_mode', 'sideways', 'must be one of'), ('pose_source', 'xray', "got 'xray'"),
       ('frames_per_cycle', 1, 'out of range'), ('cycles', 0.5, 'must be >= 1'), ('cycles', -1.0, 'out of range')]


@pytest.mark.parametrize('node_class', [ContactNode, WearNode], ids=['contact_node', 'wear_node'])
def test_bad_parameters_are_refused_with_a_message_naming_them(node_class):
    with ros_context() as (context, executor, nodes):
        for name, bad, why in BAD:
            with pytest.raises(InputError, match=f'parameter {name}') as refused:
                node_class(context=context, parameter_overrides=parameters(**{name: bad}))
            assert why in str(refused.value), str(refused.value)
        with pytest.raises(InputError, match="parameter rate.*out of range"):
            ReplayNode(context=context, parameter_overrides=parameters(bag=str(BAGS / 'dm_fluoro_gait'), rate=-1.0))
        with pytest.raises(InputError, match='parameter bag is required'):
            ReplayNode(context=context)
        # each refused node was destroyed before its error went up: none is left in the context
        looking = add(executor, nodes, Node('looking', context=context))
        assert {'contact_node', 'wear_node', 'replay_node'}.isdisjoint(looking.get_node_names())


def test_read_only_parameters_are_refused_at_runtime(tmp_path):
    with ros_context() as (context, executor, nodes):
        contact = add(executor, nodes, ContactNode(context=context, parameter_overrides=parameters(
            grid_per_compartment=12)))
        wear = add(executor, nodes, WearNode(context=context, parameter_overrides=parameters(
            grid_per_compartment=12, state_dir=str(tmp_path))))
        caller = add(executor, nodes, Node('caller', context=context))
        for node, name, value in ((contact, 'grid_per_compartment', 20), (contact, 'geometry', 'patellofemoral'),
                                  (wear, 'state_dir', '/elsewhere'), (wear, 'steps', 3)):
            client = caller.create_client(SetParameters, f'/{node.get_name()}/set_parameters')
            assert client.wait_for_service(timeout_sec=5.0)
            request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
            future = client.call_async(request)
            assert spin_until(executor, future.done, 5)
            (result,) = future.result().results
            assert not result.successful and 'read-only' in result.reason and name in result.reason
            assert node.get_parameter(name).value != value
        assert contact.config.grid_per_compartment == 12 and wear.get_parameter('state_dir').value == str(tmp_path)


ELEMENT_KEYS = ('x', 'y', 'z', 'pressure', 'sliding_velocity', 'sliding_velocity_x', 'sliding_velocity_y',
                'sliding_velocity_z', 'area', 'cycle', 'index')


def wear_node_and_cloud_publisher(context, executor, nodes, config):
    """A wear node and a stand-in contact node publishing element clouds to it, matched."""
    wear = add(executor, nodes, WearNode(context=context, parameter_overrides=parameters(**config)))
    talker = add(executor, nodes, Node('stand_in_contact', context=context))
    publisher = talker.create_publisher(PointCloud2, surface_topic(wear.joint.primary.name, 'elements'), RELIABLE)
    assert spin_until(executor, lambda: publisher.get_subscription_count() == 1, 5)
    return wear, talker, publisher


def test_a_cloud_of_the_wrong_size_is_refused_not_a_crash():
    """A contact node of another grid (or geometry) publishing to this wear node: logged, dropped.

    Its clouds name elements by index; ten points all naming element 1 are refused as repeated."""
    config = {'grid_per_compartment': 12, 'frames_per_cycle': 3, 'cycle_period_s': 1.0}
    with ros_context() as (context, executor, nodes):
        wear, talker, publisher = wear_node_and_cloud_publisher(context, executor, nodes, config)
        name, keys = wear.joint.primary.name, ELEMENT_KEYS
        for i in range(4):
            publisher.publish(cloud(name, 1_000_000_000 * (i + 1), {key: np.ones(10) for key in keys}))
        spin_until(executor, lambda: False, 0.5)  # a crash would raise out of spin_once here
        assert wear.state.step == 0
        count = len(wear.joint.primary.elements)
        for i in range(3):  # and the node still works: one cycle of valid clouds is one step
            fields = {key: np.zeros(count) for key in keys}
            fields['index'] = np.arange(count, dtype=float)
            publisher.publish(cloud(name, 1_000_000_000 * (i + 10), fields))
        assert spin_until(executor, lambda: wear.state.step == 1, 5)


def test_a_cycle_that_comes_before_the_experiment_metadata_waits_for_it():
    """A restarted wear node may hear the republished clouds before the latched metadata that
    gives the cycle period: it holds the cycle, then steps when the metadata comes."""
    import json

    from std_msgs.msg import String

    from knee_sim_ros.nodes.experiment import EXPERIMENT_TOPIC, LATCHED
    config = {'grid_per_compartment': 12, 'frames_per_cycle': 3}
    with ros_context() as (context, executor, nodes):
        wear, talker, publisher = wear_node_and_cloud_publisher(context, executor, nodes, config)
        name, keys = wear.joint.primary.name, ELEMENT_KEYS
        count = len(wear.joint.primary.elements)
        for i in range(3):
            fields = {key: np.full(count, 0.001) for key in keys}
            fields['index'], fields['cycle'] = np.arange(count, dtype=float), np.zeros(count)
            publisher.publish(cloud(name, 1_000_000_000 * (i + 1), fields))
        spin_until(executor, lambda: False, 0.5)  # an exception would raise out of spin_once here
        assert wear.state.step == 0
        experiment = talker.create_publisher(String, EXPERIMENT_TOPIC, LATCHED)
        experiment.publish(String(data=json.dumps({'cycle_period_s': 1.0, 'cycles_represented': 1000})))
        assert spin_until(executor, lambda: wear.state.step == 1, 5)
        assert wear.state.cycles == pytest.approx(1000 / wear.config.step_count)


def test_flushing_worn_geometry_ends_when_the_geometry_thread_has_ended():
    """A stop signal takes the context down, and the wear node's geometry thread with it, while
    steps may still be queued: flush (the last step's) must not wait for them for ever."""
    config = {'grid_per_compartment': 8, 'frames_per_cycle': 3, 'cycle_period_s': 1.0}
    with ros_context() as (context, executor, nodes):
        wear = add(executor, nodes, WearNode(context=context, parameter_overrides=parameters(**config)))
        wear.stop()                     # the geometry thread ends, as when the context goes down
        assert not wear._geometry_thread.is_alive()
        wear._geometry.put((wear.state, 0))   # a step's geometry nobody will publish
        done = threading.Event()
        flushing = threading.Thread(target=lambda: (wear.flush(), done.set()), daemon=True)
        flushing.start()
        assert done.wait(5), 'flush waited for a thread that had ended'


def test_a_context_shut_down_mid_playback_and_mid_cycle_ends_the_node_threads_quietly(monkeypatch):
    """What SIGINT does under `ros2 run`: rclpy shuts the context down before the nodes' stop() runs,
    while replay_node's thread is publishing at 1 kHz and contact_node's worker is inside a cycle."""
    failures = []
    monkeypatch.setattr(threading, 'excepthook', failures.append)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=_domain())
    executor = SingleThreadedExecutor(context=context)
    config = {'grid_per_compartment': GRID, 'pose_source': 'actuators', 'mode': 'non-progressive'}
    contact = ContactNode(context=context, parameter_overrides=parameters(**config))
    replay = ReplayNode(context=context, parameter_overrides=parameters(
        bag=str(BAGS / 'dm_simulator_gait'), start_time_ns=time.time_ns() + 300_000_000))
    for node in (contact, replay):
        executor.add_node(node)
    try:
        assert spin_until(executor, lambda: not contact.idle.is_set(), 10)  # cycle 0 is being analysed
        context.shutdown()
        for node in (replay, contact):
            node.stop()
        assert not replay._thread.is_alive() and not contact._worker.is_alive()
        assert contact.cycles_out == 0 and 0 < len(replay.stats) < replay.end - replay.begin  # both cut short
    finally:
        executor.shutdown()
        for node in (contact, replay):
            node.destroy_node()
    assert failures == [], [f'{f.thread.name}: {f.exc_type.__name__}: {f.exc_value}' for f in failures]


def test_sigint_between_the_loop_check_and_the_wait_ends_the_node_loop_not_in_an_error():
    """SIGINT's handler shuts the context down at any bytecode: here just after the loop's check,
    before the executor makes its wait timer (rcl then raises RCLError; it ended `knee-sim live`
    with 1 in CI). The loop must see the end it was asked for."""
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=_domain())
    executor = SingleThreadedExecutor(context=context)
    node = Node('sigint_race', context=context)
    executor.add_node(node)
    spin_once = executor.spin_once

    def shut_down_then_spin(timeout_sec):
        context.shutdown()
        spin_once(timeout_sec=timeout_sec)
    try:
        assert spin_once_unless_shut_down(executor, 0.01)       # a live context turns
        executor.spin_once = shut_down_then_spin
        assert spin_once_unless_shut_down(executor, 0.01) is False
        assert spin_once_unless_shut_down(executor, 0.01) is False   # and stays ended
    finally:
        executor.shutdown()
        node.destroy_node()


# ---------------------------------------------------------------- 6. knee-sim run = knee-sim simulate

def numeric_differences(got, want, path=''):
    """(path, relative difference) of every number in want, which got must mirror key for key."""
    if isinstance(want, dict):
        assert set(got) == set(want), path
        return [d for k in want if k != 'wall_time_s' for d in numeric_differences(got[k], want[k], f'{path}/{k}')]
    if isinstance(want, (int, float)) and not isinstance(want, bool):
        return [(path, abs(got - want) / abs(want) if want else abs(got))]
    assert got == want, path
    return []


def test_knee_sim_run_gives_the_summary_of_simulate_and_records_the_outputs(tmp_path):
    knee_sim = Path(sys.executable).with_name('knee-sim')
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(_domain()), MPLBACKEND='Agg')
    small = ['--steps', '2', '--set', 'grid_per_compartment=12', '--rate', '4']
    jobs = {kind: subprocess.Popen([str(knee_sim), kind, *small, '--out', str(tmp_path / kind)], env=env,
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            for kind in ('run', 'simulate')}
    for kind, job in jobs.items():
        out, err = job.communicate(timeout=120)
        assert job.returncode == 0, f'knee-sim {kind}: {err[-3000:]}'
        assert 'Traceback' not in err, err[-3000:]
    run, simulate = (json.loads((tmp_path / kind / 'summary.json').read_text()) for kind in ('run', 'simulate'))
    differences = numeric_differences(run, simulate)
    worst = max(differences, key=lambda d: d[1])
    print(f'\nknee-sim run vs simulate: {len(differences)} numbers, max relative difference {worst[1]:.2e} '
          f'at {worst[0]}')
    assert worst[1] <= 1e-9 and run['steps'] == 2 and run['frames'] == 2 * 101
    surfaces = list(simulate['surfaces'])
    for kind in ('run', 'simulate'):
        for picture in ('damage', 'peak_pressure', 'cycle'):
            for name in surfaces:
                png = tmp_path / kind / f'{picture}_{name}.png'
                assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n', png
    # outputs.mcap: every output topic, readable by ours and by two independent readers, byte for byte
    mcap = tmp_path / 'run' / 'outputs.mcap'
    ours = {}
    for raw in open_bag(mcap).messages():
        ours.setdefault(raw.channel.topic, []).append(raw.data)
    for name in surfaces:
        assert len(ours[surface_topic(name, 'elements')]) == len(ours[surface_topic(name, 'summary')]) == run['frames']
        for leaf in ('mesh', 'marker', 'damage'):
            assert len(ours[surface_topic(name, leaf, 'wear')]) == run['steps']
    assert len(ours['/knee_sim/contact/solved_pose']) == run['frames']
    for reader in (mcap_ros2_reading, rosbags_reading):
        data, decoded = reader(mcap)
        assert data == ours, reader.__name__
        for name in surfaces:  # one of each kind decodes to what was published
            elements = decoded[surface_topic(name, 'elements')]
            assert [(f.name, f.offset, f.datatype) for f in elements.fields] == point_fields(ELEMENT_POINT)
            assert elements.width > 0 and elements.point_step == ELEMENT_POINT.itemsize
            ours_last = cloud_fields(RawCloud(ours[surface_topic(name, 'elements')][-1]))
            for field in elements.fields:  # each field at its offset and datatype, read by numpy alone
                values = np.ndarray((elements.width,), DATATYPES[field.datatype], bytes(elements.data),
                                    field.offset, (elements.point_step,))
                np.testing.assert_array_equal(values, ours_last[field.name], err_msg=field.name)
            damage = decoded[surface_topic(name, 'damage', 'wear')]
            assert [(f.name, f.offset, f.datatype) for f in damage.fields] == point_fields(DAMAGE_POINT)
            assert len(decoded[surface_topic(name, 'summary')].status) >= 3  # total, medial, lateral
            assert len(decoded[surface_topic(name, 'mesh', 'wear')].vertices) > 0


def mcap_ros2_reading(path):
    """{topic: [bytes]} and the last message of each topic decoded, by mcap_ros2."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    data, last = {}, {}
    with open(path, 'rb') as stream:
        for schema, channel, message in make_reader(stream).iter_messages(log_time_order=True):
            data.setdefault(channel.topic, []).append(bytes(message.data))
            last[channel.topic] = (schema, channel, message)
    factory = DecoderFactory()
    return data, {topic: factory.decoder_for(c.message_encoding, s)(m.data) for topic, (s, c, m) in last.items()}


def rosbags_reading(path):
    """The same by rosbags (its AnyReader on the .mcap, types from the file's own definitions)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore
    data, last = {}, {}
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, _, raw in reader.messages():
            data.setdefault(connection.topic, []).append(bytes(raw))
            last[connection.topic] = (connection, raw)
        return data, {topic: reader.deserialize(raw, c.msgtype) for topic, (c, raw) in last.items()}


def test_a_bad_actuator_sample_in_a_batch_is_refused_alone(monkeypatch):
    """The contact node reads actuator samples in batches; a truncated one among them is refused
    with a message, and every good sample around it is taken, in order."""
    from rclpy.serialization import serialize_message
    good = [serialize_message(JointState(name=['flexion', 'axial_force'], position=[0.01 * i, float('nan')],
                                         effort=[float('nan'), 500.0 + i])) for i in range(6)]
    for i, data in enumerate(good):  # stamps 1..6 ms
        message = JointState(name=['flexion', 'axial_force'], position=[0.01 * i, float('nan')],
                             effort=[float('nan'), 500.0 + i])
        message.header.stamp.nanosec = 1_000_000 * (i + 1)
        good[i] = serialize_message(message)
    with ros_context() as (context, executor, nodes):
        node = add(executor, nodes, ContactNode(context=context, parameter_overrides=parameters(
            pose_source='actuators', grid_per_compartment=8, contact_workers=0, cycle_period_s=1.0)))
        errors = []
        logger = node.get_logger()
        monkeypatch.setattr(node, 'get_logger', lambda: SimpleNamespace(error=errors.append, info=logger.info,
                                                                        warning=logger.warning))
        for data in good[:3] + [good[3][:20]] + good[3:]:
            node._on_actuators(data)
        node._read_actuators()
    assert len(errors) == 1 and errors[0].startswith('actuator sample refused: JointState of 20 bytes'), errors
    taken = [(t, value) for kind, t, value in node._pending if kind == 'actuators']
    assert [t for t, _ in taken] == [1_000_000 * (i + 1) for i in range(6)]
    assert [value['axial_force'] for _, value in taken] == [500.0 + i for i in range(6)]
    assert node.received[pipeline.ACTUATOR_TOPIC] == 7


def test_a_bad_pose_sample_is_refused_alone_naming_its_topic(monkeypatch):
    """The contact node reads its pose streams raw: a truncated sample is refused with a message
    naming the topic, and the good samples around it are taken, in order, with rclpy's floats."""
    from geometry_msgs.msg import TransformStamped
    from rclpy.serialization import serialize_message
    good = []
    for i in range(4):   # stamps 1..4 ms
        message = TransformStamped()
        message.header.stamp.nanosec = 1_000_000 * (i + 1)
        message.transform.translation.x, message.transform.rotation.w = 0.001 * i, 1.0
        good.append(serialize_message(message))
    with ros_context() as (context, executor, nodes):
        node = add(executor, nodes, ContactNode(context=context, parameter_overrides=parameters(
            grid_per_compartment=8, contact_workers=0, cycle_period_s=1.0)))
        errors = []
        logger = node.get_logger()
        monkeypatch.setattr(node, 'get_logger', lambda: SimpleNamespace(error=errors.append, info=logger.info,
                                                                        warning=logger.warning))
        topic, stream = next(iter(pipeline.pose_streams(node.config).items()))
        for data in good[:2] + [good[2][:30]] + good[2:]:
            node._on_pose(data, topic, stream)
    assert len(errors) == 1 and errors[0].startswith(f'{topic}: pose sample refused: TransformStamped of 30 bytes'), errors
    taken = [(t, value) for kind, t, value in node._pending if kind == stream]
    assert [t for t, _ in taken] == [1_000_000 * (i + 1) for i in range(4)]
    assert [pose[0, 3] for _, pose in taken] == [0.001 * i * 1000.0 for i in range(4)]   # mm
    assert node.received[topic] == 5
