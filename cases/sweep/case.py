"""A case's sweep: the results file in the report folder, and the run settings from the command line."""

from __future__ import annotations

from .runner import Sweep, run_sweep

__all__ = ["case_sweep"]


def case_sweep(ctx, name: str, tasks, *, limit: float) -> Sweep:
    """Run ``tasks`` for a case into ``<report folder>/<name>.jsonl`` with the context's workers,
    scheduler, rerun list and time limit (``ctx.task_limit`` overrides the case's ``limit``, s).
    With ``ctx.fresh`` an existing results file is moved aside to ``<name>.jsonl.old`` first."""
    path = ctx.out / f"{name}.jsonl"
    if ctx.fresh and path.exists():
        path.replace(path.with_name(path.name + ".old"))
    return run_sweep(tasks, path, label=name, workers=ctx.workers, scheduler=ctx.scheduler,
                     limit=ctx.task_limit or limit, rerun=ctx.rerun, log=ctx.log)
