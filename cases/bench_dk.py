"""Benchmark: D-K iteration on the S&P distillation problem — our ``musyn`` vs dkpy, side by side.

Same plant, grid (logspace(−3, 3, 61)), block structure, D-fit order (4) and number of iterations;
reports the peak μ each reaches (ours: upper bound re-checked on the 601-point check grid; both
also re-evaluated by our ``mu_bounds`` on that grid for a like-for-like figure) and the seconds.
dkpy runs only when ``import dkpy`` works (``pip install -e '.[peers]'``).
"""

from __future__ import annotations

import time

import numpy as np

from cases._report import CaseContext, Section, md_table
from synthesis.dk import check_grid, musyn
from synthesis.dk.options import AUTO_SEARCH
from synthesis.reference import distillation_plant
from synthesis.lti import freqresp, lft_lower
from synthesis.mu import mu_bounds

NAME = "bench-dk"


def _dkpy_run(P, nm, nc, omega, iters, order):
    """dkpy's fixed-order D-K iteration (dkpy 0.1.9 API: SLICOT K-step, LMI-bisection μ, SLICOT D-fit)."""
    import dkpy

    dk_iter = dkpy.DkIterFixedOrder(
        controller_synthesis=dkpy.HinfSynSlicot(),
        structured_singular_value=dkpy.SsvLmiBisection(solver_params=dict(solver="CLARABEL")),
        d_scale_fit=dkpy.DScaleFitSlicot(),
        n_iterations=iters,
        fit_order=order,
    )
    t0 = time.perf_counter()
    K, _N, mu, _iters, _info = dk_iter.synthesize(P, nm, nc, omega, [[1, 1], [1, 1], [2, 2]])
    return K, float(np.max(mu)), time.perf_counter() - t0


def run(ctx: CaseContext) -> Section:
    P, nm, nc, bs = distillation_plant()
    omega = np.logspace(-3, 3, 61)
    om_c = check_grid(omega, 10)
    iters, order = 3, 4

    def recheck(K):
        return float(mu_bounds(freqresp(lft_lower(P, K, nm, nc), om_c), bs, method="fast", lower=False).upper.max())

    rows = []
    t0 = time.perf_counter()
    r = musyn(P, bs, nm, nc, omega, max_iter=iters, max_order=order, search=0, log=ctx.log)
    t_ours = time.perf_counter() - t0
    rows.append(("cvxrobust musyn (hinfsyn Riccati K-step, fast μ, log-Chebyshev fit)", r.history[-1].mu, r.mu,
                 t_ours, 1.0))
    t0 = time.perf_counter()
    # the quick run searches with musyn's default budget (the distillation-mu case runs the 40-step
    # search on the same problem)
    budget = 40 if ctx.full else AUTO_SEARCH
    rs = musyn(P, bs, nm, nc, omega, max_iter=iters, max_order=order, search=budget, search_tie=True, log=ctx.log)
    rows.append((f"cvxrobust musyn + direct search ({budget} K-steps)", rs.history[-1].mu, rs.mu,
                 time.perf_counter() - t0, (time.perf_counter() - t0) / t_ours))
    note = ""
    try:
        import dkpy  # noqa: F401
    except ImportError:
        note = "dkpy not installed (pip install -e '.[peers]')."
    else:
        try:
            K, mu_dk, t_dk = _dkpy_run(P, nm, nc, omega, iters, order)
            rows.append(("dkpy DkIterFixedOrder (SLICOT K-step, LMI μ, SLICOT fit)", mu_dk, recheck(K),
                         t_dk, t_dk / t_ours))
        except Exception as exc:  # dkpy's own failure is a result worth reporting, not a crash
            note = f"dkpy failed: {type(exc).__name__}: {exc}"
    # the D-fit itself: log-Chebyshev LP fit vs SLICOT SB10YD on this run's last D-step data
    from synthesis.magfit import magfit, sb10yd_fit

    dd = np.asarray(r.design_bounds.d)[:, 0] / np.asarray(r.design_bounds.d)[:, -1]
    fit_rows = []
    for n in (2, 3, 4):
        t1 = time.perf_counter()
        ours = magfit(r.omega_fit, dd, n)
        t2 = time.perf_counter()
        try:
            ref = sb10yd_fit(r.omega_fit, dd, n)
            ref_err, ref_s = ref.error, ref.seconds
        except Exception as exc:  # SLICOT may refuse; say so in the table
            ref_err, ref_s = f"failed: {exc}", None
        fit_rows.append((n, ours.error, t2 - t1, ref_err, ref_s))
    txt = "\n\n".join(x for x in [
        f"S&P distillation, {iters} iterations, D-fit order ≤ {order}, design grid 61 points; "
        f"μ re-checked on {om_c.size} points by `mu_bounds(method='fast')`.",
        md_table(["tool", "μ (own report)", "μ (601-pt re-check)", "seconds", "time / ours"], rows, digits=5),
        note,
        f"D-fit of block 1's scaling data ({dd.size} points): max |log|W| − log d| (natural log).",
        md_table(["order", "magfit (log-Chebyshev LP)", "s", "SLICOT SB10YD", "s"], fit_rows, digits=4),
    ] if x)
    return Section("D-K iteration: cvxrobust vs dkpy", txt)
