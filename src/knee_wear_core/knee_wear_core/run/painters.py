"""The painter processes of a ContactPool: pictures and worn geometry drawn off the main process.

A painter that dies (killed, out of memory) breaks its ProcessPoolExecutor, and every drawing
in it fails with BrokenProcessPool: the painters are started again, once per drawing, and the
drawings asked again (they are plain functions of their arguments, so the result is the same).
A second break of the same drawing is raised.
"""
import multiprocessing
import sys
import threading
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool


class Painters:
    def __init__(self, count: int, context, initializer):
        self.count, self._initializer = count, initializer
        self._lock = threading.Lock()
        self._executor = self._start(context)

    def _start(self, context) -> ProcessPoolExecutor:
        from .lifeline import started_here
        executor = ProcessPoolExecutor(self.count, mp_context=context, initializer=self._initializer,
                                       initargs=(started_here(),))
        for _ in range(self.count):
            executor.submit(int)  # start them now, to import while the run goes on
        return executor

    def submit(self, function, *args) -> 'Drawing':
        with self._lock:
            executor = self._executor
            try:
                return Drawing(self, executor, executor.submit(function, *args), function, args)
            except BrokenProcessPool:
                pass
        return Drawing(self, executor, None, function, args)

    def restart(self, broken: ProcessPoolExecutor) -> ProcessPoolExecutor:
        """New painters in place of the broken ones (if nobody has started them already)."""
        from .lifeline import start_method
        with self._lock:
            if self._executor is broken:
                print('a painter process ended unexpectedly: painters started again, their drawings asked again',
                      file=sys.stderr)
                broken.shutdown(wait=False, cancel_futures=True)
                self._executor = self._start(multiprocessing.get_context(start_method()))
            return self._executor

    def shutdown(self) -> None:
        with self._lock:
            self._executor.shutdown(wait=True, cancel_futures=True)


class Drawing:
    """A drawing's Future, asked again on fresh painters if its painters broke."""

    def __init__(self, painters, executor, future, function, args):
        self._painters, self._executor, self._future = painters, executor, future
        self._call = (function, args)

    def result(self):
        if self._future is not None:
            try:
                return self._future.result()
            except BrokenProcessPool:
                pass
        function, args = self._call
        executor = self._painters.restart(self._executor)
        return executor.submit(function, *args).result()
