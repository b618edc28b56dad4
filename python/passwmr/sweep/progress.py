"""A progress line for long sweeps: robots done, robots/s and the time left.

On a terminal the line is redrawn in place; into a file or a pipe a line is printed at most every
`every` seconds (and at the end), so logs stay short. Robots finished by an earlier run count as
done but not towards the rate.
"""

from __future__ import annotations

import sys
import time


def _clock(seconds: float) -> str:
    seconds = round(seconds)
    hours, rest = divmod(seconds, 3600)
    return f"{hours}:{rest // 60:02d}:{rest % 60:02d}" if hours else f"{rest // 60}:{rest % 60:02d}"


class Progress:
    def __init__(self, total: int, done: int = 0, *, label: str = "", stream=None, every: float = 10.0):
        self.total, self.done, self.resumed = total, done, done
        self.label = label
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.every = every
        self.start = time.perf_counter()
        self._last_print = -float("inf")

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        ran = self.done - self.resumed
        rate = ran / elapsed if elapsed > 0 else 0.0
        left = self.total - self.done
        eta = _clock(left / rate) if rate > 0 else "--"
        width = 24
        filled = int(width * self.done / self.total) if self.total else width
        bar = "#" * filled + "-" * (width - filled)
        text = (
            f"{self.label} [{bar}] {self.done}/{self.total} robots {self.done / max(self.total, 1):4.0%}"
            f"  {rate:,.0f} robots/s  ETA {eta}"
        )
        if self.resumed:
            text += f"  ({self.resumed} from an earlier run)"
        return text.strip()

    def update(self, robots: int) -> None:
        self.done += robots
        now = time.perf_counter()
        if self.tty:
            self.stream.write("\r" + self.line() + "\x1b[K")
            self.stream.flush()
        elif now - self._last_print >= self.every or self.done >= self.total:
            self.stream.write(self.line() + "\n")
            self.stream.flush()
            self._last_print = now

    def close(self) -> None:
        elapsed = time.perf_counter() - self.start
        if self.tty:
            self.stream.write("\n")
        self.stream.write(f"{self.label} {self.done - self.resumed} robots in {_clock(elapsed)}\n".lstrip())
        self.stream.flush()
