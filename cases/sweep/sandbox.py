"""Run one task at a time in a child process that can be killed: the time limit and crash guard of a sweep.

A solver hung inside a C extension (an SDP solver stuck in its factorisation, a Fortran routine in
an endless loop) cannot be stopped from another thread of the same process: Python delivers no
exception to code that never returns to the interpreter, and a Dask worker's threads share that
fate.  So each Dask worker thread (or the serial runner) keeps one long-lived child process
(:mod:`cases.sweep.child`) and hands it one task at a time.  The parent waits on the answer pipe
with the task's time limit; when the limit passes, it kills the child (SIGKILL, which no C code can
ignore), records a ``timeout`` and starts a fresh child for the next task.  A child that dies on its
own (segmentation fault, out-of-memory kill, ``os._exit``) is replaced and the task retried once;
dying again makes it ``failed`` with both causes.  An exception raised by the row function is
``failed`` at once (it would only raise again).

The child lives across tasks, so the interpreter start and the imports (cvxpy, python-control: seconds)
are paid once per worker, not per task; the import of a task's row function happens before its
clock starts.
"""

from __future__ import annotations

import atexit
import os
import select
import signal
import socket
import subprocess
import sys
import threading
import time
from datetime import datetime, timezone

from .child import recv, send
from .record import DONE, FAILED, TIMEOUT, Record
from .task import Task

__all__ = ["Sandbox", "run_in_sandbox", "close_sandboxes", "IMPORT_LIMIT", "BLAS_THREAD_VARIABLES"]

# seconds allowed for starting the child and importing a row function's module (not part of the task's limit)
IMPORT_LIMIT = 300.0


class _Died(Exception):
    """The child process ended without answering."""


class _Timeout(Exception):
    """No answer within the limit."""


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _exit_reason(code: int | None) -> str:
    if code is None:
        return "process ended"
    if code < 0:
        try:
            return f"process killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"process killed by signal {-code}"
    return f"process exited with code {code}"


#: Environment variables that set the BLAS / OpenMP thread count of a task process.
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


