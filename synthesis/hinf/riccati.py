"""H∞ synthesis by Riccati equations: a γ-bisection on the existence test, one certificate at the end.

The plant is normalised (:func:`synthesis.fullorder.normalize.normalize_plant`: discrete plants through the
bilinear map, which preserves the H∞ norm; ``D22`` loop-shifted away; states balanced; ``D12``,
``D21`` orthonormalised), the assumptions (A1)–(A4) are judged on that balanced data, and γ is
bisected on :func:`riccati_test` — two Riccati equations per trial, no frequency sweeps.  The
largest γ at which the test *provably* fails is the lower bound ``gamma_lower``; the central
controller (SLICOT SB10FD) is built just above the smallest γ that passes and certified once
(AB13DD on the original closed loop), backing off only if that certificate fails.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import slycot

from ..fullorder.assumptions import check_boundary_zeros, check_rank_conditions, check_stabilizable_detectable
from ..core.certificate import Certificate, Check
from ..lti import GeneralizedPlant, ss_data, ss_from_matrices
from ..fullorder.normalize import DATA_SCALE, normalize_plant
from ..core.result import LowerBound, SynthesisResult, make_result
from ..core.candidates import LevelSearch, certify_normalized
from ..core.status import INFEASIBLE
from .existence import RiccatiTest, parrott_bound, riccati_test

__all__ = ["GammaBracket", "riccati_bracket", "riccati_hinf", "central_controller"]


@dataclass(frozen=True)
class GammaBracket:
    """The γ-iteration's outcome on a normalised plant: ``upper`` passes the existence test,
    ``lower`` is the failed test that proves the largest lower bound (``None`` if none proves
    any), ``tests`` the number of Riccati tests."""

    lower: RiccatiTest | None
    upper: RiccatiTest
    tests: int

    @property
    def lower_value(self) -> float:
        return self.lower.bound if self.lower is not None else 0.0


def riccati_bracket(g: GeneralizedPlant, *, gtol: float = 1e-9, hint: tuple[float, float] | None = None,
                    max_expand: int = 80, test=None) -> GammaBracket:
    """Bracket the H∞ optimum of the normalised continuous plant ``g`` by bisection on
    :func:`riccati_test` to relative width ``gtol``.  ``test(g, γ) -> RiccatiTest`` replaces the
    test (e.g. :func:`synthesis.hinf.existence.full_information_test`, to bracket that relaxation's
    optimum); it judges its own Parrott condition, so the search then starts from no floor.

    ``hint = (lo, hi)``: a guess (e.g. the previous D-K iteration's bracket); each end is tested
    and the bracket widened geometrically where the guess was wrong.  The lower bound is the
    largest one any failed test proves; when the last failure below the bracket proves less than
    its own γ, γ is stepped down (10, 100, … × ``gtol``) until a failure proves itself.  Raises
    ``ValueError`` if no γ below ``1e300`` passes (a numerically degenerate plant: the
    assumptions were checked before).
    """
    par = parrott_bound(g) if test is None else 0.0
    failures: list[RiccatiTest] = []
    count = [0]

    def run(gam):
        count[0] += 1
        t = riccati_test(g, gam, parrott=par) if test is None else test(g, gam)
        if not t.passed:
            failures.append(t)
        return t

    lo_t: RiccatiTest | None = None
    if hint is not None:
        lo0, hi0 = (float(x) for x in hint)
        hi0 = max(hi0, lo0 * (1 + gtol), par * (1 + 1e-9), 1e-300)
    else:
        hi0 = max(2.0 * par, 1.0)
    hi_t = run(hi0)
    k = 0
    while not hi_t.passed:
        lo_t = hi_t
        k += 1
        if k > max_expand or hi_t.gamma > 1e300:
            raise ValueError(f"no γ up to {hi_t.gamma:.3g} passes the H∞ existence test ({hi_t})")
        hi_t = run(hi_t.gamma * 4.0)
    if lo_t is None:
        lo0 = max(hint[0] if hint is not None else hi_t.gamma / 2, par)
        k = 0
        while True:
            cand = run(lo0) if lo0 > par else RiccatiTest(par, False, "parrott", par, 0.0, par, "γ at the Parrott bound")
            if not cand.passed:
                break
            hi_t = cand
            k += 1
            lo0 = max(cand.gamma / 4.0, par)
            if k > max_expand:
                cand = RiccatiTest(par, False, "parrott", par, 0.0, par, "γ at the Parrott bound")
                break
        lo_t = cand
    while hi_t.gamma - lo_t.gamma > gtol * hi_t.gamma:
        mid = np.sqrt(lo_t.gamma * hi_t.gamma) if lo_t.gamma > 0 else 0.5 * hi_t.gamma
        t = run(mid)
        if t.passed:
            hi_t = t
        else:
            lo_t = t
    step = 10 * gtol
    while not lo_t.proven and step < 1e-2 and lo_t.gamma > 0:
        if max((f.bound for f in failures), default=0.0) >= lo_t.gamma * (1 - step):
            break  # a bound already proven is at least as good as the next step down
        cand = run(lo_t.gamma * (1 - step))
        if cand.passed:  # not monotone: the bracket below is not to be trusted further
            break
        lo_t = cand
        step *= 10
    best = max(failures, key=lambda f: f.bound, default=None)
    return GammaBracket(lower=best if best is not None and best.bound > 0 else None, upper=hi_t, tests=count[0])


_CLIMB = (3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0, 3.0)  # relative levels above the bracket, tried in turn


def central_controller(gn: GeneralizedPlant, gamma: float):
    """SLICOT SB10FD's central controller of the normalised continuous plant at ``gamma``
    (``None`` if SB10FD reports that ``gamma`` is not admissible)."""
    A, B, C, D = ss_data(gn.ss())
    try:
        Ak, Bk, Ck, Dk, _ = slycot.sb10fd(gn.nx, B.shape[1], C.shape[0], gn.nu, gn.ny, float(gamma), A, B, C, D)
    except slycot.exceptions.SlycotArithmeticError:
        return None
    return ss_from_matrices(Ak, Bk, Ck, Dk, 0.0)


def _lower_bound(br: GammaBracket, scale: float) -> LowerBound:
    if br.lower is None:
        return LowerBound(0.0, "none", detail=f"no failure of the existence test proved a bound ({br.tests} tests)")
    t = br.lower
    method = "parrott" if t.condition == "parrott" else "riccati test"
    return LowerBound(t.bound * scale, method,
                      detail=f"at γ = {t.gamma * scale:.10g} {t.condition} fails ({t.detail}); "
                             f"{br.tests} tests, γ-normalisation {scale:.6g}", evidence=t)


def riccati_hinf(P_ss, g: GeneralizedPlant, *, gtol: float, gap_tol: float, t0: float,
                 gamma: float | None = None, gamma_hint: tuple[float, float] | None = None) -> SynthesisResult:
    """H∞ synthesis by the Riccati γ-iteration (see the module docstring)."""
    check_stabilizable_detectable(g)
    # (A3)/(A4) on the balanced plant in its own domain; (A2) on the plant the test runs on (for a
    # discrete plant its bilinear image, whose D12/D21 are regular more often than the plant's)
    check_boundary_zeros(normalize_plant(g, bilinear=False).g)
    nrm = normalize_plant(g, bilinear=True, orthonormal=True, gamma_scale=DATA_SCALE)
    check_rank_conditions(nrm.g, bilinear=nrm.bilinear_alpha is not None)
    # a first coarse bracket fixes the γ-normalisation; the fine one runs at γ ≈ 1
    c0 = nrm.gamma_scale
    coarse = riccati_bracket(nrm.g, gtol=1e-2, hint=None if gamma_hint is None else tuple(x / c0 for x in gamma_hint))
    c = coarse.upper.gamma * c0
    nrm = normalize_plant(g, bilinear=True, orthonormal=True, gamma_scale=c)
    br = riccati_bracket(nrm.g, gtol=gtol, hint=(coarse.lower_value * c0 / c, 1.0))
    lb = _lower_bound(br, c)
    info = {"tests": coarse.tests + br.tests, "gamma_scale": c, "bracket": (br.lower_value * c, br.upper.gamma * c),
            "routine": "Riccati test (SB02OD) bisection + SB10FD central controller",
            "bilinear": nrm.bilinear_alpha is not None}
    common = dict(lower_bound=lb, method="riccati", norm="hinf", gap_tol=gap_tol, gamma_target=gamma)
    if gamma is not None and gamma < lb.value:
        cert = Certificate((Check("requested gamma above the proven lower bound", False, value=gamma,
                                  bound=lb.value, detail=f"no controller achieves gamma <= {gamma:g}: {lb.detail}"),))
        return make_result(K=None, gamma=np.inf, closed_loop=None, certificate=cert, failure=INFEASIBLE,
                           seconds=time.perf_counter() - t0, info=info, **common)
    hi = br.upper.gamma
    levels = [hi * (1 + b) for b in (max(10 * gtol, 1e-7), 3e-7, 1e-6, 3e-6, 1e-5, 1e-4, 1e-3)]
    if gamma is not None:
        # a requested γ: the central controller at that level (as SB10FD and MATLAB's hinfsyn give),
        # well conditioned because it is not pushed to the optimum; the near-optimal levels below
        # it only if that one does not certify
        levels = [max(gamma / c, hi)] + [lv for lv in levels if lv < gamma / c]
    # the bracket is tight (gtol): aim the controller at it, so that the answer does not depend on units
    search, attempts = LevelSearch(target=lb.value * (1 + max(10 * gtol, 3e-7))), []

    def try_levels(lvls, until_certified: bool = False) -> None:
        for gam_c in lvls:
            Kn = central_controller(nrm.g, gam_c)
            if Kn is None:
                attempts.append((gam_c * c, "SB10FD refused"))
                continue
            cands = certify_normalized(nrm, Kn, P_ss, g, "hinf")
            attempts.extend((gam_c * c, cd.label, cd.achieved, cd.passed) for cd in cands)
            search.offer(cands, gam_c * c)
            if search.done or (until_certified and search.best is not None and search.best.passed):
                return

    try_levels(levels, until_certified=gamma is not None)
    if gamma is None and (search.best is None or not search.best.passed):
        # a pass of the existence test judged at its rounding level (a nearly singular X∞ or Y∞)
        # can sit below the levels whose central controllers stabilise: climb until one certifies
        try_levels([hi * (1 + b) for b in _CLIMB], until_certified=True)
    info["controller_attempts"] = attempts
    best = search.best
    if best is None:
        cert = Certificate((Check("central controller", False, detail="SB10FD refused every γ above the bracket"),))
        return make_result(K=None, gamma=np.inf, closed_loop=None, certificate=cert,
                           seconds=time.perf_counter() - t0, info=info, **common)
    return make_result(K=best.K, gamma=best.achieved, closed_loop=best.closed_loop, certificate=best.certificate,
                       gamma_solver=search.level, seconds=time.perf_counter() - t0, info=info, **common)
