"""Real-time factor of `knee-sim run` on the DM simulator bag, and its cost over `knee-sim simulate`.

1 kHz actuator feedback analysed at 101 frames per cycle, about 5,000 elements
(grid_per_compartment 56), progressive, 10 steps. Both commands run as users run them, as
subprocesses, whole (start-up, pictures and exit included), alternately --repeats times; the
figures are medians, with every run listed. Both solve the contact on the same two worker
processes (contact_workers 2), so the ratio is what the ROS transport adds. The replay rate
only sets how fast the bag may be read; the graph paces it (knee-sim run waits while two
cycles are framed and not yet analysed), so the real-time factor is the graph's own speed.
The JSON also holds a machine reference measured before and after the runs: one contact cycle
solved in one process (reference_cycle_s_*), so runs on a VM whose speed drifts can be compared,
and the steady-state factor: bag time over wall time of the cycles a run of 2S steps has beyond
one of S (start-up and pictures cancel out), what a long replay approaches.
The live view's cost: the same run with `--live` and no client, and with one client (in this
process, on loopback) subscribed to every topic and reading everything, as ratios of their
real-time factors to the run's without `--live` (target: within 5 %).
Run:
    .venv/bin/python bench/graph.py [--rate R] [--repeats N]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(1, str(Path(__file__).resolve().parents[1] / 'tests'))  # the protocol client of the tests
from common import best_time_s, emit  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
KNEE_SIM = Path(sys.executable).with_name('knee-sim')
BAG = REPO / 'bags' / 'dm_simulator_gait'
STEPS = 10
COMMON = ['--mode', 'progressive', '--set', 'grid_per_compartment=56']


def timed(command: list[str]) -> tuple[float, dict]:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', MPLBACKEND='Agg')
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f'{" ".join(command)} failed:\n{done.stderr[-3000:]}')
    out = Path(command[command.index('--out') + 1])
    return wall, json.loads((out / 'summary.json').read_text())


def timed_live(command: list[str], watch: bool) -> tuple[float, dict, dict]:
    """Wall time and summary of a `--live 127.0.0.1:0` run, and what a client subscribed to every
    topic received (messages, bytes) if `watch`; the client reads until the run closes it."""
    import asyncio
    import re
    import threading
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', MPLBACKEND='Agg')
    start = time.perf_counter()
    job = subprocess.Popen([*command, '--live', '127.0.0.1:0'], env=env, stdout=subprocess.DEVNULL,
                           stderr=subprocess.PIPE, text=True)
    lines, found, received = [], threading.Event(), {'messages': 0, 'bytes': 0}

    def drain():
        for line in job.stderr:
            lines.append(line)
            if 'live view: ws://' in line:
                found.set()
    threading.Thread(target=drain, daemon=True).start()

    async def client(url):
        from foxglove_ws import connect, receive_all, subscribe
        ws = await connect(url)
        info, advertised = await channels_now(ws)
        await subscribe(ws, advertised, set(advertised))
        await receive_all(ws, received)
    if watch and found.wait(120):
        url = re.search(r'live view: (ws://\S+)', next(line for line in lines if 'live view: ws://' in line)).group(1)
        asyncio.run(client(url))
    job.wait()
    wall = time.perf_counter() - start
    if job.returncode != 0:
        sys.exit(f'{" ".join(command)} --live failed:\n{"".join(lines)[-3000:]}')
    out = Path(command[command.index('--out') + 1])
    return wall, json.loads((out / 'summary.json').read_text()), received


async def channels_now(ws):
    """serverInfo and every channel the run advertises (all at once, as it connects)."""
    from foxglove_ws import channels
    return await channels(ws, {'/knee_sim/contact/solved_pose', '/tf'})


def same_summary(a: dict, b: dict) -> bool:
    """Every number of the two summaries equal to 1e-9 relative, wall_time_s aside."""
    def numbers(node, path=()):
        if isinstance(node, dict):
            for key, value in node.items():
                if key != 'wall_time_s':
                    yield from numbers(value, path + (key,))
        elif isinstance(node, (int, float)) and not isinstance(node, bool):
            yield path, float(node)
    left, right = dict(numbers(a)), dict(numbers(b))
    return left.keys() == right.keys() and all(abs(left[k] - right[k]) <= 1e-9 * abs(left[k]) for k in left)


def embree_threads_ratio() -> float:
    """Wall time of two threads casting over one thread doing the same work twice: 0.5 means the
    ray engine releases the interpreter lock (it does, called directly), 1 that it holds it."""
    import threading

    import numpy as np

    from knee_wear_core.experiments.designs import dm_femur
    from knee_wear_core.contact.raycast import EmbreeEngine
    engine = EmbreeEngine(dm_femur().mesh)
    origins = np.random.default_rng(0).random((200_000, 3)) * 40 - 20
    origins[:, 1] = -50
    directions = np.tile([0.0, 1.0, 0.0], (len(origins), 1))

    def work():
        for _ in range(5):
            engine.first_face(origins, directions)
    start = time.perf_counter()
    work()
    work()
    serial = time.perf_counter() - start
    threads = [threading.Thread(target=work) for _ in range(2)]
    start = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return (time.perf_counter() - start) / serial


def reference_cycle_s() -> float:
    """This machine's speed now: one load-mode contact cycle of the same bag and grid, solved in
    this process with no workers (best of 3). The targets are absolute, but this VM's speed
    drifts by a third over a day; a run's factor is read against the reference beside it."""
    from knee_wear_core.run import pipeline
    from knee_wear_core.bagio import open_bag
    config = pipeline.PipelineConfig.from_mapping({'pose_source': 'actuators', 'grid_per_compartment': 56})
    bag = open_bag(BAG)
    framer = pipeline.make_framer(config, bag.metadata)
    cycle = next(pipeline.analysis_to_cycle(config, c) for raw, msg in bag.decoded_messages(pipeline.topics(config))
                 for c in pipeline.feed(framer, raw.channel.topic, msg))
    joint = pipeline.build_joint(config)
    return best_time_s(lambda: joint.run_cycle_with_results(cycle), 3)


