"""Publish-time error of replay_node at 1 kHz, next to this machine's own scheduling stalls.

replay_node plays the DM simulator bag's actuator stream (1 kHz JointState) to a subscriber on
loopback DDS, and keeps publish wall time minus scheduled wall time for every message. On a
shared VM the tail of that error is set by the machine, not the node: a pause of the whole VM
makes every message due during it late. So each repeat is paired with a baseline run in the same
process: a plain Python loop that sleeps to the same 1 ms schedule for the same time, with no ROS.
Its lateness is the floor the node cannot beat. The node is set up as its executable sets it up
(entry.freeze_heap after construction: a full garbage collection stops the publishing thread).
Run:
    .venv/bin/python bench/replay.py [--repeats N] [--duration S]
"""
import argparse
import gc
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import emit  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
BAG = REPO / 'bags' / 'dm_simulator_gait'
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


def replay_error_ms(duration_s: float) -> np.ndarray:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from knee_sim_ros.nodes.entry import freeze_heap
    from knee_sim_ros.nodes.replay_node import ReplayNode
    from knee_wear_core.run import pipeline

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=60 + os.getpid() % 100)
    executor = SingleThreadedExecutor(context=context)
    got = []
    listener = Node('listener', context=context)
    listener.create_subscription(JointState, pipeline.ACTUATOR_TOPIC, got.append,
                                 QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE), raw=True)
    executor.add_node(listener)
    replay = ReplayNode(context=context, parameter_overrides=[
        Parameter('bag', value=str(BAG)), Parameter('playback_duration', value=duration_s),
        Parameter('topics', value=[pipeline.ACTUATOR_TOPIC]), Parameter('start_paused', value=True)])
    executor.add_node(replay)
    freeze_heap()  # as the replay_node executable does (entry.run_node)
    deadline = time.monotonic() + 10
    while replay.publishers_by_topic[pipeline.ACTUATOR_TOPIC].get_subscription_count() == 0:
        executor.spin_once(timeout_sec=0.01)
        if time.monotonic() > deadline:
            sys.exit('the listener never matched the replay publisher')
    replay.resume()
    expected = replay.end - replay.begin
    deadline = time.monotonic() + duration_s + 10
    while not (replay.finished.is_set() and len(got) == expected) and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.01)
    if len(got) != expected:
        sys.exit(f'the listener got {len(got)} of {expected} messages')
    errors = np.array(replay.stats) / 1e6
    replay.stop()
    for node in (replay, listener):
        executor.remove_node(node)
        node.destroy_node()
    executor.shutdown()
    rclpy.shutdown(context=context)
    gc.unfreeze()
    return errors


def sleep_loop_error_ms(duration_s: float) -> np.ndarray:
    """The same 1 ms schedule kept by a bare loop: sleep to just before, then yield until due."""
    start = time.time_ns() + 1_000_000
    errors = []
    for k in range(int(duration_s * 1000)):
        target = start + k * 1_000_000
        remaining = target - time.time_ns()
        if remaining > 200_000:
            time.sleep((remaining - 200_000) / 1e9)
        while time.time_ns() < target:
            time.sleep(0)
        errors.append(time.time_ns() - target)
    return np.array(errors) / 1e6


def figures(errors: np.ndarray) -> dict:
    return {'median_ms': float(np.median(errors)), 'p99_ms': float(np.percentile(errors, 99)),
            'max_ms': float(errors.max()), 'late_1ms_fraction': float(np.mean(errors > 1.0))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeats', type=int, default=5)
    parser.add_argument('--duration', type=float, default=2.0, help='seconds of the bag per repeat')
    args = parser.parse_args()
    rows = []
    for repeat in range(args.repeats):
        node, floor = figures(replay_error_ms(args.duration)), figures(sleep_loop_error_ms(args.duration))
        rows.append((node, floor))
        print(f'repeat {repeat + 1}: replay_node median {node["median_ms"]:.4f} ms, p99 {node["p99_ms"]:.3f} ms, '
              f'max {node["max_ms"]:.1f} ms | bare sleep loop median {floor["median_ms"]:.4f} ms, '
              f'p99 {floor["p99_ms"]:.3f} ms, max {floor["max_ms"]:.1f} ms', flush=True)
    summary = {f'{who}_{key}': statistics.median(row[i][key] for row in rows)
               for i, who in enumerate(('replay', 'sleep_loop')) for key in rows[0][0]}
    print(f'median over {args.repeats} repeats of {args.duration:g} s at 1 kHz: replay_node p99 '
          f'{summary["replay_p99_ms"]:.3f} ms, the bare loop {summary["sleep_loop_p99_ms"]:.3f} ms')
    emit(dict(summary, repeats=args.repeats, duration_s=args.duration, rate_hz=1000,
              best_replay_p99_ms=min(row[0]['p99_ms'] for row in rows)))


if __name__ == '__main__':
    main()
