"""H∞ synthesis by LMIs: γ from the elimination LMIs, the controller from the SGC LMI, a proven bracket.

1. The plant is normalised (:func:`synthesis.fullorder.normalize.normalize_plant`; discrete plants through
   the bilinear map, which preserves the H∞ norm), with γ scaled to about 1 by a coarse Riccati
   bracket (of the ε-regularised plant when the plant is singular).
2. The elimination LMIs (:mod:`synthesis.hinf.elimination`) are minimised over γ twice: the second
   time in state coordinates that balance the first solution's ``R`` and ``S``
   (``T⁻¹ R T⁻ᵀ = Tᵀ S T``).  Near the optimum ``R`` and ``S`` spread over many decades and an
   interior-point solver stalls 10⁻⁴–10⁻³ above it in the plant's own coordinates; balanced
   ones bring it to 10⁻⁶–10⁻⁵ on the reference problems.
3. The controller comes from the SGC change-of-variables LMI at ``γ (1 + b)`` — one compiled
   (DPP) problem for all back-offs ``b`` — solved for the point farthest inside the coupling
   constraint, reconstructed by SGC eq. (2.12), mapped back and certified; ``b`` grows ×10 only
   while the certificate fails.
   A singular plant's controller search starts from an incumbent built by Riccati equations alone,
   the central controller of the ε-regularised plant
   (:mod:`synthesis.hinf.regularised_candidate`), certified on the plant itself: a level that does
   not improve on it ends the search, and no level is solved when it already meets the target.
4. The lower bound is the best proven one of: the Riccati existence test (regular plants,
   :mod:`synthesis.hinf.riccati`), the full-information and full-control tests (singular plants,
   :mod:`synthesis.hinf.relaxation_bound`), the multipliers of the elimination LMI made exactly dual
   feasible (:func:`synthesis.hinf.dual_bound.evaluate_dual`), and the pointwise Parrott bound.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..fullorder.assumptions import AssumptionError, check_boundary_zeros, check_rank_conditions, check_stabilizable_detectable
from ..core.certificate import Certificate, Check
from ..fullorder.sgc import LmiVariables, PoleRegion, lmi_variables, reconstruct_controller
from ..lti import GeneralizedPlant
from ..fullorder.normalize import DATA_SCALE, NormalizedPlant, normalize_plant, retry_splits
from ..core.result import LowerBound, SynthesisResult, certified_better, make_result
from ..core.solve import RECHECKED, SolveRecord, solve_lmi, solve_sdp, structured_options
from ..core.structured import to_cvxpy
from ..core.status import INFEASIBLE, OPTIMAL
from .dual_bound import DualPoint, evaluate_dual
from .elimination import EliminationLmi, centring_program, elimination_lmi, elimination_program
from .reconstruct import controller_variables, feedthrough
from ..core.candidates import LevelSearch, certify_normalized
from .pointwise_bound import pointwise_parrott_bound, unstable_region_bound
from .relaxation_bound import RelaxationBound, relaxation_bound
from .regularised_candidate import RegularisedIncumbent, regularised_incumbent, regularised_scale
from .riccati import riccati_bracket
from ..fullorder.bounded_real import coupling_problem, hinf_lmi_constraints

__all__ = ["lmi_hinf", "LmiSetup", "EliminationSolve", "solve_elimination", "balancing_transform", "fixed_modes"]

_BACKOFFS = (1e-6, 1e-5, 1e-4, 1e-3)
# relative width of the Riccati bracket of a regular plant: ten times finer than the 1e-5 accuracy
# the controller search aims at (each halving of the width costs one Riccati test)
_BRACKET_GTOL = 1e-7
# the full SGC LMI (size 2n + nw + nz, ~n² variables) is a fallback route only for small plants
_SGC_MAX_ORDER = 12


@dataclass(frozen=True)
class EliminationSolve:
    """One minimisation of the elimination LMIs: ``gamma`` (normalised units, ``nan`` without a
    point), ``R``, ``S``, the multipliers ``Z1``, ``Z2``, ``W12``, the solver record, and the
    interior points the interior-point method passed on its way (``path``: ``(γ_k, R_k, S_k)``
    with all three LMIs strictly satisfied, in decreasing γ)."""

    gamma: float
    R: np.ndarray | None
    S: np.ndarray | None
    Z1: np.ndarray | None
    Z2: np.ndarray | None
    W12: np.ndarray | None
    record: SolveRecord
    lmi: EliminationLmi
    path: tuple = ()


def solve_elimination(g: GeneralizedPlant, solver=None, solver_opts=None, purpose: str = "γ minimisation"
                      ) -> EliminationSolve:
    """Minimise γ subject to the elimination LMIs of ``g`` (see :mod:`synthesis.hinf.elimination`),
    posed as a structured program (:func:`synthesis.hinf.elimination.elimination_program`)."""
    lmi = elimination_lmi(g)
    n = lmi.n
    prog = elimination_program(lmi)
    sol = solve_lmi(prog, solver, solver_opts, purpose=purpose)
    if not sol.record.has_point:
        return EliminationSolve(np.nan, None, None, None, None, None, sol.record, lmi)
    R, S, gam = sol.V
    Z1, Z2, W = sol.X
    path = []
    for level, y in sol.path:  # keep the strictly interior iterates (checked exactly, not trusted)
        if all(np.linalg.eigvalsh(F)[0] > 0 for F in prog.values(y)):
            Rk, Sk, _ = prog.unpack(y)
            path.append((float(level), Rk, Sk))
    return EliminationSolve(float(gam[0, 0]), R, S, Z1, Z2, None if W is None else np.asarray(W)[:n, n:],
                            sol.record, lmi, tuple(sorted(path, key=lambda p: -p[0])))


def balancing_transform(R: np.ndarray, S: np.ndarray, max_cond: float = 1e10) -> np.ndarray | None:
    """``T`` with ``T⁻¹ R T⁻ᵀ = Tᵀ S T = Σ`` diagonal (the Gramian-balancing construction applied to
    the two Lyapunov-like matrices), or ``None`` if ``R``/``S`` are not positive definite or ``T``
    would be worse conditioned than ``max_cond``."""
    try:
        Rc = np.linalg.cholesky((R + R.T) / 2)
        w, U = np.linalg.eigh(Rc.T @ ((S + S.T) / 2) @ Rc)
    except np.linalg.LinAlgError:
        return None
    if w.size == 0 or w[0] <= 0:
        return None
    T = Rc @ U @ np.diag(w ** -0.25)
    return T if np.isfinite(np.linalg.cond(T)) and np.linalg.cond(T) < max_cond else None


def fixed_modes(g: GeneralizedPlant, tol: float = 1e-8) -> np.ndarray:
    """Eigenvalues of ``A`` that no controller moves: uncontrollable from ``u`` or unobservable
    from ``y`` (PBH rank test on the balanced plant); they are closed-loop poles of every loop."""
    gb = normalize_plant(g, orthonormal=False).g if g.nx else g
    lam = np.linalg.eigvals(gb.A) if gb.nx else np.zeros(0, complex)
    n = gb.nx
    scale = max(1.0, float(np.linalg.norm(gb.A, 1)))
    out = []
    for l in lam:
        M = gb.A - l * np.eye(n)
        sc = np.linalg.svd(np.hstack([M, gb.B2]), compute_uv=False)[-1] if n else 1.0
        so = np.linalg.svd(np.vstack([M, gb.C2]), compute_uv=False)[-1] if n else 1.0
        if min(sc, so) <= tol * scale:
            out.append(l)
    return np.array(out, complex)


def _is_regular(g: GeneralizedPlant, gn: GeneralizedPlant, bilinear: bool) -> bool:
    try:
        check_boundary_zeros(normalize_plant(g, bilinear=False).g)
        check_rank_conditions(gn, bilinear=bilinear)
    except AssumptionError:
        return False
    return True


def _regular_scale(g: GeneralizedPlant) -> tuple[float, Any]:
    """The γ-normalisation ``c`` of a regular plant and its fine Riccati bracket."""
    nrm = normalize_plant(g, bilinear=True, orthonormal=True, gamma_scale=DATA_SCALE)
    coarse = riccati_bracket(nrm.g, gtol=1e-2)
    c = coarse.upper.gamma * nrm.gamma_scale
    fine = riccati_bracket(normalize_plant(g, bilinear=True, orthonormal=True, gamma_scale=c).g,
                           gtol=_BRACKET_GTOL, hint=(coarse.lower_value * nrm.gamma_scale / c, 1.0))
    return c, fine


@dataclass(frozen=True)
class LmiSetup:
    """Everything :meth:`SynthesisResult.resolve` needs for an LMI result: the plant, the normalised
    plant the LMIs are posed on (``nrm``), the SGC variables on it, the solver options, and the
    proven lower bound of the unconstrained problem."""

    P_ss: Any
    g: GeneralizedPlant
    nrm: NormalizedPlant
    variables: LmiVariables
    solver: Any
    solver_opts: dict | None
    gap_tol: float
    lower_bound: LowerBound
    info: dict = field(default_factory=dict)

    def resolve(self, constraints=(), *, gamma=None, backoff=None) -> SynthesisResult:
        return _constrained(self, tuple(constraints), gamma=gamma, backoff=backoff)


def _lower_bound(bracket, relaxed: RelaxationBound | None, dual: DualPoint | None, parrott: tuple[float, float],
                 region: tuple, c: float, discrete: bool) -> LowerBound:
    """The best of the proven bounds: the Riccati test of the bracket, the full-information or
    full-control test (``relaxed``), the LMI dual, Parrott's bound on the frequency axis and, when
    the plant gives no Riccati bound, inside the unstable region (``region`` =
    :func:`synthesis.hinf.pointwise_bound.unstable_region_bound`)."""
    cands = []
    if bracket is not None and bracket.lower is not None:
        t = bracket.lower
        cands.append(LowerBound(t.bound * c, "riccati test",
                                detail=f"at γ = {t.gamma * c:.10g} {t.condition} fails ({t.detail})", evidence=t))
    if relaxed is not None:
        cands.append(LowerBound(relaxed.value * c, f"{relaxed.relaxation} test",
                                detail=f"{relaxed} (normalised plant, γ unit {c:.6g})", evidence=relaxed))
    if dual is not None:
        cands.append(LowerBound(dual.value * c, "lmi dual", detail=str(dual), evidence=dual))
    if parrott[0] > 0:
        where = (f"{'z = ∞' if discrete else 'ω → ∞'}: the part of D11 no proper controller changes" if np.isinf(parrott[1])
                 else f"ω = {parrott[1]:.6g} rad/s (normalised plant)")
        cands.append(LowerBound(parrott[0] * c, "parrott", detail=f"pointwise Parrott bound at {where}"))
    if region[0] > 0:
        where = ("the interpolation constraint at the unstable transmission zero" if region[2] == "zero"
                 else "Parrott's bound (maximum modulus) at the point")
        cands.append(LowerBound(region[0] * c, "parrott",
                                detail=f"{where} {region[1]:.6g} of the unstable region (normalised plant)"))
    if not cands:
        return LowerBound(0.0, "none", detail="no lower bound was proven")
    return max(cands, key=lambda lb: lb.value)


def _offer_point(nrm: NormalizedPlant, v: LmiVariables, P_ss, g, regions, search: LevelSearch, level: float,
                 entry: dict) -> None:
    """Reconstruct the controller of the solved SGC variables ``v`` (SGC eq. (2.12)), certify it and
    offer it to ``search`` at ``level`` (normalised units)."""
    Dh = v.Dhat.value if hasattr(v.Dhat, "value") else v.Dhat
    try:
        Kn, rinfo = reconstruct_controller(nrm.g, v.X.value, v.Y.value, v.Ahat.value, v.Bhat.value, v.Chat.value, Dh)
    except np.linalg.LinAlgError as exc:
        entry["reconstruction"] = str(exc)
        return
    cands = certify_normalized(nrm, Kn, P_ss, g, "hinf", regions=regions)
    entry.update(rinfo, candidates=[(cd.label, cd.achieved, cd.passed) for cd in cands])
    search.offer(cands, level * nrm.gamma_scale)


def _controller(nrm: NormalizedPlant, v: LmiVariables, P_ss, g, levels, extra, solver, solver_opts, scale,
                regions, target: float, search: LevelSearch | None = None, attempts: list | None = None,
                solves: list | None = None, why: str = "constrained design"):
    """Solve the coupling problem at each γ level (normalised units) and keep the best certified
    controller (see :class:`synthesis.core.candidates.LevelSearch`).  Returns
    ``(search, attempts, problem)``."""
    prob, gam_p, cap_p = coupling_problem(v, extra)
    cap_p.value = 10.0 * scale
    search = LevelSearch(target=target) if search is None else search
    attempts = [] if attempts is None else attempts
    for level in levels:
        if search.done:
            break
        gam_p.value = float(level)
        rec = solve_sdp(prob, solver, solver_opts).with_purpose(f"SGC LMI at γ = {level * nrm.gamma_scale:.10g} ({why})")
        if solves is not None:
            solves.append(rec)
        entry = {"gamma": level * nrm.gamma_scale, "status": rec.status, "seconds": rec.seconds}
        attempts.append(entry)
        if rec.has_point:
            _offer_point(nrm, v, P_ss, g, regions, search, level, entry)
    return search, attempts, prob


def _interior_point(path: tuple, level: float, upper: float):
    """The iterate of ``path`` closest above ``level`` and below ``upper`` (``(γ, R, S)`` or ``None``):
    the interior-point method's own points near the central path serve as centred solutions."""
    inside = [p for p in path if level <= p[0] < upper]
    return min(inside, key=lambda p: p[0]) if inside else None


