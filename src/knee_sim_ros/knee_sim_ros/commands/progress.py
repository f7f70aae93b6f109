"""A one-line progress bar on stderr for long runs."""
import sys
import time


class Progress:
    def __init__(self, label: str, total: int, stream=sys.stderr):
        self.label, self.total, self.stream = label, max(int(total), 1), stream
        self.start = time.perf_counter()
        self._shown = (None, 0.0)
        self.update(0, total)

    def update(self, done: int, total: int | None = None) -> None:
        """Redraw when the count changes, else at most once a second."""
        now = time.perf_counter()
        if done == self._shown[0] and now - self._shown[1] < 1.0:
            return
        self._shown = (done, now)
        total = max(int(total or self.total), 1)
        width = 30
        filled = int(width * min(done, total) / total)
        elapsed = time.perf_counter() - self.start
        self.stream.write(f'\r{self.label} [{"#" * filled}{"." * (width - filled)}] step {done}/{total} '
                          f'{elapsed:6.1f} s')
        self.stream.flush()

    def close(self) -> None:
        self.stream.write('\n')
        self.stream.flush()
