"""sweep-speedup: wall time of the compare-solvers and quick compleib sweeps, serial vs 2 Dask workers.

Each sweep runs twice in this process, side by side: serially (``workers=0``: one sandboxed child
process, no Dask) and on a 2-worker local cluster, each into a new results file (kept in
``<out>/sweep-speedup/`` for inspection) so nothing is reused.  The 2-worker time includes starting
and stopping the cluster, the serial time starting its child process (a new one for each sweep, as
each cluster's workers are new).  The rows of the two runs are compared (γ equal to rounding), so the
speed-up is for the same answers.  Runs only when named (``python -m cases sweep-speedup``);
``--workers N`` sets the parallel run's size.
"""

from __future__ import annotations

import os
import shutil
import time

import numpy as np

from ._report import CaseContext, Section, md_table
from .sweep import close_sandboxes, run_sweep

NAME = "sweep-speedup"


def _sweeps(ctx: CaseContext):
    from . import compare_solvers, compleib

    quick = CaseContext(out=ctx.out, full=False, seed=ctx.seed)
    yield ("compare-solvers H∞/H2 cells (quick)", compare_solvers.sweep_tasks(*compare_solvers.synthesis_tasks(quick)),
           compare_solvers.LIMIT)
    yield ("compleib (quick)", compleib.plant_tasks(compleib.case_plants(False), compleib.columns(False)),
           compleib.LIMIT[False])


def _gamma(row) -> float:
    return np.nan if row is None or row.get("gamma") is None else float(row["gamma"])


def _max_rel_diff(a, b) -> float:
    """Largest relative difference of the two runs' γ per task (∞ when only one run has a finite γ
    for some task, or the two differ in which non-finite value they report)."""
    worst = 0.0
    for ga, gb in ((_gamma(ra), _gamma(rb)) for ra, rb in zip(a, b)):
        if np.isfinite(ga) and np.isfinite(gb):
            worst = max(worst, abs(ga - gb) / max(abs(gb), 1e-300))
        elif not (ga == gb or (np.isnan(ga) and np.isnan(gb))):
            return np.inf
    return worst


def run(ctx: CaseContext) -> Section:
    workers = ctx.workers if ctx.workers else 2
    folder = ctx.out / "sweep-speedup"
    shutil.rmtree(folder, ignore_errors=True)
    rows = []
    for k, (label, tasks, limit) in enumerate(_sweeps(ctx)):
        runs, load = {}, []
        for n in (0, workers):
            ctx.log(f"{label}: {len(tasks)} tasks, {'serial' if n == 0 else f'{n} workers'}")
            load.append(os.getloadavg()[0])
            if n == 0:  # the serial run starts its child process as the workers do theirs
                close_sandboxes()
            t0 = time.perf_counter()
            sw = run_sweep(tasks, folder / f"sweep{k}-workers{n}.jsonl", workers=n, limit=ctx.task_limit or limit,
                           progress=False)
            runs[n] = (time.perf_counter() - t0, sw)
        load.append(os.getloadavg()[0])
        (t_s, serial), (t_p, par) = runs[0], runs[workers]
        rows.append([label, len(tasks), t_s, t_p, t_s / t_p,
                     sum(r.seconds for r in serial.records.values()), sum(r.seconds for r in par.records.values()),
                     max(r.seconds for r in serial.records.values()),
                     _max_rel_diff([serial.row(t) for t in tasks], [par.row(t) for t in tasks]),
                     f"{dict(serial.counts())} / {dict(par.counts())}", " → ".join(f"{x:.1f}" for x in load)])
    table = md_table(["sweep", "tasks", "serial s", f"{workers} workers s", "speed-up", "Σ task s serial",
                      f"Σ task s {workers} workers", "longest task s", "max rel. Δγ", "outcomes serial / parallel",
                      "load average (1 min)"], rows, digits=4)
    md = (__doc__.split("\n\n", 1)[1].strip() + "\n\n" + table +
          f"\n\nΣ task s: the tasks' own wall times added up; the ideal {workers}-worker time is about "
          f"Σ/{workers} plus the cluster's start-up and never less than the longest task. A larger Σ on the "
          "workers than serially means the tasks slowed each other (memory bandwidth, or other load on the "
          "machine). The 1-minute load average before, between and after the runs says how much else was "
          "running; on a shared machine the ratio is only as good as that.")
    return Section("Sweep speed-up: serial vs Dask workers", md)