def _offer_incumbent(search: LevelSearch, attempts: list, incumbent: RegularisedIncumbent | None) -> None:
    """Offer the incumbent controller (if any) to a level search: it is kept if it is certified
    better than what the search holds; the offer is logged in ``attempts``."""
    if incumbent is None or incumbent.controller is None:
        return
    cd = incumbent.controller
    search.offer([cd], incumbent.level)
    attempts.append({"gamma": incumbent.level, "reason": "incumbent", "point": "ε-regularised Riccati",
                     "candidates": [(cd.label, cd.achieved, cd.passed)]})


def _controller_elimination(nrm: NormalizedPlant, lmi: EliminationLmi, P_ss, g, levels, solver, solver_opts,
                            scale, target: float, solves: list, path: tuple = (),
                            incumbent: RegularisedIncumbent | None = None):
    """Controllers from centred elimination solutions (:mod:`synthesis.hinf.reconstruct`), level by
    level, the best certified kept; every SDP's record goes to ``solves`` with its purpose.  At
    each level an interior iterate of the elimination solve (``path``) between it and the next
    level is tried first; a centring SDP is solved only when there is none or its controller
    fails.  The search starts from ``incumbent``'s controller, so the first certified level that
    does not improve on it ends the search.  Returns ``(search, attempts, problem, own)``, ``own``
    whether a level of this search certified a controller."""
    search, attempts = LevelSearch(target=target), []
    _offer_incumbent(search, attempts, incumbent)
    own = False
    Dh = None
    # the problem a user inspects: the elimination LMI the back-off levels refer to (unsolved)
    prob = to_cvxpy(elimination_program(lmi)).problem
    tries = []
    for i, level in enumerate(levels):
        upper = levels[i + 1] if i + 1 < len(levels) else np.inf
        pt = _interior_point(path, level, upper)
        if pt is not None:
            tries.append((pt[0], "interior iterate", pt))
        tries.append((level, "centring", None))
    for i, (level, kind, pt) in enumerate(tries):
        if search.done:
            break
        if kind == "centring" and i > 0 and tries[i - 1][0] >= level \
                and any(passed for _, _, passed in attempts[-1].get("candidates", ())):
            continue  # the iterate at this level already gave a certified controller
        why = "first back-off level" if i == 0 else _next_level_reason(attempts[-1], search)
        entry = {"gamma": level * nrm.gamma_scale, "reason": why, "point": kind}
        attempts.append(entry)
        if pt is not None:
            R, S = pt[1], pt[2]
            entry["status"] = "interior iterate of the elimination solve"
        else:
            opts = structured_options(solver, solver_opts, RECHECKED)
            sol = solve_lmi(centring_program(lmi, float(level), 10.0 * scale), solver, opts,
                            purpose=f"centring at γ = {level * nrm.gamma_scale:.10g} ({why})")
            solves.append(sol.record)
            entry.update(status=sol.record.status, seconds=sol.record.seconds)
            if not sol.record.has_point:
                continue
            R, S = sol.V[0], sol.V[1]
        if Dh is None:
            Dh, rec = feedthrough(nrm.g, solver, solver_opts)
            if rec is not None:
                solves.append(rec)
            if Dh is None:
                entry["reconstruction"] = f"feedthrough LMI: {rec.status}"
                break
        vars_, rinfo = controller_variables(nrm.g, R, S, float(level), solver, solver_opts, Dh=Dh)
        solves.extend(rinfo.get("solves", ()))
        entry["margins"] = (rinfo.get("margin_y"), rinfo.get("margin_x"))
        if vars_ is None:
            entry["reconstruction"] = rinfo.get("reason", "decoupled LMIs failed")
            continue
        try:
            Kn, kinfo = reconstruct_controller(nrm.g, *vars_)
        except np.linalg.LinAlgError as exc:
            entry["reconstruction"] = str(exc)
            continue
        cands = certify_normalized(nrm, Kn, P_ss, g, "hinf")
        entry.update(kinfo, candidates=[(cd.label, cd.achieved, cd.passed) for cd in cands])
        own = own or any(cd.passed for cd in cands)
        search.offer(cands, level * nrm.gamma_scale)
    return search, attempts, prob, own


