"""Run a sweep — a list of :class:`Task` — on Dask (or serially), appending each row as it arrives.

``run_sweep(tasks, "report/compleib.jsonl")`` reads the results file, skips every task whose key is
already there, runs the rest on a local cluster (one worker process per core; ``workers=N``), on an
existing cluster (``scheduler="tcp://host:8786"``, unchanged) or serially in one sandboxed process
(``workers=0``), and appends each record the moment it comes back.  Killing the sweep at any point
(Ctrl-C stops it after closing the file and the cluster) loses at most the tasks that were running;
running it again resumes.  Tables are built from the returned :class:`Sweep`, which holds what the
file holds for these tasks — a partial sweep gives a partial table.

What is reused: ``done`` and ``failed`` records, and ``timeout`` records whose limit was at least the
current one (a longer limit re-runs them); ``rerun=("failed", "timeout")`` runs those again anyway.
The key does not contain the code version (each record stores it): after changing the code, start
a fresh results file.
"""

from __future__ import annotations

import dataclasses
import subprocess
import time
import uuid
from collections import Counter
from contextlib import nullcontext
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Callable, Iterable

from distributed import as_completed, get_worker

from .cluster import client_slots, open_client
from .progress import Progress, format_seconds
from .record import FAILED, OUTCOMES, TIMEOUT, Record
from .results import ResultsWriter
from .sandbox import run_in_sandbox
from .task import Task

__all__ = ["Sweep", "run_sweep", "code_version", "reusable"]


def code_version() -> str:
    """``cvxrobust <version>`` plus the git commit of the source tree when there is one (``+dirty``
    with uncommitted changes): the provenance stamped on every record."""
    try:
        ver = metadata.version("cvxrobust")
    except metadata.PackageNotFoundError:
        ver = "source"
    root = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        head = dirty = ""
    return f"cvxrobust {ver}" + (f" {head}{'+dirty' if dirty else ''}" if head else "")


def reusable(rec: Record | None, limit: float | None, rerun: Iterable[str] = ()) -> bool:
    """Whether a record found in the results file stands for its task in a sweep with this ``limit``."""
    if rec is None or rec.outcome in tuple(rerun):
        return False
    if rec.outcome == TIMEOUT:
        return limit is not None and rec.limit is not None and rec.limit >= limit
    return True


@dataclass(frozen=True)
class Sweep:
    """A sweep's tasks and the records the results file holds for them.

    ``records``: key → :class:`Record` (every task has one after a completed run; a table built from
    the file of an interrupted run has gaps); ``ran``/``reused``: records made now / taken from the
    file; ``dropped``: corrupt or truncated lines found in the file (their tasks were re-run);
    ``seconds``: wall time of this call (cluster start-up included); ``where``: ``"serial"``,
    ``"local cluster, N worker thread(s)"`` or the scheduler address.
    """

    label: str
    tasks: tuple[Task, ...]
    records: dict
    path: Path
    ran: int
    reused: int
    dropped: tuple = ()
    seconds: float = 0.0
    where: str = ""

    def record(self, task: Task) -> Record | None:
        return self.records.get(task.key)

    def row(self, task: Task) -> dict | None:
        """The row of ``task`` if it is done, else ``None``."""
        rec = self.records.get(task.key)
        return rec.row if rec is not None and rec.ok else None

    def counts(self) -> Counter:
        c = Counter(self.records[t.key].outcome for t in self.tasks if t.key in self.records)
        missing = sum(t.key not in self.records for t in self.tasks)
        if missing:
            c["not run"] = missing
        return c

    def summary(self) -> str:
        """One sentence for a report: counts, reuse, where and how long."""
        c = self.counts()
        parts = [f"{c[o]} {o}" for o in OUTCOMES + ("not run",) if c[o]]
        text = (f"{len(self.tasks)} tasks ({', '.join(parts)}); {self.ran} run now ({self.where}, "
                f"{format_seconds(self.seconds)}), {self.reused} reused from `{self.path.name}`")
        if self.dropped:
            text += f"; {len(self.dropped)} corrupt or truncated line(s) dropped and re-run"
        return text + "."


def _dask_run(task: Task, limit: float | None) -> Record:
    """What a Dask worker executes: the task in the worker thread's sandbox."""
    try:
        name = get_worker().address
    except ValueError:
        name = None
    return run_in_sandbox(task, limit, name)


def _unique(tasks: Iterable[Task]) -> tuple[Task, ...]:
    seen, out = set(), []
    for t in tasks:
        if not isinstance(t, Task):
            raise TypeError(f"a sweep is a list of Task, got {type(t).__name__}")
        if t.key not in seen:
            seen.add(t.key)
            out.append(t)
    return tuple(out)


