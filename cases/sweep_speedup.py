"""sweep-speedup: wall time of the compare-solvers and quick compleib sweeps, serial vs 2 Dask workers.

Each sweep runs twice in this process, side by side: serially (``workers=0``: one sandboxed child
process, no Dask) and on a 2-worker local cluster, each into a new results file so nothing is
reused.  The 2-worker time includes starting and stopping the cluster.  Rows of the two runs are
compared (γ equal to rounding), so the speed-up is for the same answers.  Runs only when named
(``python -m cases sweep-speedup``); ``--workers N`` sets the parallel run's size.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import numpy as np

from ._report import CaseContext, Section, md_table
from .sweep import run_sweep

NAME = "sweep-speedup"


def _sweeps(ctx: CaseContext):
    from . import compare_solvers, compleib

    quick = CaseContext(out=ctx.out, full=False, seed=ctx.seed)
    yield ("compare-solvers H∞/H2 cells (quick)", compare_solvers.sweep_tasks(*compare_solvers.synthesis_tasks(quick)),
           compare_solvers.LIMIT)
    yield ("compleib (quick)", compleib.plant_tasks(compleib.case_plants(False), compleib.columns(False)),
           compleib.LIMIT[False])


def _max_rel_diff(a, b) -> float:
    worst = 0.0
    for ra, rb in zip(a, b):
        if ra is None or rb is None:
            return np.nan
        ga, gb = ra.get("gamma"), rb.get("gamma")
        if ga is None or gb is None or not (np.isfinite(ga) and np.isfinite(gb)):
            if not (ga == gb or (ga is not None and gb is not None and np.isnan(ga) and np.isnan(gb))):
                return np.inf
            continue
        worst = max(worst, abs(ga - gb) / max(abs(gb), 1e-300))
    return worst


def run(ctx: CaseContext) -> Section:
    workers = ctx.workers if ctx.workers else 2
    rows = []
    with tempfile.TemporaryDirectory(prefix="sweep-speedup-") as tmp:
        for label, tasks, limit in _sweeps(ctx):
            times, results, load = {}, {}, []
            for mode, n in (("serial", 0), (f"{workers} workers", workers)):
                ctx.log(f"{label}: {len(tasks)} tasks, {mode}")
                load.append(os.getloadavg()[0])
                t0 = time.perf_counter()
                sw = run_sweep(tasks, Path(tmp) / f"{label[:12]}-{n}.jsonl", workers=n, limit=limit,
                               progress=False, label=f"{label} / {mode}")
                times[mode] = time.perf_counter() - t0
                results[mode] = sw
            load.append(os.getloadavg()[0])
            serial, par = results["serial"], results[f"{workers} workers"]
            cpu = sum(r.seconds for r in serial.records.values())
            rows.append([label, len(tasks), times["serial"], times[f"{workers} workers"],
                         times["serial"] / times[f"{workers} workers"], cpu,
                         _max_rel_diff([serial.row(t) for t in tasks], [par.row(t) for t in tasks]),
                         f"{dict(serial.counts())} / {dict(par.counts())}",
                         " → ".join(f"{x:.1f}" for x in load)])
    table = md_table(["sweep", "tasks", "serial s", f"{workers} workers s", "speed-up", "Σ task s (serial)",
                      "max rel. Δγ", "outcomes serial / parallel", "load average (1 min)"], rows, digits=4)
    md = (__doc__.split("\n\n", 1)[1].strip() + "\n\n" + table +
          "\n\nΣ task s is the sum of the tasks' own wall times in the serial run; the ideal 2-worker time "
          "is about half of it plus the cluster's start-up, and no less than the longest task. The machine's "
          "1-minute load average before, between and after the two runs says how much else was running "
          "(on a shared machine the ratio is only as good as that).")
    return Section("Sweep speed-up: serial vs Dask workers", md)