def _next_level_reason(last: dict, search: LevelSearch) -> str:
    """Why the controller search moves on to the next back-off level (stated in ``info``)."""
    if "candidates" not in last:
        return f"no controller at the previous level: {last.get('reconstruction', last.get('status'))}"
    if search.best is None or not search.best.passed:
        return "the previous level's controller failed its certificate"
    return (f"the certified γ {search.best.achieved:.10g} is above the target {search.target:.10g} "
            "(lower bound × (1 + gap_tol/10))")


def _finish(search, attempts, prob, common, info, v, setup, t0,
            incumbent: RegularisedIncumbent | None = None) -> SynthesisResult:
    info["controller_attempts"] = attempts
    seconds = time.perf_counter() - t0
    best = search.best
    if best is not None:  # which candidate the answer is: a reconstruction or the incumbent
        info["controller"] = best.label
        info["controller_source"] = ("ε-regularised Riccati" if incumbent is not None and best is incumbent.controller
                                     else "LMI")
    if best is None:
        cert = Certificate((Check("controller reconstruction", False,
                                  detail="; ".join(f"γ={a['gamma']:.6g}: {a['status']}" for a in attempts)),))
        return make_result(K=None, gamma=np.inf, closed_loop=None, certificate=cert, seconds=seconds, info=info,
                           problem=prob, variables=v, setup=setup, **common)
    return make_result(K=best.K, gamma=best.achieved, closed_loop=best.closed_loop, certificate=best.certificate,
                       gamma_solver=search.level, seconds=seconds, info=info, problem=prob, variables=v, setup=setup,
                       **common)


