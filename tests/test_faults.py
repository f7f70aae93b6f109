"""Faults injected into the real `knee-sim run`, each case a subprocess in a session of its own.

A contact worker killed (kill -9) at a random moment: the run completes with the uninterrupted
summary. SIGTERM, SIGINT and SIGHUP at several steps: an exit code that says so, the recording
finalised (the mcap library reads its summary section), no process of the command's group left,
and `--resume` reaching the uninterrupted summary to 1e-12. The parent SIGKILLed: its children
end too. Every way to misspell a parameter is refused, naming it. Small runs (6 steps, 12 x 12
elements a compartment, 4 x real time) keep the file to a few minutes; the cases wait for a
progress line before they strike, never a fixed time, so a loaded machine only makes them slower.
"""
import json
import os
import random
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from rosgraph import _domain

BIN = Path(sys.executable).parent
STEPS = 6
SMALL = ['--steps', str(STEPS), '--set', 'grid_per_compartment=12', '--rate', '4']
ENV = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(_domain()), MPLBACKEND='Agg')
RUN_S = 240   # the longest a small run may take on a loaded machine


class Command:
    """A knee-sim process in its own session (so its process group is its own), stderr read as it comes."""

    def __init__(self, *args, executable='knee-sim'):
        self.process = subprocess.Popen([str(BIN / executable), *args], env=ENV, stdout=subprocess.PIPE,
                                        stderr=subprocess.PIPE, text=True, start_new_session=True)
        self.err, self.out = '', ''
        self._readers = [threading.Thread(target=self._read, args=(self.process.stderr, 'err'), daemon=True),
                         threading.Thread(target=self._read, args=(self.process.stdout, 'out'), daemon=True)]
        for reader in self._readers:
            reader.start()

    def _read(self, stream, name):
        for chunk in iter(lambda: stream.read(1), ''):
            setattr(self, name, getattr(self, name) + chunk)

    def wait_for(self, text: str, timeout: float = RUN_S) -> None:
        end = time.monotonic() + timeout
        while text not in self.err:
            assert self.process.poll() is None, f'ended before {text!r}:\n{self.err[-3000:]}'
            assert time.monotonic() < end, f'no {text!r} in {timeout} s:\n{self.err[-3000:]}'
            time.sleep(0.02)

    def finish(self, timeout: float = RUN_S) -> int:
        code = self.process.wait(timeout=timeout)
        for reader in self._readers:
            reader.join(timeout=10)
        return code

    def children(self) -> list[int]:
        """The command's forked child processes, oldest first (the contact workers are started first;
        multiprocessing's resource tracker, an exec'd process, is not one of them)."""
        pid = self.process.pid
        found = []
        for task in Path(f'/proc/{pid}/task').iterdir():
            found += [int(p) for p in (task / 'children').read_text().split()
                      if b'knee-sim' in Path(f'/proc/{p}/cmdline').read_bytes()]
        return sorted(found, key=lambda p: int(Path(f'/proc/{p}/stat').read_text().rsplit(')', 1)[1].split()[19]))

    def group_is_empty(self, timeout: float = 20) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            try:
                os.killpg(self.process.pid, 0)
            except ProcessLookupError:
                return True
            time.sleep(0.05)
        os.killpg(self.process.pid, signal.SIGKILL)  # nothing of a failed case outlives the test
        return False


def completed_run(out: Path, *args) -> dict:
    command = Command('run', *args, '--out', str(out))
    code = command.finish()
    assert code == 0, command.err[-3000:]
    assert 'Traceback' not in command.err, command.err[-3000:]
    assert command.group_is_empty()
    return json.loads((out / 'summary.json').read_text())


def differences(got, want, path=''):
    """The worst relative difference of the numbers of want, which got must mirror key for key."""
    if isinstance(want, dict):
        assert set(got) - {'wall_time_s'} == set(want) - {'wall_time_s'}, path
        return max([differences(got[k], want[k], f'{path}/{k}') for k in want if k != 'wall_time_s'], default=0.0)
    if isinstance(want, (int, float)) and not isinstance(want, bool):
        return abs(got - want) / abs(want) if want else abs(got)
    assert got == want, path
    return 0.0


@pytest.fixture(scope='module')
def reference(tmp_path_factory):
    summary = completed_run(tmp_path_factory.mktemp('reference'), *SMALL)
    assert summary['complete'] is True and summary['steps_done'] == summary['steps'] == STEPS
    return summary


