"""robust-sampling: 10 000 random members of each model set against the skewed-μ worst-case bound.

A Monte-Carlo cross-check of :func:`uncertainty.worst_case_performance` run as a sweep
(:mod:`cases.sweep.montecarlo`): members are stable real-rational perturbations on the boundary of
the set, evaluated on the bound's frequency grid independently of the map the bound is computed
on.  A member above the certified per-frequency upper bound would be a counterexample; the best
member is a lower bound on the true worst case and should reach the μ lower bound.

Sets: the robust-control-relevant (dual-Youla) set of the unstable plant 1/(s − 1) around its
experiment controller, evaluated for another controller (so that M11 ≠ 0), and the dual-Youla set of
the S&P distillation column around the inverse-based controller (a 2×2 full block).
"""

from __future__ import annotations

import control
import numpy as np

from synthesis.reference import DISTILLATION_G0, distillation_inverse_controller
from uncertainty.performance import worst_case_performance
from uncertainty.sets import dual_youla_set, rcr_set

from ._report import CaseContext, Section, md_table, save_figure
from .sweep import case_sweep, monte_carlo_summary, monte_carlo_tasks

NAME = "robust-sampling"
LIMIT = 600.0


def _sets(ctx: CaseContext):
    """(label, model set, controller, weights, omega)."""
    nf = 200 if ctx.full else 60
    P = control.ss(control.tf([1.0], [1.0, -1.0]))
    C_exp = control.ss(control.tf([4.0, 2.0], [0.1, 1.0]))
    C = control.ss(control.tf([8.0, 3.0], [0.05, 1.0]))
    ms = rcr_set(P, C_exp, W=(np.array([[2.0]]), np.array([[0.5]])), V=(np.eye(1), np.array([[1.5]])), bound=0.8)
    yield "P_RCR of 1/(s−1), γ = 0.8, other controller", ms, C, None, np.logspace(-1.5, 2, nf)
    G = control.ss(np.diag([-1 / 75, -1 / 75]), np.eye(2) / 75, DISTILLATION_G0, np.zeros((2, 2)))
    K = distillation_inverse_controller()
    ms = dual_youla_set(G, K, bound=0.3)
    # the input channel weighted down so that the peak is not the controller's high-frequency gain
    W = (np.eye(2), 0.02 * np.eye(2))
    yield "dual-Youla set of the distillation column, γ = 0.3", ms, K, (W, (np.eye(2), np.eye(2))), np.logspace(-3, 2, nf)


def run(ctx: CaseContext) -> Section:
    samples = 10_000
    cases, tasks = [], []
    for k, (label, ms, C, weights, om) in enumerate(_sets(ctx)):
        ctx.log(f"worst-case bound: {label}")
        bound = worst_case_performance(ms, C, weights, omega=om, rng=ctx.seed)
        ts = monte_carlo_tasks(ms, C, om, weights=weights, samples=samples, batches=20, seed=ctx.seed + k,
                               label=label)
        cases.append((label, bound, ts))
        tasks += ts
    sweep = case_sweep(ctx, "robust_sampling", tasks, limit=LIMIT)

    import matplotlib.pyplot as plt

    rows = []
    fig, axes = plt.subplots(1, len(cases), figsize=(5 * len(cases), 3.6))
    for ax, (label, bound, ts) in zip(np.atleast_1d(axes), cases):
        got = [sweep.row(t) for t in ts]
        done = [r for r in got if r is not None]
        if not done:
            rows.append([label, 0, None, bound.J_wc_lower, bound.J_wc, None, None, None, "no batch finished"])
            continue
        mc = monte_carlo_summary(done, bound)
        rows.append([label, mc.samples, mc.sampled_peak, bound.J_wc_lower, bound.J_wc, mc.fraction_of_bound,
                     mc.violations, mc.max_excess, "holds" if mc.holds else "VIOLATED"])
        ax.loglog(bound.omega, bound.upper, label="skewed-μ upper bound")
        ax.loglog(bound.omega, bound.lower, "--", label="μ lower bound")
        ax.loglog(bound.omega, mc.sampled, ":", label=f"max over {mc.samples} members")
        ax.loglog(bound.omega, bound.nominal, lw=0.8, label="nominal")
        ax.set_xlabel("ω (rad/s)")
        ax.set_title(label, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig_name = "robust_sampling.png"
    save_figure(fig, ctx.figure_path(fig_name))
    table = md_table(["model set", "members", "best member", "J_wc lower", "J_wc upper", "best / upper",
                      "frequencies violated", "max (member / upper − 1)", "bound"], rows, digits=7)
    md = "\n\n".join([
        f"{samples} members per set in 20 batches (one sweep task each); bound and members on the same grid. "
        "Sweep: " + sweep.summary(),
        table,
    ])
    return Section("Monte-Carlo check of worst-case performance bounds", md, (fig_name,))
