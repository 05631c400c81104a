"""ℓ1 LP benchmark: the same LP by cvxpy + Clarabel and by SciPy HiGHS, 50 … 1000 FIR taps.

The LP is the upper-bound problem of :func:`synthesis.l1.l1syn` on the reference plant
P(λ) = λ(1 − 2λ)/(1 − 0.5λ), W = 1/(1 − 0.9λ) (DESIGN.md; optimum 29/11 = 2.636…), built once per
tap count and handed to both solvers unchanged (``A_ub x ≤ b_ub``), so objective and time are
compared side by side on identical data.
"""

from __future__ import annotations

import time

from cases._report import CaseContext, Section, md_table
from synthesis.l1 import decay_length, l1_lp, solve_l1_lp
from synthesis.reference import l1_reference
from synthesis.youla import youla

NAME = "bench-l1"


def run(ctx: CaseContext) -> Section:
    taps_list = [50, 100, 200, 400] + ([600, 800, 1000] if ctx.full else [])
    par = youla(*l1_reference())
    decay = decay_length(par)
    rows = []
    for n in taps_list:
        lp = l1_lp(par, n, n + decay)
        res = {}
        for solver in ("clarabel", "highs"):
            t0 = time.perf_counter()
            sol = solve_l1_lp(lp, solver)
            res[solver] = (sol.value, time.perf_counter() - t0, sol.status)
        ctx.log(f"taps {n}: clarabel {res['clarabel'][0]:.10f} ({res['clarabel'][1]:.2f} s), "
                f"highs {res['highs'][0]:.10f} ({res['highs'][1]:.2f} s)")
        (vc, sc, stc), (vh, sh, sth) = res["clarabel"], res["highs"]
        rows.append([n, lp.A.shape[1], lp.A.shape[0], lp.A.nnz, vc, vh, abs(vc - vh), abs(vh - 29 / 11), sc, sh, sc / sh,
                     f"{stc} / {sth}"])
    table = md_table(["taps", "variables", "rows", "nonzeros", "Clarabel objective", "HiGHS objective",
                      "|Δ objective|", "|HiGHS − 29/11|", "Clarabel s", "HiGHS s", "time ratio C/H", "status"],
                     rows, digits=10)
    md = (__doc__.split("\n\n", 1)[1].strip() + "\n\n" + table +
          "\n\nTimes include cvxpy's canonicalisation for Clarabel (the LP is passed as one sparse matrix).")
    return Section("ℓ1 LP: Clarabel vs HiGHS", md)