def lmi_hinf(P_ss, g: GeneralizedPlant, *, solver, solver_opts, gamma: float | None, gap_tol: float,
             t0: float, discrete: str = "bilinear") -> SynthesisResult:
    """H∞ synthesis by LMIs (see the module docstring).  ``discrete``: for discrete plants, pose the
    elimination LMIs on the bilinear image (``"bilinear"``) or directly in ``z`` (``"z"``; the
    controller is still reconstructed in the bilinear coordinate, which shares the state
    coordinates).

    Another performance split (:func:`synthesis.fullorder.normalize.retry_splits`) is tried only
    when the numerics say the answer is poor — no certified controller, or an elimination solve
    without an accurate point — never because the lower bound is weak (re-solving cannot improve a
    bound).  ``info["solves"]`` lists every SDP with its purpose, ``info["splits"]`` each split
    with the reason it was tried.
    """
    if discrete not in ("bilinear", "z"):
        raise ValueError(f"discrete must be 'bilinear' or 'z', got {discrete!r}")
    check_stabilizable_detectable(g)
    nrm0 = normalize_plant(g, bilinear=g.dt > 0, orthonormal=False)
    regular = _is_regular(g, nrm0.g, g.dt > 0)
    if regular:
        c, bracket = _regular_scale(g)
    else:  # the ε-regularised plant's coarse bracket (1 when it has none)
        c_regularised, bracket = regularised_scale(g), None
        c = 1.0 if c_regularised is None else c_regularised
    # a singular plant's Riccati-type bound: the relaxation of its singular side (once per plant)
    relaxed = None if regular else relaxation_bound(
        normalize_plant(g, bilinear=True, orthonormal=True, gamma_scale=c).g)
    # the frequency-domain bounds are the plant's, whatever the split or the state coordinates:
    # evaluated once, in the first split's normalised plant
    g_c = normalize_plant(g, bilinear=g.dt > 0 and discrete == "bilinear", orthonormal=False, gamma_scale=c).g
    parrott = pointwise_parrott_bound(g_c)
    # inside the unstable region only where no Riccati test bounds the optimum: a singular plant
    region = unstable_region_bound(g_c) if bracket is None or bracket.lower is None else (0.0, None, "none")
    # a singular plant's controller from Riccati equations alone (the ε-regularised plant's central
    # controller), once per plant: the incumbent each split's reconstruction has to beat
    incumbent = None
    if not regular and gamma is None:
        incumbent = regularised_incumbent(g, P_ss, scale=c_regularised)  # its first coarse bracket is c's
    best, tries, solves = None, [], []
    reason = "first split"
    for split in retry_splits(g.nx):
        res = _lmi_hinf_split(P_ss, g, solver=solver, solver_opts=solver_opts, gamma=gamma, gap_tol=gap_tol,
                              t0=t0, discrete=discrete, regular=regular, c=c, bracket=bracket, relaxed=relaxed,
                              parrott=parrott, region=region, split=split, incumbent=incumbent)
        solves += res.info["solves"]
        tries.append({"split": split, "gamma": res.gamma, "status": res.status, "reason": reason})
        if best is None or certified_better(res.certificate.passed, res.gamma, best.certificate.passed, best.gamma):
            best = res
        reason = _retry_reason(best)
        if reason is None:
            break
    best.info["splits"] = tries
    if incumbent is not None:
        best.info["regularised"] = incumbent.tries
    best.info["solves"] = solves
    best.info["solver_seconds"] = float(sum(r.solver_seconds for r in solves if np.isfinite(r.solver_seconds)))
    # the time of the whole synthesis, every split included (the kept result was built earlier)
    return dataclasses.replace(best, seconds=time.perf_counter() - t0)


