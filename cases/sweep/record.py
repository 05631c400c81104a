"""What a sweep keeps of one task: its outcome, the row, and how it was obtained.

Outcomes (one word each):

``done``
    the row function returned a row;
``timeout``
    no row within the task's time limit; the process running it was killed;
``failed``
    the row function raised (not retried: it would raise again), or the process running the task
    died twice (retried once first); ``reason`` says which.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["DONE", "TIMEOUT", "FAILED", "OUTCOMES", "Record"]

DONE = "done"
TIMEOUT = "timeout"
FAILED = "failed"
OUTCOMES = (DONE, TIMEOUT, FAILED)


@dataclass(frozen=True)
class Record:
    """One line of a results file.

    ``key``: :attr:`Task.key`; ``task``: :meth:`Task.describe`; ``outcome``: one of
    :data:`OUTCOMES`; ``row``: the row (``None`` unless ``done``); ``reason``: why there is no row;
    ``seconds``: wall time of the attempt that produced the record (s); ``attempts``: processes used
    (2 after a retry); ``limit``: the time limit it ran under (s); ``worker``: where it ran;
    ``finished``: UTC time stamp (ISO 8601); ``version``: the code version that produced it.
    """

    key: str
    task: dict
    outcome: str
    row: dict | None = None
    reason: str | None = None
    seconds: float = 0.0
    attempts: int = 1
    limit: float | None = None
    worker: str = ""
    finished: str = ""
    version: str = ""

    def __post_init__(self):
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome must be one of {OUTCOMES}, got {self.outcome!r}")
        if (self.row is None) == (self.outcome == DONE):
            raise ValueError(f"a {self.outcome!r} record {'needs' if self.outcome == DONE else 'has no'} row")

    @property
    def ok(self) -> bool:
        return self.outcome == DONE

    def as_dict(self) -> dict[str, Any]:
        return {"key": self.key, "task": self.task, "outcome": self.outcome, "row": self.row,
                "reason": self.reason, "seconds": self.seconds, "attempts": self.attempts, "limit": self.limit,
                "worker": self.worker, "finished": self.finished, "version": self.version}

    @classmethod
    def from_dict(cls, d: dict) -> "Record":
        """Inverse of :meth:`as_dict`; raises ``KeyError``/``TypeError``/``ValueError`` on a malformed dict."""
        return cls(key=str(d["key"]), task=dict(d["task"]), outcome=d["outcome"], row=d["row"],
                   reason=d["reason"], seconds=float(d["seconds"]), attempts=int(d["attempts"]),
                   limit=None if d["limit"] is None else float(d["limit"]), worker=str(d["worker"]),
                   finished=str(d["finished"]), version=str(d["version"]))
