"""The swappable steps of a D-K iteration: K-steps (H∞ synthesis on the scaled plant), the
D-step (μ upper bound with its scalings) and the D-fit (rational fit of each scaling)."""

from __future__ import annotations

from typing import Callable

import control
import numpy as np
import slycot

from ..hinf import bisect_gamma, hinfsyn
from ..lti import as_ss, bilinear_to_continuous, bilinear_to_discrete, is_discrete, lft_lower, ss_data, stability_margin
from ..magfit import magfit
from ..mu import mu_bounds
from ..norms import hinfnorm
from .errors import DKStepError


def sb10ad_k_step(P, nmeas: int, ncon: int, *, gtol: float = 1e-4, gamma0: float | None = None,
                  check: bool = True):
    """K-step by SLICOT SB10AD in its *bisection* mode (``job=1``), returning ``(K, gamma)``.

    Bisection only, because the scan refinement (``job=3``) drives γ so close to the optimum that
    the controller formulas become singular on scaled D-K plants (closed loops with norms in the
    thousands on the S&P distillation problem); with ``gtol = 1e-4`` the controller is within 0.01 %
    of optimal and well conditioned.  If that controller misses SB10AD's γ (near-singular Riccati
    solutions; SB10AD's bisection can also accept a γ below the optimum), the γ-iteration is redone
    here with verified steps: a trial γ counts as feasible only if the central controller (``job=4``)
    reaches it by AB13DD.
    ``gamma`` is re-evaluated by AB13DD on the scaled closed loop
    (``check=False`` skips that and the stability test and returns SB10AD's admissible γ: for
    ranking candidates in the direct search, whose winner is re-checked).
    Discrete plants are solved in the bilinear (Tustin) coordinate, which preserves the H∞ norm,
    and the controller is mapped back.  Raises ``RuntimeError`` if SB10AD fails or the closed loop is
    unstable.
    """
    P = as_ss(P, "scaled plant")
    disc = is_discrete(P)
    Pc = bilinear_to_continuous(P) if disc else P
    A, B, C, D = ss_data(Pc)
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    g0 = gamma0 if gamma0 is not None else 1e3 * max(1.0, float(np.linalg.norm(D, 2)))
    last = None
    for _ in range(6):
        try:
            out = slycot.sb10ad(n, m, p, ncon, nmeas, g0, A, B, C, D, job=1, gtol=gtol)
            break
        except slycot.exceptions.SlycotArithmeticError as exc:  # γ0 not admissible: raise it
            last = exc
            g0 *= 100.0
    else:
        raise DKStepError(f"SB10AD K-step failed: {last}")
    g_est = float(out[0])

    def controller(o):
        K = control.ss(*o[1:5], 0)
        return bilinear_to_discrete(K, P.dt) if disc else K

    K = controller(out)
    if not check:
        # SB10AD's own admissible γ (its bisection's upper end): used only to rank candidates
        return K, g_est

    def achieved(K):
        cl = lft_lower(P, K, nmeas, ncon)
        return hinfnorm(cl)[0] if stability_margin(cl) > 0 else np.inf

    def admissible(gam):
        """Central controller at γ (job=4), accepted only if its AB13DD norm is ≤ γ (1 + 1e-3)."""
        try:
            o = slycot.sb10ad(n, m, p, ncon, nmeas, gam, A, B, C, D, job=4)
        except slycot.exceptions.SlycotArithmeticError:
            return None
        Kc = controller(o)
        gk = achieved(Kc)
        return (Kc, gk) if gk <= gam * (1 + 1e-3) else None

    g = achieved(K)
    if g <= g_est * (1 + 1e-2):
        return K, g
    # SB10AD's bisection ended on a nearly singular controller (Riccati condition ~1e-7) that misses
    # its γ, or accepted a γ below the optimum.  Redo the γ-iteration with every candidate verified:
    # the central controller at the trial γ must reach it (AB13DD), else the γ counts as infeasible.
    best = admissible(g_est * (1 + 1e-3))
    if best is not None:
        return best
    hi = g_est * (1 + 1e-2)
    for _ in range(12):
        best = admissible(hi)
        if best is not None:
            break
        hi *= 2.0
    else:
        raise DKStepError("SB10AD K-step: no verified admissible γ found")
    return bisect_gamma(admissible, 0.0, hi, best, max(gtol, 1e-4))[1]


def hinfsyn_k_step(method: str = "lmi", **kwargs) -> Callable:
    """A K-step calling ``synthesis.hinf.hinfsyn(P, nmeas, ncon, method=method, **kwargs)``.

    The callable raises ``RuntimeError`` when hinfsyn's certificate fails (no silent wrong K).
    """
    def step(P, nmeas, ncon):
        r = hinfsyn(P, nmeas, ncon, method=method, **kwargs)
        if r.K is None or not np.isfinite(r.gamma):
            raise DKStepError(f"hinfsyn({method}) K-step failed: status {r.status}")
        return r.K, float(r.gamma)

    return step


def mu_d_step(method: str = "fast") -> Callable:
    """A D-step: ``mu_bounds(N, blocks, method=method, lower=False)`` on the design grid."""
    def step(N, blocks):
        return mu_bounds(N, blocks, method=method, lower=False)

    return step


def magfit_d_fit(max_order: int = 4, order_tol: float = 0.01, tol: float = 1e-3, **kwargs) -> Callable:
    """A D-fit: :func:`synthesis.magfit.magfit` with automatic order selection up to ``max_order``
    (``tol``: relative accuracy of the fit error's bisection; 1e-3 is ample for a D-scale)."""
    def fit(omega, mag, dt=0.0, weights=None):
        # continuous: no D-scale root beyond 100× the last design frequency (see magfit's max_root)
        kw = {"max_root": 100.0 * float(np.max(omega)), **kwargs} if not dt else kwargs
        return magfit(omega, mag, None, dt=dt, max_order=max_order, order_tol=order_tol,
                      weights=weights, tol=tol, **kw)

    return fit


#: The built-in K-steps by name (``musyn(k_step=...)``).
K_STEPS: dict[str, Callable] = {
    "riccati": sb10ad_k_step,
    "lmi": hinfsyn_k_step("lmi"),
    "hinfsyn-riccati": hinfsyn_k_step("riccati"),
}


def resolve_k_step(k_step: str | Callable) -> Callable:
    """A K-step callable: ``k_step`` itself, or the built-in of that name (``ValueError`` if unknown)."""
    if callable(k_step):
        return k_step
    if k_step not in K_STEPS:
        names = ", ".join(repr(k) for k in K_STEPS)
        raise ValueError(f"unknown k_step {k_step!r}; use {names} or a callable")
    return K_STEPS[k_step]