def _retry_reason(res: SynthesisResult) -> str | None:
    """Why another performance split is worth solving, or ``None``.  Only numerics justify one: no
    certified controller, no point from the elimination LMI, or a certified γ that misses the
    elimination LMI's own γ by more than ``gap_tol`` of the larger of that γ and the γ unit ``c``
    (the reconstruction lost accuracy).  A weak
    lower bound never does: re-solving cannot improve a bound."""
    if res.status in (OPTIMAL, INFEASIBLE):
        return None
    if res.K is None or not res.certificate.passed:
        return "no certified controller at this split"
    level = res.info.get("gamma_elimination", np.nan)
    if not np.isfinite(level):
        return "no point from the elimination LMI"
    # relative to γ, and to the unit c the LMIs are solved in where γ is far below it (an optimum
    # near 0, which no split can resolve better than the solve's own accuracy in that unit)
    slack = res.gap_tol * max(level, res.info.get("gamma_scale", 0.0))
    if res.gamma > level + slack:
        return (f"the certified γ {res.gamma:.10g} misses the elimination LMI's {level:.10g} by more than "
                f"gap_tol = {res.gap_tol:g} of max(γ, the γ unit {res.info.get('gamma_scale', 0.0):.6g})")
    return None


# the first pass's (R, S) are used as they are when balancing them would change coordinates by less
_BALANCE_WORTHWHILE = 10.0


