"""Where a sweep runs: a Dask ``LocalCluster`` of worker processes here, or an existing Dask cluster.

The local cluster has ``workers`` processes with one thread each (a task is a single solver run;
two threads in one process would fight over the GIL and the BLAS), a scheduler that retries a task
once when its worker process dies (``allowed-failures = 1``; Dask's default is 3) and that hands a
worker a task only when a thread is free (``worker-saturation = 1``), so a long task never sits
queued behind another on a busy worker while a second worker idles.  An existing cluster
(``scheduler="tcp://host:port"``) is used as it is configured; its workers need this package
installed.
"""

from __future__ import annotations

import logging
import os
from contextlib import contextmanager
from typing import Iterator

import dask
from distributed import Client, LocalCluster

__all__ = ["open_client", "default_workers", "client_slots"]


def default_workers() -> int:
    """Number of cores this process may use (``os.sched_getaffinity`` where available)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def client_slots(client: Client) -> int:
    """Tasks the cluster runs at once (its worker threads)."""
    return max(1, sum(client.nthreads().values()))


@contextmanager
def open_client(workers: int | None = None, scheduler: str | None = None) -> Iterator[Client]:
    """A Dask client on a new local cluster of ``workers`` processes (default: :func:`default_workers`),
    or on the cluster whose scheduler is at ``scheduler``; closed (and the local cluster shut down,
    which ends its worker processes) on exit."""
    if scheduler is not None:
        if not isinstance(scheduler, str) or "://" not in scheduler:
            raise ValueError(f"scheduler must be an address like 'tcp://host:8786', got {scheduler!r}")
        client = Client(scheduler, timeout="30s")
        try:
            yield client
        finally:
            client.close()
        return
    n = default_workers() if workers is None else int(workers)
    if n < 1:
        raise ValueError(f"a local cluster needs at least one worker, got workers={workers!r}")
    with dask.config.set({"distributed.scheduler.allowed-failures": 1,
                          "distributed.scheduler.worker-saturation": 1.0}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
    try:
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()
