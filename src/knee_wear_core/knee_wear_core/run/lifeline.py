"""A child process ends when its parent does, however the parent ends (SIGKILL included).

A parent killed outright runs no clean-up, and a contact worker or painter waiting on its pipe
or queue would wait for ever: on Linux the kernel sends the child SIGKILL when the thread that
started it ends (prctl PR_SET_PDEATHSIG), and everywhere a thread of the child looks every
CHECK_S whether its parent is still the one that started it (a dead parent's children are
re-parented).
"""
import multiprocessing
import os
import threading
import time

CHECK_S = 0.25
PR_SET_PDEATHSIG = 1


def bind_to_parent(parent_pid: int, deathsig: bool = True) -> None:
    """In the child, first thing. deathsig: only when the starting thread lives as long as the
    parent (the main one): the kernel's signal follows the thread, not the process."""
    import signal
    signal.pthread_sigmask(signal.SIG_UNBLOCK, (signal.SIGINT, signal.SIGTERM, signal.SIGHUP))  # as the parent left them
    if deathsig:
        _set_pdeathsig()
    if os.getppid() != parent_pid:   # the parent died before this call
        os._exit(1)
    threading.Thread(target=_watch, args=(parent_pid,), name='lifeline', daemon=True).start()


def _set_pdeathsig() -> None:
    import signal
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):   # not Linux: the watching thread alone
        pass


def _watch(parent_pid: int) -> None:
    while os.getppid() == parent_pid:
        time.sleep(CHECK_S)
    os._exit(1)


def started_here() -> dict:
    """The arguments of bind_to_parent for a child started from the calling thread."""
    return {'parent_pid': os.getpid(), 'deathsig': threading.current_thread() is threading.main_thread()}


def start_method() -> str:
    """'fork' in a single-threaded process on Linux, else 'spawn' (run.parallel's docstring says why)."""
    try:
        alone = len(os.listdir('/proc/self/task')) == 1
    except FileNotFoundError:   # not Linux
        return 'spawn'
    return 'fork' if alone and 'fork' in multiprocessing.get_all_start_methods() else 'spawn'
