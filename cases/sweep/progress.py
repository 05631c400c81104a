"""Progress of a running sweep for a person: one status line, redrawn in place on a terminal.

``[compleib] 31/44 · 29 done · 1 failed · 1 timeout · 2 running · 3 reused · 2m05s · ETA 0m50s``

The ETA extrapolates this run's throughput (finished tasks per second of wall time, with all
slots working) over the tasks still to run, so it improves as the sweep goes.  Off a terminal, or with ``CI``
set, only a start line and a closing summary are printed.
"""

from __future__ import annotations

import os
import sys
import time
from collections import Counter

from .record import DONE, FAILED, TIMEOUT

__all__ = ["Progress", "format_seconds"]


def format_seconds(s: float) -> str:
    """``1h02m``, ``3m05s`` or ``12.3s``."""
    if not s == s or s == float("inf"):
        return "?"
    if s >= 3600:
        return f"{int(s // 3600)}h{int(s % 3600 // 60):02d}m"
    if s >= 60:
        return f"{int(s // 60)}m{int(s % 60):02d}s"
    return f"{s:.1f}s"


class Progress:
    """Counts for one sweep.  ``total``: tasks in the sweep; ``reused``: found done in the results
    file; ``slots``: tasks that can run at once; ``live``: redraw a status line (default: the
    stream is a terminal and ``CI`` is not set)."""

    def __init__(self, label: str, total: int, reused: int, slots: int, stream=None, live: bool | None = None,
                 min_interval: float = 0.5):
        self.label, self.total, self.reused, self.slots = label, total, reused, max(1, slots)
        self.stream = stream if stream is not None else sys.stderr
        if live is None:
            live = bool(getattr(self.stream, "isatty", lambda: False)()) and not os.environ.get("CI")
        self.live = live
        self.counts: Counter = Counter()
        self.t0 = time.perf_counter()
        self._last = 0.0
        self._min_interval = min_interval
        self._width = 0

    @property
    def finished(self) -> int:
        return sum(self.counts.values())

    @property
    def remaining(self) -> int:
        return self.total - self.reused - self.finished

    @property
    def running(self) -> int:
        return min(self.remaining, self.slots)

    def eta(self) -> float:
        """Seconds still to go (``nan`` before the first task of this run has finished)."""
        if not self.finished:
            return float("nan")
        per_task = (time.perf_counter() - self.t0) / self.finished
        return per_task * self.remaining

    def line(self) -> str:
        c = self.counts
        parts = [f"[{self.label}] {self.reused + self.finished}/{self.total}", f"{c[DONE]} done"]
        if c[FAILED]:
            parts.append(f"{c[FAILED]} failed")
        if c[TIMEOUT]:
            parts.append(f"{c[TIMEOUT]} timeout")
        parts.append(f"{self.running} running")
        if self.reused:
            parts.append(f"{self.reused} reused")
        parts.append(format_seconds(time.perf_counter() - self.t0))
        if self.remaining:
            parts.append(f"ETA {format_seconds(self.eta())}")
        return " · ".join(parts)

    def _draw(self, force: bool = False) -> None:
        now = time.perf_counter()
        if not self.live or (not force and now - self._last < self._min_interval):
            return
        self._last = now
        text = self.line()
        self.stream.write("\r" + text.ljust(self._width))
        self.stream.flush()
        self._width = len(text)

    def start(self) -> None:
        if self.live:
            self._draw(force=True)
        else:
            print(f"[{self.label}] {self.total - self.reused} to run, {self.reused} reused from the results file, "
                  f"{self.slots} at a time", file=self.stream, flush=True)

    def update(self, outcome: str) -> None:
        self.counts[outcome] += 1
        self._draw(force=outcome != DONE)

    def close(self) -> None:
        if self.live:
            self._draw(force=True)
            self.stream.write("\n")
            self.stream.flush()
        else:
            print(self.line(), file=self.stream, flush=True)