@pytest.mark.parametrize('seed', [1, 2, 3])
def test_a_contact_worker_killed_at_a_random_moment_is_replaced_and_the_run_completes_the_same(
        reference, tmp_path, seed):
    chance = random.Random(seed)
    command = Command('run', *SMALL, '--out', str(tmp_path))
    command.wait_for(f'step {chance.randint(1, STEPS - 2)}/{STEPS}')
    time.sleep(chance.uniform(0, 0.3))
    victim = command.children()[chance.randint(0, 1)]
    os.kill(victim, signal.SIGKILL)
    assert command.finish() == 0, command.err[-3000:]
    assert 'ended unexpectedly (exit code -9): replaced' in command.err, command.err[-3000:]
    assert 'Traceback' not in command.err, command.err[-3000:]
    assert command.group_is_empty()
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert summary['complete'] is True
    assert differences(summary, reference) == 0.0   # the same segments, whoever solved them


STRIKES = [(signal.SIGTERM, 1), (signal.SIGTERM, 3), (signal.SIGTERM, 5),
           (signal.SIGINT, 1), (signal.SIGINT, 3), (signal.SIGINT, 5), (signal.SIGHUP, 2)]


@pytest.mark.parametrize('number, step', STRIKES, ids=[f'{s.name}-after-step-{k}' for s, k in STRIKES])
def test_a_stop_signal_keeps_a_finalised_recording_and_resume_reaches_the_same_summary(
        reference, tmp_path, number, step):
    from mcap.reader import make_reader
    command = Command('run', *SMALL, '--out', str(tmp_path))
    command.wait_for(f'step {step}/{STEPS}')
    command.process.send_signal(number)
    assert command.finish() == 128 + number, command.err[-3000:]
    assert 'Traceback' not in command.err and '[FATAL]' not in command.err, command.err[-3000:]
    assert command.group_is_empty()
    line = command.err.strip().splitlines()[-1]
    assert f'interrupted by {number.name}' in line and f'knee-sim run --resume {tmp_path}' in line, line
    with open(tmp_path / 'outputs.mcap', 'rb') as stream:
        assert make_reader(stream).get_summary() is not None
    stopped = json.loads((tmp_path / 'summary.json').read_text())
    # the signal may land as the last step is taken: its worn geometry is then not all out, and the
    # run is still incomplete (nothing finished-looking is written; resume completes it)
    assert stopped['complete'] is False and step <= stopped['steps_done'] <= STEPS, stopped
    assert (tmp_path / 'state' / 'wear_state.npz').is_file()
    assert not list(tmp_path.glob('*.png')) and not list(tmp_path.glob('worn_*.stl'))  # no finished-looking results
    resumed = completed_run(tmp_path, '--resume', str(tmp_path), '--rate', '4')
    assert resumed['complete'] is True
    assert differences(resumed, reference) <= 1e-12
    assert (tmp_path / 'outputs_part1.mcap').is_file()


def test_the_parent_killed_outright_takes_its_children_with_it(tmp_path):
    command = Command('run', *SMALL, '--out', str(tmp_path))
    command.wait_for(f'step 1/{STEPS}')
    children = command.children()
    assert len(children) >= 2
    command.process.kill()
    command.finish()
    assert command.group_is_empty(timeout=10), 'children outlived a SIGKILLed parent'
    from knee_wear_core.run import slab
    left = list(Path(slab._directory()).glob(f'{slab.PREFIX}{command.process.pid}-*'))
    assert left, 'the killed run had cycle files to leave'
    assert set(map(str, left)) <= set(slab.remove_stale())   # as the next pool does: they go
    assert not list(Path(slab._directory()).glob(f'{slab.PREFIX}{command.process.pid}-*'))


def test_a_layer_worn_through_stops_both_commands_at_that_step_keeping_the_steps_before(tmp_path):
    """So many cycles that the insert wears through at step 5 of 6: a result (where and when it
    wears through), not bad input. run and simulate keep the four steps done, marked incomplete with
    the same reason and figures, exit 1, and do not offer a resume that would stop there again."""
    stopped = {}
    for kind in ('simulate', 'run'):
        command = Command(kind, *SMALL, '--cycles', '1e10', '--out', str(tmp_path / kind))
        assert command.finish() == 1, command.err[-3000:]
        assert 'Traceback' not in command.err, command.err[-3000:]
        assert command.group_is_empty()
        line = command.err.strip().splitlines()[-1]
        assert 'a resumed run would stop at this step again' in line and '--resume' not in line, line
        stopped[kind] = json.loads((tmp_path / kind / 'summary.json').read_text())
        assert (tmp_path / kind / 'state' / 'wear_state.npz').is_file()
        assert not list((tmp_path / kind).glob('*.png')) and not list((tmp_path / kind).glob('worn_*.stl'))
    assert stopped['run']['complete'] is False and stopped['run']['steps_done'] == 4
    assert stopped['run']['stopped'].startswith('step 5 not taken: surface tibial_insert: element ')
    assert 'worn through its layer at step 5' in stopped['run']['stopped']
    assert stopped['simulate']['stopped'] == stopped['run']['stopped']
    run, simulate = ({k: v for k, v in stopped[kind].items() if k != 'frames'} for kind in ('run', 'simulate'))
    assert differences(run, simulate) <= 1e-9   # frames: run counts step 5's, solved and recorded, too