def _lmi_hinf_split(P_ss, g: GeneralizedPlant, *, solver, solver_opts, gamma, gap_tol, t0, discrete, regular, c,
                    bracket, relaxed, parrott, region, split,
                    incumbent: RegularisedIncumbent | None = None) -> SynthesisResult:
    bilinear = g.dt > 0 and discrete == "bilinear"
    nrm1 = normalize_plant(g, bilinear=bilinear, orthonormal=False, gamma_scale=c, split=split)
    info: dict = {"regular": regular, "gamma_scale": c, "split": split, "passes": []}
    solves: list = []
    # where R and S spread widely the first pass only places the balancing coordinates, and a point
    # to 1e-3 serves when the structured method stops short there; where they do not, it is the
    # answer, so it is asked for the full accuracy
    first_opts = structured_options(solver, solver_opts, {"tol_loose": 1e-3})
    first = solve_elimination(nrm1.g, solver, first_opts, purpose="γ minimisation in the normalised plant's coordinates")
    solves.append(first.record)
    info["passes"].append({"gamma": first.gamma * c, "record": first.record})
    best_pass, nrm = first, nrm1
    T = balancing_transform(first.R, first.S) if first.R is not None else None
    cond_T = float(np.linalg.cond(T)) if T is not None else np.nan
    if T is not None and (cond_T > _BALANCE_WORTHWHILE or first.record.status != "optimal"):
        nrm2 = nrm1.transformed(T)
        why = (f"R and S spread over cond(T) = {cond_T:.1e}" if cond_T > _BALANCE_WORTHWHILE
               else f"first pass {first.record.status}")
        second = solve_elimination(nrm2.g, solver, solver_opts,
                                   purpose=f"γ minimisation in coordinates balancing R and S ({why})")
        solves.append(second.record)
        info["passes"].append({"gamma": second.gamma * c, "record": second.record, "cond_T": cond_T})
        if second.record.has_point and (not first.record.has_point or second.gamma <= first.gamma * (1 + 1e-9)):
            best_pass, nrm = second, nrm2
    info["solves"] = solves
    dual = evaluate_dual(best_pass.lmi, best_pass.Z1, best_pass.Z2, best_pass.W12) if best_pass.record.has_point else None
    lb = _lower_bound(bracket, relaxed, dual, parrott, region, c, nrm.g.dt > 0)
    info["gamma_elimination"] = best_pass.gamma * c
    info["discrete_form"] = ("bilinear" if bilinear else "z") if g.dt > 0 else None
    if g.dt > 0 and not bilinear:  # the SGC stage in the bilinear coordinate, same states
        nrm = normalize_plant(g, bilinear=True, orthonormal=False, gamma_scale=c, T=nrm.T, split=split)
    v = lmi_variables(nrm.g, bilinear_alpha=nrm.bilinear_alpha)
    common = dict(lower_bound=lb, method="lmi", norm="hinf", gap_tol=gap_tol, gamma_target=gamma)
    setup = LmiSetup(P_ss, g, nrm, v, solver, solver_opts, gap_tol, lb, info)
    if gamma is not None and gamma < lb.value:
        cert = Certificate((Check("requested gamma above the proven lower bound", False, value=gamma, bound=lb.value,
                                  detail=f"no controller achieves gamma <= {gamma:g}: {lb}"),))
        return make_result(K=None, gamma=np.inf, closed_loop=None, certificate=cert, failure=INFEASIBLE,
                           seconds=time.perf_counter() - t0, info=info, variables=v, setup=setup, **common)
    target = lb.value * (1 + 0.1 * gap_tol)
    lmi_c = best_pass.lmi if bilinear or g.dt == 0 else elimination_lmi(nrm.g)
    inc = incumbent.controller if incumbent is not None else None
    if inc is not None and inc.passed and (not best_pass.record.has_point or inc.achieved <= target):
        # the incumbent is the answer: it meets the target the level search stops at, or the
        # elimination LMI gave no point to reconstruct from
        search, attempts = LevelSearch(target=target), []
        _offer_incumbent(search, attempts, incumbent)
        return _finish(search, attempts, to_cvxpy(elimination_program(lmi_c)).problem, common, info, v, setup, t0,
                       incumbent)
    if not best_pass.record.has_point and gamma is None:
        cert = Certificate((Check("elimination LMI solved", False, detail=f"{best_pass.record.status}: {best_pass.record.message}"),))
        return make_result(K=None, gamma=np.inf, closed_loop=None, certificate=cert, seconds=time.perf_counter() - t0,
                           info=info, variables=v, setup=setup, **common)
    base = best_pass.gamma if gamma is None else gamma / c
    levels = [base * (1 + b) for b in _BACKOFFS] if gamma is None else [gamma / c]
    scale = max(1.0, float(np.max(np.abs(best_pass.R))), float(np.max(np.abs(best_pass.S)))) \
        if best_pass.R is not None else 1e3
    search, attempts, prob, own = _controller_elimination(nrm, lmi_c, P_ss, g, levels, solver, solver_opts, scale,
                                                          target, solves,
                                                          path=best_pass.path if lmi_c is best_pass.lmi else (),
                                                          incumbent=incumbent)
    if not own and nrm.g.nx <= _SGC_MAX_ORDER:
        # the SGC LMI at the same levels as a second route (small plants: cheap, and it needs no
        # strictly feasible elimination point); also with an incumbent, which it may beat
        search2, attempts2, prob2 = _controller(nrm, v, P_ss, g, levels, (), solver, solver_opts, scale, (),
                                                target=target, solves=solves,
                                                why="no certified controller from the elimination solutions")
        attempts += attempts2
        if search2.best is not None and (search.best is None or certified_better(
                search2.best.passed, search2.best.achieved, search.best.passed, search.best.achieved)):
            search, prob = search2, prob2
    return _finish(search, attempts, prob, common, info, v, setup, t0, incumbent)