def compile_sources() -> None:
    """Bytecode for the editable packages, as an installed package has it: with
    PYTHONDONTWRITEBYTECODE set (this machine), each command would compile them anew."""
    import compileall
    compileall.compile_dir(str(REPO / 'src'), quiet=1)


def main() -> None:
    compile_sources()
    parser = argparse.ArgumentParser()
    parser.add_argument('--rate', type=float, default=32.0, help='replay rate of knee-sim run (default 32)')
    parser.add_argument('--repeats', type=int, default=3, help='runs of each command (default 3)')
    args = parser.parse_args()
    sims, runs, longs, equal = [], [], [], []
    quiet_lives, watched_lives, received = [], [], []
    reference_before = reference_cycle_s()
    steps = ['--steps', str(STEPS)]
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeats):
            sim_wall, sim = timed([str(KNEE_SIM), 'simulate', str(BAG), *COMMON, *steps, '--out', f'{tmp}/sim{k}'])
            run_wall, run = timed([str(KNEE_SIM), 'run', str(BAG), *COMMON, *steps, '--rate', str(args.rate),
                                   '--out', f'{tmp}/run{k}'])
            long_wall, _ = timed([str(KNEE_SIM), 'run', str(BAG), *COMMON, '--steps', str(2 * STEPS),
                                  '--rate', str(args.rate), '--out', f'{tmp}/long{k}'])
            run_command = [str(KNEE_SIM), 'run', str(BAG), *COMMON, *steps, '--rate', str(args.rate)]
            quiet_wall, quiet, _ = timed_live([*run_command, '--out', f'{tmp}/quiet{k}'], watch=False)
            watched_wall, watched, got = timed_live([*run_command, '--out', f'{tmp}/watched{k}'], watch=True)
            quiet_lives.append(quiet_wall)
            watched_lives.append(watched_wall)
            received.append(got)
            equal.append(same_summary(run, quiet) and same_summary(run, watched))
            print(f'repeat {k + 1}: run --live, no client {quiet_wall:.2f} s; one client reading every topic '
                  f'{watched_wall:.2f} s ({got["messages"]} messages, {got["bytes"] / 1e6:.1f} MB)')
            sims.append(sim_wall)
            runs.append(run_wall)
            longs.append(long_wall)
            equal.append(same_summary(sim, run))
            print(f'repeat {k + 1}: simulate {sim_wall:.2f} s, run {run_wall:.2f} s, summaries equal: {equal[-1]}; '
                  f'run of {2 * STEPS} steps {long_wall:.2f} s')
    from knee_wear_core.bagio import open_bag
    period = float(open_bag(BAG).metadata['cycle_period_s'])
    bag_time = run['steps'] * period  # the analysed cycles the replay had to play
    sim_wall, run_wall = statistics.median(sims), statistics.median(runs)
    print(f'median: knee-sim simulate {sim_wall:.2f} s; knee-sim run (rate {args.rate:g}) {run_wall:.2f} s '
          f'for {bag_time:.2f} s of analysed bag time ({run["steps"]} cycles of {period} s)')
    print(f'real-time factor {bag_time / run_wall:.2f} (target >= 2), transport overhead {run_wall / sim_wall:.2f} '
          f'(target < 1.5), summaries equal to 1e-9: {all(equal)}')
    extra = statistics.median(longs) - run_wall   # the wall time of STEPS more cycles
    steady = STEPS * period / extra if extra > 0 else float('nan')
    print(f'steady state: {STEPS} more cycles take {extra:.2f} s, {steady:.2f} times real time '
          f'(start-up and pictures cancel out)')
    live_quiet = run_wall / statistics.median(quiet_lives)        # real-time factor over the run's
    live_watched = run_wall / statistics.median(watched_lives)
    print(f'--live: real-time factor {live_quiet:.3f} of the run without it with no client, {live_watched:.3f} '
          f'with one client subscribed to everything (target >= 0.95)')
    reference_after = reference_cycle_s()
    print(f'machine reference: one contact cycle in one process takes {reference_before:.3f} s before the runs, '
          f'{reference_after:.3f} s after')
    threads = embree_threads_ratio()
    print(f'two threads casting take {threads:.2f} of the serial time (0.5: the ray engine releases the GIL)')
    emit({'real_time_factor': bag_time / run_wall, 'transport_overhead': run_wall / sim_wall,
          'run_wall_s': run_wall, 'simulate_wall_s': sim_wall, 'run_walls_s': runs, 'simulate_walls_s': sims,
          'bag_time_s': bag_time, 'rate': args.rate, 'elements': 5095, 'steps': run['steps'],
          'contact_workers': 2, 'summaries_equal': all(equal), 'embree_two_threads_over_serial': threads,
          'steady_state_real_time_factor': steady, 'run_2s_walls_s': longs,
          'reference_cycle_s_before': reference_before, 'reference_cycle_s_after': reference_after,
          'live_no_client_rtf_ratio': live_quiet, 'live_one_client_rtf_ratio': live_watched,
          'live_no_client_walls_s': quiet_lives, 'live_one_client_walls_s': watched_lives,
          'live_client_received': received})


if __name__ == '__main__':
    main()
