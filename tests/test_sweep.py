"""knee-sim sweep on real dask processes: a scheduler and workers started with dask's own command
line on loopback, a worker killed mid-sweep, a sweep stopped by SIGINT and resumed. Tiny runs
(8x8 elements per compartment, one step) keep it quick; each run is the simulate pipeline."""
import json
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
BAG = REPO / 'bags' / 'force5_patellofemoral'
SMALL = ['--set', 'grid_per_compartment=8', '--set', 'steps=1', '--set', 'frames_per_cycle=21']


def sweep(out, *extra, wait=True, **popen):
    command = [str(BIN / 'knee-sim'), 'sweep', str(BAG), *SMALL, '--out', str(out), *extra]
    if not wait:
        return subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                start_new_session=True, **popen)
    return subprocess.run(command, capture_output=True, text=True, timeout=600)


def log_lines(out) -> list[dict]:
    path = Path(out) / 'sweep_log.jsonl'
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


def run_folders(out) -> set[str]:
    return {p.name for p in Path(out).iterdir() if p.is_dir() and (p / 'summary.json').exists()}


def planned(out) -> set[str]:
    return {r['name'] for r in json.loads((Path(out) / 'sweep.json').read_text())['runs']}


def wait_for(condition, timeout=300, what='condition'):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return
        time.sleep(0.2)
    raise AssertionError(f'timed out waiting for {what}')


def stop_after_first_run(process, out, stop) -> str:
    """Wait for the sweep's first stored run, call stop(), and return the sweep's stderr."""
    try:
        wait_for(lambda: log_lines(out) or process.poll() is not None, what='a first finished run')
        assert process.poll() is None, 'the sweep ended before it could be disturbed'
        stop()
        return process.communicate(timeout=600)[1]
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