def _constrained(setup: LmiSetup, constraints: tuple, *, gamma=None, backoff=None) -> SynthesisResult:
    """Re-solve with user constraints on ``setup.variables``: the SGC LMI minimised over γ with
    them, then the controller at the back-off levels; pole regions among the constraints are
    checked in the certificate, and a region that a fixed mode violates is infeasible.  The lower
    bound of the unconstrained problem stays a proven bound of the constrained one."""
    import cvxpy as cp

    t0 = time.perf_counter()
    v, nrm, c = setup.variables, setup.nrm, setup.nrm.gamma_scale
    regions = tuple(x for x in constraints if isinstance(x, PoleRegion))
    extra = [con for x in constraints for con in (x if isinstance(x, PoleRegion) else (x,))]
    info: dict = {"constraints": len(extra), "unconstrained": setup.info}
    common = dict(lower_bound=setup.lower_bound, method="lmi", norm="hinf", gap_tol=setup.gap_tol,
                  gamma_target=gamma)
    fm = fixed_modes(setup.g)
    for reg in regions:
        if fm.size:
            inside, detail = reg.contains(fm)
            if not inside:
                cert = Certificate((Check(f"fixed modes in {reg.name}", False,
                                          detail=f"modes no controller moves: {np.round(fm, 8).tolist()}; {detail}"),))
                return make_result(K=None, gamma=np.inf, closed_loop=None, certificate=cert, failure=INFEASIBLE,
                                   seconds=time.perf_counter() - t0, info=info, variables=v, setup=setup, **common)
    if gamma is None:
        prob1 = cp.Problem(cp.Minimize(v.gamma), hinf_lmi_constraints(v) + extra)
        rec = solve_sdp(prob1, setup.solver, setup.solver_opts)
        info["stage1"] = rec
        if not rec.has_point:
            cert = Certificate((Check("constrained LMI solved", False, detail=f"{rec.status}: {rec.message}"),))
            failure = INFEASIBLE if rec.status == "infeasible" else ""
            return make_result(K=None, gamma=np.inf, closed_loop=None, certificate=cert, failure=failure,
                               seconds=time.perf_counter() - t0, info=info, problem=prob1, variables=v, setup=setup,
                               **common)
        base = float(v.gamma.value)
        info["gamma_lmi"] = base * c
        scale = max(1.0, float(np.max(np.abs(v.X.value))), float(np.max(np.abs(v.Y.value))))
        bos = (backoff,) if backoff is not None else _BACKOFFS
        levels = [base * (1 + b) for b in bos]
        # the minimiser itself first: on a thin constrained set the back-off solves can all fail
        search = LevelSearch(target=setup.lower_bound.value)
        attempts = [{"gamma": base * c, "status": "stage 1 point"}]
        _offer_point(nrm, v, setup.P_ss, setup.g, regions, search, base, attempts[0])
    else:
        levels, scale, search, attempts = [gamma / c], 1e3, None, None
    search, attempts, prob = _controller(nrm, v, setup.P_ss, setup.g, levels, extra, setup.solver,
                                         setup.solver_opts, scale, regions, target=setup.lower_bound.value,
                                         search=search, attempts=attempts)
    return _finish(search, attempts, prob, common, info, v, setup, t0)
