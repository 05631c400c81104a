"""cases: the studies end to end.  ``python -m cases`` runs them and writes a report.

Each case is a module with ``NAME`` and ``run(ctx: CaseContext) -> Section``; the registry below
maps the command-line name to the module so that ``--list`` does not import every case.  Cases in
``ON_REQUEST`` run only when named (they measure the machinery rather than add to the report).
"""

from ._report import CaseContext, Section, fmt, md_table

CASES: dict[str, str] = {
    "compare-solvers": "cases.compare_solvers",
    "distillation-mu": "cases.distillation_mu",
    "acc-benchmark": "cases.acc_benchmark",
    "flexible-joint": "cases.flexible_joint",
    "dead-time": "cases.dead_time",
    "youla-l1": "cases.youla_l1",
    "wafer-stage": "cases.wafer_stage",
    "compleib": "cases.compleib",
    "robust-sampling": "cases.robust_sampling",
    "sweep-speedup": "cases.sweep_speedup",
}

ON_REQUEST = frozenset({"sweep-speedup"})

__all__ = ["CASES", "ON_REQUEST", "CaseContext", "Section", "fmt", "md_table"]