@pytest.fixture
def dask_cluster(tmp_path):
    """A dask scheduler and two single-thread workers, each its own process, on loopback only."""
    port = free_port()
    address = f'tcp://127.0.0.1:{port}'
    common = dict(cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    scheduler = subprocess.Popen([str(BIN / 'dask'), 'scheduler', '--host', '127.0.0.1', '--port', str(port),
                                  '--no-dashboard'], **common)
    workers = [subprocess.Popen([str(BIN / 'dask'), 'worker', address, '--nworkers', '1', '--nthreads', '1',
                                 '--no-dashboard', '--host', '127.0.0.1', '--no-nanny'], **common)
               for _ in range(2)]
    try:
        from distributed import Client
        with Client(address, timeout='60s') as client:
            client.wait_for_workers(2, timeout=120)
        yield address, workers
    finally:  # the workers first: left without their scheduler they wait to reconnect (30 s each)
        for group in (workers, [scheduler]):
            for process in group:
                if process.poll() is None:
                    process.terminate()
            for process in group:
                try:
                    process.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    process.kill()
                    process.wait()


def test_a_sweep_through_a_running_scheduler_equals_plain_simulate(tmp_path, dask_cluster):
    address, workers = dask_cluster
    out = tmp_path / 'sweep'
    done = sweep(out, '--vary', 'pose_offset_z_deg=-1,1', '--vary', 'modulus_mpa=2.0', '--scheduler', address)
    assert done.returncode == 0, done.stderr
    assert run_folders(out) == planned(out) == {'nominal', 'pose_offset_z_deg=-1', 'pose_offset_z_deg=1',
                                                'modulus_mpa=2'}
    pids = {int(line['worker'].rsplit(':', 1)[1]) for line in log_lines(out)}
    assert pids <= {w.pid for w in workers}, 'every run was made by one of the two dask workers'
    table = (out / 'sweep_table.csv').read_text().splitlines()
    assert table[0].startswith('run,parameter,value,surface,quantity,result,nominal,change,change_percent')
    assert len(table) == 1 + 4 * 2 * 4   # runs x surfaces x quantities
    plain = subprocess.run([str(BIN / 'knee-sim'), 'simulate', str(BAG), *SMALL, '--set', 'pose_offset_z_deg=1',
                            '--out', str(tmp_path / 'plain')], capture_output=True, text=True, timeout=300)
    assert plain.returncode == 0, plain.stderr
    ours, theirs = (json.loads(p.read_text()) for p in (out / 'pose_offset_z_deg=1' / 'summary.json',
                                                         tmp_path / 'plain' / 'summary.json'))
    ours.pop('wall_time_s'), theirs.pop('wall_time_s')
    assert ours == theirs
    nominal = json.loads((out / 'nominal' / 'summary.json').read_text())
    assert nominal['surfaces']['patella']['max_damage_mm'] != ours['surfaces']['patella']['max_damage_mm']


def test_a_worker_killed_mid_sweep_loses_no_run_and_stores_each_once(tmp_path, dask_cluster):
    address, workers = dask_cluster
    out = tmp_path / 'sweep'
    process = sweep(out, '--vary', 'pose_offset_x_mm=-1,1', '--vary', 'pose_offset_z_mm=-1,1',
                    '--vary', 'load_scale=0.9,1.1', '--scheduler', address, wait=False)

    def kill_a_worker():
        workers[0].send_signal(signal.SIGKILL)
        workers[0].wait(timeout=30)

    stderr = stop_after_first_run(process, out, kill_a_worker)
    assert process.returncode == 0, stderr
    names = [line['run'] for line in log_lines(out)]
    assert sorted(names) == sorted(planned(out)), 'every run stored exactly once'
    assert run_folders(out) == planned(out)
    assert not [p for p in out.iterdir() if p.name.startswith('.partial')]
    survivor = workers[1].pid
    assert any(line['worker'].endswith(f':{survivor}') for line in log_lines(out))


def test_a_sweep_stopped_by_sigint_resumes_without_redoing_or_losing_a_run(tmp_path):
    out = tmp_path / 'sweep'
    vary = ['--vary', 'pose_offset_y_deg=-1,1', '--vary', 'modulus_mpa=1.0,2.0', '--jobs', '1']
    process = sweep(out, *vary, wait=False)
    stderr = stop_after_first_run(process, out, lambda: process.send_signal(signal.SIGINT))
    assert process.returncode == 130, stderr
    assert 'the same command resumes' in stderr
    first = {line['run'] for line in log_lines(out)}
    assert first and first < planned(out), 'stopped part way'
    assert run_folders(out) == first, 'a run folder exists only for a finished run'
    stamps = {name: (out / name / 'summary.json').stat().st_mtime_ns for name in first}
    again = sweep(out, *vary)
    assert again.returncode == 0, again.stderr
    assert f'{len(first)} already finished' in again.stdout
    assert {name: (out / name / 'summary.json').stat().st_mtime_ns for name in first} == stamps
    names = [line['run'] for line in log_lines(out)]
    assert sorted(names) == sorted(planned(out)), 'each run made once over both starts'


def test_bad_vary_is_refused_before_any_run(tmp_path):
    done = sweep(tmp_path / 'x', '--vary', 'modulus=2.0', '--jobs', '1')
    assert done.returncode == 2 and "unknown parameter 'modulus'" in done.stderr
    done = sweep(tmp_path / 'y', '--vary', 'thickness_scale=-1', '--jobs', '1')
    assert done.returncode == 2 and 'thickness_scale' in done.stderr
    assert not (tmp_path / 'y' / 'nominal').exists()


def test_the_largest_runs_are_given_out_first():
    """Longest processing time first: a non-progressive run (one cycle) and a coarse grid go last."""
    from knee_wear_core.studies.cluster import expected_work
    base = {'mode': 'progressive', 'steps': 10, 'grid_per_compartment': 50}
    work = {name: expected_work({**base, **change}) for name, change in
            {'nominal': {}, 'non-progressive': {'mode': 'non-progressive'}, 'grid 25': {'grid_per_compartment': 25},
             'steps 20': {'steps': 20}}.items()}
    assert sorted(work, key=work.get, reverse=True) == ['steps 20', 'nominal', 'grid 25', 'non-progressive']
