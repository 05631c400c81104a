"""Benchmark sweeps: many tasks (plant × problem × method × solver × settings) on Dask, resumable.

* :class:`Task` — one cell, hashed by its inputs (:mod:`.task`);
* :func:`run_sweep` — run a list of tasks on a local or existing Dask cluster, or serially, appending
  each :class:`Record` to a JSON-lines results file as it arrives and resuming from it (:mod:`.runner`);
* :func:`case_sweep` — a case's sweep into its results file in the report folder (:mod:`.case`);
* :class:`Sandbox` — the killable child process that enforces each task's time limit (:mod:`.sandbox`);
* :func:`read_results` — the records of a results file, corrupt lines detected (:mod:`.results`);
* :func:`open_client` — a Dask client on a local cluster or an existing scheduler (:mod:`.cluster`);
* :class:`Progress` — the status line for people (:mod:`.progress`);
* :func:`monte_carlo_tasks`, :func:`monte_carlo_summary` — sampling a model set against its
  worst-case bound as a sweep (:mod:`.montecarlo`; the members themselves: :mod:`.members`).

Names are loaded on first use, so the sandbox's child process (which imports this package) does not
pay for importing Dask.
"""

from __future__ import annotations

import importlib

_NAMES = {
    "Task": "task", "digest": "task", "jsonable": "task",
    "Record": "record", "DONE": "record", "TIMEOUT": "record", "FAILED": "record", "OUTCOMES": "record",
    "ResultsFile": "results", "ResultsWriter": "results", "read_results": "results",
    "Sandbox": "sandbox", "run_in_sandbox": "sandbox", "close_sandboxes": "sandbox",
    "BLAS_THREAD_VARIABLES": "sandbox",
    "open_client": "cluster", "default_workers": "cluster", "check_scheduler": "cluster",
    "SchedulerUnreachable": "cluster",
    "Progress": "progress",
    "Sweep": "runner", "run_sweep": "runner", "code_version": "runner", "case_sweep": "case",
    "MonteCarloBound": "montecarlo", "monte_carlo_tasks": "montecarlo", "monte_carlo_summary": "montecarlo",
    "sample_members": "members", "monte_carlo_row": "members",
}

__all__ = sorted(_NAMES)


def __getattr__(name: str):
    if name in _NAMES:
        value = getattr(importlib.import_module(f".{_NAMES[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
