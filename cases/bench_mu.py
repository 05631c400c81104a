"""μ upper bound by "fast", "lmi" and "slicot" over a frequency grid, side by side in one run.

Three block structures: the S&P distillation RP interconnection with the inverse-based controller
(4×4, blocks [1×1, 1×1, 2×2]), a random stable 6×6 system with three full 2×2 blocks, and a
random stable 6×6 system with two real scalars and two full 2×2 complex blocks.  All three methods
are evaluated on the same grid (1000 points with ``--full``, 200 in quick mode); in quick mode the
slow LMI reference runs on every 4th of those points and its peak is compared with the other
methods on that sub-grid (for the mixed structure, whose D-G LMI is slower, every 8th; every 4th
with ``--full``).
"""

from __future__ import annotations

import time

import control
import numpy as np

from cases._report import CaseContext, Section, md_table
from synthesis.reference import distillation_inverse_controller, distillation_plant
from synthesis.lti import freqresp, lft_lower
from synthesis.mu import BlockStructure, mu_bounds

NAME = "bench-mu"


def _random_stable(rng: np.random.Generator, nx: int, n: int) -> control.StateSpace:
    """A random stable n×n system: real poles in [-3, -0.05] plus a lightly damped pair."""
    poles = -np.geomspace(0.05, 3.0, nx - 2)
    A = np.zeros((nx, nx))
    A[: nx - 2, : nx - 2] = np.diag(poles)
    A[nx - 2:, nx - 2:] = [[-0.05, 1.0], [-1.0, -0.05]]
    T = rng.standard_normal((nx, nx)) + 3 * np.eye(nx)
    A = T @ A @ np.linalg.inv(T)
    return control.ss(A, rng.standard_normal((nx, n)), rng.standard_normal((n, nx)), 0.3 * rng.standard_normal((n, n)))


def _problems(rng, nf):
    P, nmeas, ncon, blocks = distillation_plant()
    N = lft_lower(P, distillation_inverse_controller(), nmeas, ncon)
    om = np.logspace(-3, 3, nf)
    yield "S&P distillation RP (4×4; 1,1,2×2)", freqresp(N, om), blocks, om
    om = np.logspace(-2, 2, nf)
    yield "random 6×6, three full 2×2", freqresp(_random_stable(rng, 8, 6), om), BlockStructure.from_list([[2, 2]] * 3), om
    yield ("random 6×6, 2 real + two full 2×2", freqresp(_random_stable(rng, 8, 6), om),
           BlockStructure.from_list([[-1, 0], [-1, 0], [2, 2], [2, 2]]), om)


def run(ctx: CaseContext) -> Section:
    rng = np.random.default_rng(ctx.seed)
    nf = 1000 if ctx.full else 200
    rows = []
    notes = []
    for title, M, bs, om in _problems(rng, nf):
        # the LMI costs ~0.3 s per frequency (the D-G LMI of the mixed structure more): a sub-grid
        # for it, sparser in the quick run (its per-frequency cost is what the table compares)
        lmi_every = (4 if ctx.full else 16) if bs.has_real else (1 if ctx.full else 8)
        res = {}
        for method in ("fast", "slicot", "lmi"):
            sub = slice(None, None, lmi_every) if method == "lmi" else slice(None)
            ctx.log(f"{title}: {method} on {M[sub].shape[0]} frequencies")
            t0 = time.perf_counter()
            r = mu_bounds(M[sub], bs, method=method, omega=om[sub], lower=False)
            res[method] = (r, time.perf_counter() - t0, sub)
        # the lower bound (same for every method) timed on its own, with "fast"
        t0 = time.perf_counter()
        rl = mu_bounds(M, bs, method="fast", omega=om, rng=np.random.default_rng(ctx.seed))
        t_with_lower = time.perf_counter() - t0
        r_l, t_l, sub_l = res["lmi"]
        t_fast = res["fast"][1]
        for method in ("fast", "lmi", "slicot"):
            r, t, sub = res[method]
            n = r.upper.size
            on_sub = r.upper[sub_l] if method != "lmi" else r.upper
            rel = float(np.max((on_sub - r_l.upper) / r_l.upper))
            rows.append([title, method, n, r.peak_upper, float(np.max(on_sub)), t,
                         1e3 * t / n, (t / n) / (t_fast / res["fast"][0].upper.size), rel,
                         "yes" if r.certificate.passed else "NO"])
        rows.append([title, "fast + lower bound", M.shape[0], rl.peak_upper, float(np.max(rl.upper[sub_l])),
                     t_with_lower, 1e3 * t_with_lower / M.shape[0], t_with_lower / t_fast,
                     float(np.max((rl.upper[sub_l] - r_l.upper) / r_l.upper)),
                     ("yes" if rl.certificate.passed else "NO") + f"; peak lower {rl.peak_lower:.6g}"])
        notes.append(f"- {title}: the LMI solved {r_l.details.get('sdp_solves', 0)} SDPs on {r_l.upper.size} "
                     "frequencies (none where the pre-balanced σ̄ already meets the bracketing lower bound).")
        if "polish" in res["fast"][0].details:
            notes.append(f"- {title}: fast polish = {res['fast'][0].details['polish']}.")
    header = ["structure", "method", "n_freq", "peak upper", "peak on LMI grid", "seconds",
              "ms/freq", "time/freq ÷ fast", "max (upper − lmi)/lmi", "certified"]
    grid = ("1000 frequencies (the mixed-structure LMI on every 4th point)" if ctx.full else
            "200 frequencies (quick mode; the LMI on every 4th point, every 8th for the mixed structure)")
    md = "\n".join([
        f"μ upper bound by three methods, measured in this run on {grid}. "
        "'peak on LMI grid' compares all methods on the LMI's frequencies; the last numeric column is "
        "the largest relative excess of each method's bound over the LMI optimum there (negative: "
        "below the LMI, within its tolerance). The three method rows time the upper bound alone; the "
        "'fast + lower bound' row adds the lower bound (power iteration for complex blocks, real-part "
        "search with a power-iterated complex part for the mixed one), which also lets 'fast' stop "
        "early where the bounds meet.",
        "",
        md_table(header, rows, digits=6),
        "",
        *notes,
    ])
    return Section("μ upper bounds: fast vs LMI vs SLICOT AB13MD", md)