def run_sweep(tasks: Iterable[Task], path, *, label: str | None = None, workers: int | None = None,
              scheduler: str | None = None, client=None, limit: float | None = 600.0,
              rerun: Iterable[str] = (), progress: Progress | bool | None = None,
              log: Callable[[str], None] | None = None) -> Sweep:
    """Run ``tasks`` (duplicates by key run once), resuming from the results file ``path``.

    Parameters
    ----------
    tasks : iterable of Task
        Submitted in this order (put the longest first for the shortest sweep).
    path : path-like
        JSON-lines results file (created if missing); see :mod:`cases.sweep.results`.
    workers : int, optional
        Local cluster size (default: the number of cores); ``0`` runs serially in one sandboxed
        child process without Dask (the reference for speed-ups and for equality checks).
    scheduler : str, optional
        Address of an existing Dask scheduler; the sweep runs there unchanged.
    client : distributed.Client, optional
        Use this client (and its cluster) instead of starting one.
    limit : float or None
        Time limit per task in seconds (a task over it becomes a ``timeout`` record).
    rerun : iterable of str
        Outcomes to run again even if recorded (``"failed"``, ``"timeout"``).
    progress : Progress, bool or None
        A progress display, ``False`` for none, ``None`` for the default (live on a terminal).
    log : callable, optional
        Receives one summary line at the end.

    Returns
    -------
    Sweep
    """
    t_start = time.perf_counter()
    tasks = _unique(tasks)
    label = label or Path(path).stem
    rerun = tuple(rerun)
    bad = [o for o in rerun if o not in OUTCOMES]
    if bad:
        raise ValueError(f"rerun takes outcomes {OUTCOMES}, got {bad}")
    if workers is not None and workers < 0:
        raise ValueError(f"workers must be >= 0, got {workers}")
    if workers == 0 and (scheduler is not None or client is not None):
        raise ValueError("workers=0 runs serially; it cannot be combined with a scheduler or client")
    version = code_version()
    with ResultsWriter(path) as out:
        found = out.loaded.records
        todo = [t for t in tasks if not reusable(found.get(t.key), limit, rerun)]
        reused = len(tasks) - len(todo)
        records = {t.key: found[t.key] for t in tasks if t.key in found}
        ran = 0

        def keep(rec: Record) -> None:
            nonlocal ran
            rec = dataclasses.replace(rec, version=version)
            out.append(rec)
            records[rec.key] = rec
            ran += 1
            if bar:
                bar.update(rec.outcome)

        def make_bar(slots: int):
            if progress is False:
                return None
            if isinstance(progress, Progress):
                return progress
            return Progress(label, len(tasks), reused, slots)

        if workers == 0:
            where = "serial"
            bar = make_bar(1)
            if bar and todo:
                bar.start()
            for t in todo:
                keep(run_in_sandbox(t, limit))
        elif todo:
            with nullcontext(client) if client is not None else open_client(workers, scheduler) as cl:
                slots = client_slots(cl)
                where = (f"scheduler {scheduler}" if scheduler else
                         f"{'Dask cluster' if client is not None else 'local cluster'}, {slots} worker thread(s)")
                bar = make_bar(slots)
                if bar:
                    bar.start()
                # all tasks in one submission and under one key prefix: Dask then sees one large group
                # of independent ("root-ish") tasks, queues them on the scheduler and hands a worker
                # the next one only when a thread is free.  Submitted one by one, or each under a
                # prefix of its own, they would be spread over the workers at once, and a long task
                # would hold back the tasks placed behind it while the other workers idle.
                keys = [f"cvxrobust-sweep-{t.key}-{uuid.uuid4().hex[:8]}" for t in todo]
                futures = dict(zip(cl.map(_dask_run, todo, [limit] * len(todo), key=keys, pure=False), todo))
                try:
                    for fut in as_completed(futures):
                        t = futures[fut]
                        try:
                            rec = fut.result()
                        except Exception as exc:  # the worker died twice (KilledWorker) or the task could not be sent
                            rec = Record(key=t.key, task=t.describe(), outcome=FAILED, attempts=2,
                                         reason=f"{type(exc).__name__}: {exc}", limit=limit)
                        keep(rec)
                except KeyboardInterrupt:
                    # what finished is on disk; the next run resumes from it
                    cl.cancel(list(futures))
                    raise
        else:
            where, bar = "nothing to run", None
        if bar and todo:
            bar.close()
    sweep = Sweep(label, tasks, records, Path(path), ran=ran, reused=reused, dropped=out.loaded.bad_lines,
                  seconds=time.perf_counter() - t_start, where=where)
    if log is not None:
        log(f"sweep {label}: {sweep.summary()}")
    return sweep