def refused(command: Command, *names) -> str:
    assert command.finish(timeout=120) == 2, command.err[-3000:]
    assert 'Traceback' not in command.err, command.err[-3000:]
    assert command.group_is_empty()
    for name in names:
        assert name in command.err, command.err[-3000:]
    return command.err


def test_a_misspelt_set_is_refused_naming_the_nearest(tmp_path):
    for kind in ('run', 'simulate'):
        refused(Command(kind, '--set', 'stepz=3', '--out', str(tmp_path)), "'stepz'", 'did you mean steps')
        refused(Command(kind, '--set', 'wear_factr=1', '--out', str(tmp_path)), "'wear_factr'")


def test_a_misspelt_name_in_a_params_file_is_refused_naming_the_file_and_the_nearest(tmp_path):
    text = Path('src/knee_sim_ros/config/dm_tkr.yaml').read_text().replace('    steps: 10', '    stepz: 10')
    params = tmp_path / 'typo.yaml'
    params.write_text(text)
    for kind in ('run', 'simulate'):
        refused(Command(kind, '--params', str(params), '--out', str(tmp_path / kind)),
                str(params), "'stepz'", 'did you mean steps')
    (tmp_path / 'section.yaml').write_text('contact_nod:\n  ros__parameters:\n    steps: 2\n')
    refused(Command('simulate', '--params', str(tmp_path / 'section.yaml'), '--out', str(tmp_path)), 'contact_nod')


@pytest.mark.parametrize('node, typo, nearest', [('contact_node', 'stepz', 'steps'), ('wear_node', 'state_dri', 'state_dir'),
                                                  ('replay_node', 'rat', 'rate')])
def test_a_misspelt_node_override_is_refused_naming_the_nearest(node, typo, nearest):
    command = Command('--ros-args', '-p', f'{typo}:=3', '-p', 'bag:=bags/dm_fluoro_gait',
                      '-p', 'grid_per_compartment:=8', executable=node)
    refused(command, f'{node}: unknown parameter', f"'{typo}'", f'did you mean {nearest}')


def test_an_output_folder_that_cannot_be_written_is_refused_in_one_line_before_any_work(tmp_path):
    for kind in ('run', 'simulate'):
        err = refused(Command(kind, '--out', '/etc/passwd/x'), '--out /etc/passwd/x: cannot write there')
        assert len(err.strip().splitlines()) == 1, err


def test_resume_refuses_settings_of_its_own_and_a_folder_with_no_run(tmp_path):
    refused(Command('simulate', '--resume', str(tmp_path)), f'--resume {tmp_path}: no run to resume there')
    refused(Command('simulate', '--resume', str(tmp_path), '--steps', '3'), 'do not give --steps too')


def test_the_graph_s_parameter_lists_are_what_the_nodes_declare():
    import rclpy
    from knee_sim_ros.parameters.nodes import NODES
    from knee_sim_ros.nodes.replay_node import ReplayNode
    from knee_sim_ros.parameters.rosgraph import as_parameters
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = ReplayNode(context=context, parameter_overrides=as_parameters({'bag': 'bags/dm_fluoro_gait'}),
                          start_parameter_services=False)
        try:
            assert set(node._parameters) == set(NODES['replay_node'])
        finally:
            node.stop()
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def test_another_publisher_on_the_graph_s_topics_stops_the_run_as_untrustworthy(tmp_path):
    """Another graph on the same ROS domain (here a player of fluoroscopy samples) would mix its
    messages into this run's: the run stops, non-zero and marked incomplete, naming the topic."""
    import rclpy
    from geometry_msgs.msg import TransformStamped
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(ENV['ROS_DOMAIN_ID']))
    playing = threading.Event()
    try:
        node = rclpy.create_node('another_graph', context=context)
        publisher = node.create_publisher(TransformStamped, '/knee_sim/fluoroscopy', 10)
        sample = TransformStamped()
        sample.transform.rotation.w = 1.0

        def play():
            while not playing.wait(0.02):
                publisher.publish(sample)
        player = threading.Thread(target=play, daemon=True)
        command = Command('run', *SMALL[:-2], '--rate', '1', '--out', str(tmp_path))  # time to discover it
        player.start()
        code = command.finish()
        assert code == 1, command.err[-3000:]
        assert '/knee_sim/fluoroscopy:' in command.err and 'ROS_DOMAIN_ID' in command.err, command.err[-3000:]
        summary = json.loads((tmp_path / 'summary.json').read_text())
        assert summary['complete'] is False and summary['steps_done'] < STEPS
        assert command.group_is_empty()
    finally:
        playing.set()
        rclpy.shutdown(context=context)