class Sandbox:
    """A killable child process that runs :class:`Task` objects one at a time (see the module doc).

    ``name`` labels the records (default ``host:pid``).  Use as a context manager or call
    :meth:`close`; the child also exits by itself when this process ends.
    """

    def __init__(self, name: str | None = None):
        self.name = name or f"{socket.gethostname()}:{os.getpid()}"
        self._proc: subprocess.Popen | None = None
        self._w = self._r = None

    # ---------------------------------------------------------------- the child
    def _start(self) -> None:
        to_child_r, to_child_w = os.pipe()
        from_child_r, from_child_w = os.pipe()
        env = dict(os.environ)
        # the child must import what this process imports, even when it was run from a source tree
        path = [p for p in sys.path if p] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
        env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(path))
        # one BLAS thread per task unless the user set a count: the sweep already runs one task per
        # core, and a second BLAS thread per task then only competes for the same cores (measured on
        # 2 cores, two concurrent D-K/LMI tasks: 39 s with one thread each, 59 s with two)
        if not any(env.get(v) for v in BLAS_THREAD_VARIABLES):
            env.update({v: "1" for v in BLAS_THREAD_VARIABLES})
        # its own session: a task process is a scheduling unit of its own (with Linux's autogroup
        # scheduling, all processes of one session share one CPU share, so workers started from one
        # shell would together get no more CPU than a single process while other sessions are busy),
        # and a Ctrl-C in the terminal reaches only the parent, which decides what to stop
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "cases.sweep.child", str(to_child_r), str(from_child_w), str(os.getpid())],
            pass_fds=(to_child_r, from_child_w), stdin=subprocess.DEVNULL, env=env, close_fds=True,
            start_new_session=True)
        os.close(to_child_r)
        os.close(from_child_w)
        self._w = os.fdopen(to_child_w, "wb")
        self._r = os.fdopen(from_child_r, "rb")

    def kill(self) -> None:
        """Kill the child (if any) and forget it; the next task starts a fresh one."""
        proc, self._proc = self._proc, None
        for fh in (self._w, self._r):
            if fh is not None:
                try:
                    fh.close()
                except OSError:
                    pass
        self._w = self._r = None
        if proc is not None and proc.poll() is None:
            proc.kill()
        if proc is not None:
            proc.wait()

    close = kill

    def __enter__(self) -> "Sandbox":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _request(self, msg, limit: float | None):
        if self._proc is None:
            self._start()
        try:
            send(self._w, msg)
        except (BrokenPipeError, OSError) as exc:
            raise _Died(self._death()) from exc
        deadline = None if limit is None else time.monotonic() + limit
        while True:
            wait = None if deadline is None else max(0.0, deadline - time.monotonic())
            ready, _, _ = select.select([self._r], [], [], wait)
            if ready:
                break
            if deadline is not None and time.monotonic() >= deadline:
                raise _Timeout()
        try:
            return recv(self._r)
        except EOFError as exc:
            raise _Died(self._death()) from exc

    def _death(self) -> str:
        proc = self._proc
        code = proc.wait() if proc is not None else None
        self.kill()
        return _exit_reason(code)

    # ---------------------------------------------------------------- one task
    def run(self, task: Task, limit: float | None) -> Record:
        """The record of ``task`` run under ``limit`` seconds (``None``: no limit)."""
        if limit is not None and not limit > 0:
            raise ValueError(f"time limit must be positive or None, got {limit!r}")
        module = task.fn.partition(":")[0]
        deaths: list[str] = []
        base = dict(key=task.key, task=task.describe(), limit=limit, worker=self.name)
        while True:
            t0 = time.perf_counter()
            phase = "import"
            try:
                ready = self._request(("import", module), IMPORT_LIMIT)
                if ready[0] == "error":
                    return Record(outcome=FAILED, reason=f"importing {module}: {ready[1]}", attempts=len(deaths) + 1,
                                  seconds=time.perf_counter() - t0, finished=_now(), **base)
                t0, phase = time.perf_counter(), "run"
                reply = self._request(("run", task), limit)
            except _Timeout:
                self.kill()
                why = (f"no result within {limit:g} s; process killed" if phase == "run" else
                       f"starting the process and importing {module} took over {IMPORT_LIMIT:g} s; process killed")
                return Record(outcome=TIMEOUT, reason=why, seconds=time.perf_counter() - t0,
                              attempts=len(deaths) + 1, finished=_now(), **base)
            except _Died as exc:
                deaths.append(str(exc))
                if len(deaths) < 2:
                    continue
                return Record(outcome=FAILED, reason="process died twice: " + "; ".join(deaths),
                              seconds=time.perf_counter() - t0, attempts=len(deaths), finished=_now(), **base)
            attempts = len(deaths) + 1
            if reply[0] == "ok":
                return Record(outcome=DONE, row=reply[1], seconds=reply[2], attempts=attempts,
                              reason=("retried after: " + deaths[0]) if deaths else None, finished=_now(), **base)
            return Record(outcome=FAILED, reason=reply[1] + "\n" + reply[2].strip(), seconds=reply[3],
                          attempts=attempts, finished=_now(), **base)


_SANDBOXES: dict[int, Sandbox] = {}
_LOCK = threading.Lock()


def close_sandboxes() -> None:
    """End every sandbox of this process (their child processes exit); the next task in any thread
    starts a fresh one.  Runs at exit; call it to make a timed sweep pay for starting its task
    process, as a new worker does.

    Examples
    --------
    >>> from cases.sweep import close_sandboxes
    >>> close_sandboxes()          # nothing to end in a process that ran no task
    """
    with _LOCK:
        for sb in _SANDBOXES.values():
            sb.close()
        _SANDBOXES.clear()


atexit.register(close_sandboxes)


def run_in_sandbox(task: Task, limit: float | None, name: str | None = None) -> Record:
    """Run ``task`` in this thread's sandbox (created on first use and kept for the next task, one
    per thread, so a worker with several threads runs several tasks at once).  What a Dask worker
    executes, and the serial runner too."""
    tid = threading.get_ident()
    with _LOCK:
        sb = _SANDBOXES.get(tid)
        if sb is None:
            sb = _SANDBOXES[tid] = Sandbox(name)
    return sb.run(task, limit)
