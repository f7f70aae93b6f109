"""A sweep's runs on dask.distributed: a LocalCluster of J single-threaded worker processes on
loopback, or the scheduler of a cluster that already runs.

A worker that dies has its run rescheduled on another by the scheduler (and dask retries a run
that raised: `retries`); a run refused for bad input is reported with its message and the rest
go on. Each result is stored by this process as it arrives (store.store), so a sweep stopped at
any point keeps every run finished so far and a restart redoes none of them."""
import uuid
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import InputError
from . import store
from .execute import simulate_run
from .plan import Run

RETRIES = 2
LOOPBACK = '127.0.0.1'


@dataclass
class SweepOutcome:
    stored: list = field(default_factory=list)     # run names stored by this call
    skipped: list = field(default_factory=list)    # finished before it started
    failed: dict = field(default_factory=dict)     # run name -> error message
    workers: dict = field(default_factory=dict)    # run name -> worker that made it


@contextmanager
def dask_client(jobs: int, scheduler: str | None = None):
    """A Client on the scheduler at `scheduler`, or on a loopback LocalCluster of `jobs` processes."""
    from distributed import Client, LocalCluster
    if scheduler:
        try:
            client = Client(scheduler, timeout='20s')
        except OSError as error:
            raise InputError(f'--scheduler {scheduler}: cannot connect ({error})') from None
        with client:
            yield client
        return
    with LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, host=LOOPBACK,
                      dashboard_address=None, worker_dashboard_address=None, scheduler_port=0) as cluster, \
            Client(cluster) as client:
        yield client


def expected_work(settings: dict) -> float:
    """A run's work, roughly: the cycles it solves (one non-progressive, S progressive) times its
    elements (grid^2). The largest go first, so the runs left at the end are the short ones and no
    worker waits long for the last (longest processing time first)."""
    steps = 1 if settings.get('mode') == 'non-progressive' else int(settings.get('steps', 1))
    return float(steps) * float(settings.get('grid_per_compartment', 50)) ** 2


def run_sweep(runs: list[Run], bag_path: str, base: dict, out: Path, client, progress=None,
              report=print) -> SweepOutcome:
    """Submit every unfinished run, store each as it completes; progress(done, total) after each."""
    from distributed import as_completed
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    store.clear_partials(out)
    outcome = SweepOutcome(skipped=[r.name for r in runs if store.finished(out, r.name)])
    todo = sorted((r for r in runs if r.name not in outcome.skipped),
                  key=lambda r: -expected_work({**base, **dict(r.changes)}))
    token = uuid.uuid4().hex[:8]
    futures = {client.submit(simulate_run, str(bag_path), {**base, **dict(run.changes)}, retries=RETRIES,
                             pure=False, key=f'knee-sim-run-{run.name}-{token}',
                             priority=expected_work({**base, **dict(run.changes)})): run for run in todo}
    done = len(outcome.skipped)
    if progress:
        progress(done, len(runs))
    try:
        for future in as_completed(futures):
            run = futures.pop(future)
            _take(run, future, out, outcome, report)
            done += 1
            if progress:
                progress(done, len(runs))
    finally:
        for future in futures:
            future.cancel()
    return outcome


def _take(run: Run, future, out: Path, outcome: SweepOutcome, report) -> None:
    try:
        result = future.result()
    except Exception as error:  # noqa: BLE001 (the run's failure is reported; the sweep goes on)
        result = {'error': f'{type(error).__name__}: {error}'}
    if 'error' in result:
        outcome.failed[run.name] = result['error']
        report(f'run {run.name} failed: {result["error"]}')
        return
    if store.store(out, run.name, result['files'], result['worker']):
        outcome.stored.append(run.name)
        outcome.workers[run.name] = result['worker']
