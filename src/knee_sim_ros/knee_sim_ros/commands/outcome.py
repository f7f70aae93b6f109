"""How knee-sim run and simulate end: stop requests (signals), the outcome, and resuming.

SIGINT, SIGTERM and SIGHUP are requests to stop: the command keeps what is finished (the
recording finalised, the wear state of the last step, summary.json marked "complete": false),
says so in one line with the command that continues, and exits 128 + the signal's number.
A run that stops for any other reason (a worker lost for good, a graph that made no progress, a
layer worn through: the steps before it are the result, and resuming would meet it again)
exits 1 the same way. Only a run with every step done exits 0 with "complete": true.
"""
import json
import shlex
import signal
import sys
from pathlib import Path

from knee_wear_core.errors import InputError

from knee_wear_core.run.parallel import WorkerLost

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
LOST = (WorkerLost,)   # the faults a run stops on, keeping what is done
FAILED = 1
SETTINGS = 'run.json'   # in the output folder: what --resume needs to run the same study again
RESUMABLE = ('bag', 'params', 'mode', 'steps', 'cycles', 'set')


class Interrupted(BaseException):
    """Raised by StopRequests where raising is safe; not an Exception, so no handler eats it."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class StopRequests:
    """with StopRequests(listening) as stops: ... the stop signals recorded in stops.signum. While
    stops.raising (the default) the first one also raises Interrupted; a loop that must end at a
    step of its own (an executor's) clears raising and looks at stops.signum.

    Not listening, the signals are blocked until listen(): the threads started meanwhile (DDS's
    above all) inherit the block, so the kernel hands every stop signal to the main thread. One
    that lands in a DDS thread breaks the wait it is in (EINTR), and a sample it was taking
    waits for the writer's next heartbeat, seconds later."""

    def __init__(self, listening: bool = True):
        self.signum, self.raising, self._before = None, True, {}
        self._listening = listening

    def __enter__(self) -> 'StopRequests':
        for number in STOP_SIGNALS:
            self._before[number] = signal.signal(number, self._handle)
        if not self._listening:
            signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
        return self

    def listen(self) -> None:
        """Take the stop signals in this (the main) thread from now on (one that came meanwhile too)."""
        self._listening = True
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)

    def __exit__(self, *exc) -> None:
        for number, handler in self._before.items():
            signal.signal(number, handler)
        self.listen()

    def _handle(self, signum, frame) -> None:
        first = self.signum is None
        self.signum = self.signum or signum
        if first and self.raising:
            raise Interrupted(signum)

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name


def exit_code(signum: int | None, complete: bool) -> int:
    if signum is not None:
        return 128 + int(signum)
    return 0 if complete else FAILED


def report(command: str, out: Path, summary: dict, why: str | None, signum: int | None, kept: list,
           resumable: bool = True) -> int:
    """The line that says how the run ended (stderr, unless complete), and the exit code.
    resumable: False where a resumed run would stop at the same step again (a step refused)."""
    complete = summary['complete']
    if complete and signum is None:
        return 0
    done = f'step {summary["steps_done"]} of {summary["steps"]}'
    cause = f'interrupted by {signal.Signals(signum).name}' if signum is not None else f'stopped ({why})'
    if complete:
        print(f'knee-sim {command}: {cause} after its last step; every output was written', file=sys.stderr)
    else:
        then = f'continue with: knee-sim {command} --resume {shlex.quote(str(out))}' if resumable else \
            'a resumed run would stop at this step again'
        print(f'knee-sim {command}: {cause} after {done}; kept {", ".join(str(p) for p in kept)} '
              f'("complete": false); {then}', file=sys.stderr)
    return exit_code(signum, complete)


def interrupted_early(command: str, error: Interrupted) -> int:
    print(f'knee-sim {command}: interrupted by {error} before the first step was done', file=sys.stderr)
    return 128 + error.signum


def mark(summary: dict, why: str | None) -> dict:
    if why is not None:   # stopped for a cause, even after its last step (foreign samples): not a result
        summary['complete'] = False
    if not summary['complete']:
        summary['stopped'] = why
    return summary


def keep(out: Path, summary: dict, recording: Path | None = None) -> list:
    """summary.json of a run that did not finish ("complete": false), beside what it keeps;
    no worn meshes or pictures: only a finished run's would look like results."""
    from knee_wear_core.run import checkpoint
    from knee_wear_core.run.report import write_json
    write_json(out / 'summary.json', summary)
    state = checkpoint.state_path(out)
    return [p for p in (recording, state) if p is not None and p.is_file()] + [out / 'summary.json']


# ---------------------------------------------------------------- resuming

def begin(job, args):
    """The wear state a run starts from: None for a fresh run (its folder's last state and
    summary removed, its settings saved for --resume), the saved one for a resumed run."""
    import shutil

    from knee_wear_core.run import checkpoint
    path = checkpoint.state_path(job.out)
    (job.out / 'summary.json').unlink(missing_ok=True)
    if getattr(args, 'resume', None):
        return checkpoint.load(path)   # its settings are the run's own (run.json): its surfaces too
    shutil.rmtree(path.parent, ignore_errors=True)
    save_settings(job.out, args)
    return None

def save_settings(out: Path, args) -> None:
    """The study's settings, with the bag and parameter file as absolute paths."""
    settings = {name: getattr(args, name) for name in RESUMABLE}
    for name in ('bag', 'params'):
        if settings[name]:
            settings[name] = str(Path(settings[name]).resolve())
    (out / SETTINGS).write_text(json.dumps(settings, indent=2) + '\n')


def resumed(args):
    """args with --resume DIR: the settings of the run in DIR, its output folder DIR."""
    if not getattr(args, 'resume', None):
        return args
    folder = Path(args.resume)
    given = [name for name in RESUMABLE if getattr(args, name) not in (None, [])]
    if given:
        raise InputError(f'--resume {folder}: the run\'s own settings are in {folder / SETTINGS}; '
                         f'do not give --{given[0]} too')
    path = folder / SETTINGS
    try:
        settings = json.loads(path.read_text())
    except (OSError, ValueError) as error:
        raise InputError(f'--resume {folder}: no run to resume there ({path}: {error})') from None
    missing = [name for name in RESUMABLE if name not in settings]
    if missing:
        raise InputError(f'--resume {folder}: {path} has no {missing[0]!r}')
    for name in RESUMABLE:
        setattr(args, name, settings[name])
    args.out = str(folder)
    return args


def configure(parser) -> None:
    parser.add_argument('--resume', metavar='DIR', help='continue the stopped run in DIR (its settings, its wear '
                        'state) to the summary the uninterrupted run gives')
