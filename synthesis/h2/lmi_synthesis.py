"""H2 synthesis by LMIs (Scherer, Gahinet & Chilali 1997, §4), with a proven lower bound.

The plant is normalised (:func:`synthesis.fullorder.normalize.normalize_plant`: no bilinear map, which does
not preserve H2 norms; discrete plants are posed in the δ-operator form ``Aδ = (A − I)/Ts``,
``Bδ = B/Ts`` first — its matrices tend to the continuous ones as Ts → 0 instead of to ``I`` and 0
— and in the shift form if that fails), with the norm scaled to about 1 by the closed-form optimum
(of the ε-regularised plant when the plant is singular).  ``ν = tr W`` is minimised; the
controller comes from a second solve at ``ν (1 + b)`` that keeps ``X`` and ``Y`` small (so that
``I − XY`` is well conditioned for SGC eq. (2.12)), with ``b`` raised only while no certified
controller appears.  When the first pass ends near ``ν = 0`` — where ‖T‖2 = √ν turns a solver
tolerance of 10⁻⁸ into 10⁻⁴ — the norm is rescaled by that first value and the LMI solved again.
The lower bound is the closed-form optimum of :mod:`synthesis.h2.optimum` on regular plants.
"""

from __future__ import annotations

import itertools
import time

import cvxpy as cp
import numpy as np

from ..core.numerics import EPS

from ..fullorder.assumptions import AssumptionError, check_rank_conditions, check_stabilizable_detectable
from ..core.certificate import Certificate, Check
from ..core.candidates import LevelSearch, certify_normalized
from ..fullorder.sgc import LmiVariables, lmi_variables, reconstruct_controller, sym
from ..lti import GeneralizedPlant, ss_from_matrices
from ..fullorder.normalize import DATA_SCALE, NormalizedPlant, normalize_plant, retry_splits
from ..fullorder.regularise import regularised_plant
from ..core.result import LowerBound, SynthesisResult, certified_better, make_result
from ..core.solve import solve_sdp
from .optimum import h2_optimum

__all__ = ["h2_lmi_constraints", "lmi_h2", "h2_lower_bound"]

_BACKOFFS = (1e-7, 1e-6, 1e-5, 1e-4, 1e-3)
_REGULARISATION = 1e-3


def h2_lmi_constraints(v: LmiVariables, discrete: bool, W: cp.Variable) -> list:
    """H2 synthesis LMIs in the SGC variables; ``trace(W) < ν`` then gives ‖T_zw‖2² < ν.

    Continuous (SGC eq. (4.2)): ``[[𝒜+𝒜', ℬ], [ℬ', -I]] ≺ 0``, ``[[𝒳, 𝒞'], [𝒞, W]] ≻ 0``, ``𝒟 = 0``.
    Discrete, shift form (controllability-Gramian form): ``[[𝒳, 𝒜, ℬ], [𝒜', 𝒳, 0], [ℬ', 0, I]] ≻ 0``
    and ``[[W, 𝒞, 𝒟], [𝒞', 𝒳, 0], [𝒟', 0, I]] ≻ 0``.
    Discrete, δ form (``v.delta_ts = Ts``; the Gramian scaled by 1/Ts, which keeps it O(1) as
    Ts → 0): ``Aδ S + S Aδ' + Ts Aδ S Aδ' + Bδ Bδ' ≺ 0`` and ``‖T‖2² = Ts tr(C S C') + tr(D D')``, i.e.
    ``[[𝒜+𝒜', √Ts 𝒜, ℬ], [√Ts 𝒜', -𝒳, 0], [ℬ', 0, -I]] ≺ 0`` and
    ``[[W, √Ts 𝒞, 𝒟], [√Ts 𝒞', 𝒳, 0], [𝒟', 0, I]] ≻ 0``.
    """
    n2 = v.Xcl.shape[0]
    nw = v.Bcl.shape[1]
    Z = np.zeros((n2, nw))
    if v.delta_ts is not None:
        r = np.sqrt(v.delta_ts)
        return [
            sym(cp.bmat([[v.Acl + v.Acl.T, r * v.Acl, v.Bcl], [r * v.Acl.T, -v.Xcl, Z],
                         [v.Bcl.T, Z.T, -np.eye(nw)]])) << 0,
            sym(cp.bmat([[W, r * v.Ccl, v.Dcl], [r * v.Ccl.T, v.Xcl, Z], [v.Dcl.T, Z.T, np.eye(nw)]])) >> 0,
        ]
    if not discrete:
        cons = [
            sym(cp.bmat([[v.Acl + v.Acl.T, v.Bcl], [v.Bcl.T, -np.eye(nw)]])) << 0,
            sym(cp.bmat([[v.Xcl, v.Ccl.T], [v.Ccl, W]])) >> 0,
        ]
        if isinstance(v.Dcl, cp.Expression):
            cons.append(v.Dcl == 0)
        elif np.any(v.Dcl):
            raise AssumptionError("continuous H2 needs D11 + D12 Dk D21 = 0, impossible with a strictly proper K")
        return cons
    return [
        sym(cp.bmat([[v.Xcl, v.Acl, v.Bcl], [v.Acl.T, v.Xcl, Z], [v.Bcl.T, Z.T, np.eye(nw)]])) >> 0,
        sym(cp.bmat([[W, v.Ccl, v.Dcl], [v.Ccl.T, v.Xcl, Z], [v.Dcl.T, Z.T, np.eye(nw)]])) >> 0,
    ]



def _delta_form(g: GeneralizedPlant) -> GeneralizedPlant:
    dt = g.dt
    return g.replace(A=(g.A - np.eye(g.nx)) / dt, B1=g.B1 / dt, B2=g.B2 / dt, dt=0.0)


def h2_lower_bound(g: GeneralizedPlant) -> tuple[LowerBound, float]:
    """``(proven lower bound, γ-normalisation)`` for ``g``: the closed-form optimum when ``g`` is
    regular (it is then the bound), else that of the ε-regularised plant (only the normalisation)."""
    nrm = normalize_plant(g, orthonormal=True, gamma_scale=DATA_SCALE)
    gn, c0 = nrm.g, nrm.gamma_scale
    try:
        check_rank_conditions(gn)
        regular = True
    except AssumptionError:
        regular = False
    if regular and (g.dt > 0 or not np.any(gn.D11)):
        try:
            opt = h2_optimum(gn)
        except (np.linalg.LinAlgError, ValueError):
            opt = None
        if opt is not None and opt.residual < 1e-6:
            val = opt.value * c0 * (1 - 10 * opt.residual)
            return (LowerBound(val, "h2 riccati", detail=f"{opt} (normalisation {c0:.6g})", evidence=opt),
                    max(opt.value * c0, 1e-300))
    try:
        gr = normalize_plant(regularised_plant(gn, _REGULARISATION), orthonormal=True, gamma_scale=DATA_SCALE)
        scale = h2_optimum(gr.g).value * gr.gamma_scale * c0
    except (np.linalg.LinAlgError, ValueError):
        scale = c0
    return LowerBound(0.0, "none", detail="singular plant: no closed-form optimum"), scale if scale > 0 else 1.0


def _map_delta(K, dt: float):
    """A controller of the δ-form plant as one of the shift form: ``A = I + Ts Aδ``, ``B = Ts Bδ``."""
    A, B, C, D = (np.asarray(M, float) for M in (K.A, K.B, K.C, K.D))
    return ss_from_matrices(np.eye(A.shape[0]) + dt * A, dt * B, C, D, dt)


def _solve_once(P_ss, g, nrm: NormalizedPlant, delta: bool, solver, solver_opts, gap_tol, lb, extra=()):
    """One pass on the normalised plant ``nrm.g`` (already in δ form when ``delta``): minimise ν,
    then certified controllers at ν (1 + b).  Returns (search, ‖·‖ at ν, info, problem, variables)."""
    disc = g.dt > 0
    gs = nrm.g
    v = lmi_variables(gs, domain="delta" if delta else ("z" if disc else "s"), delta_ts=g.dt if delta else None)
    W = cp.Variable((gs.nz, gs.nz), symmetric=True, name="W")
    cons = h2_lmi_constraints(v, disc and not delta, W) + list(extra)
    prob1 = cp.Problem(cp.Minimize(cp.trace(W)), cons)
    rec1 = solve_sdp(prob1, solver, solver_opts)
    info = {"form": "delta" if delta else ("shift" if disc else "continuous"), "stage1": rec1}
    if not rec1.has_point:
        return LevelSearch(), np.nan, info, prob1, v
    nu1 = max(float(np.trace(W.value)), 0.0)
    c = nrm.gamma_scale
    search, attempts = LevelSearch(target=lb.value * (1 + 0.1 * gap_tol)), []

    def offer(level: float, entry: dict) -> None:
        Dh = v.Dhat.value
        if not disc:
            # continuous H2 needs D11 + D12 Dk D21 = 0 exactly: remove the solver's residue
            Dh = Dh - np.linalg.pinv(gs.D12) @ (gs.D11 + gs.D12 @ Dh @ gs.D21) @ np.linalg.pinv(gs.D21)
        try:
            Ks, rinfo = reconstruct_controller(gs, v.X.value, v.Y.value, v.Ahat.value, v.Bhat.value, v.Chat.value, Dh)
        except np.linalg.LinAlgError as exc:
            entry["reconstruction"] = str(exc)
            return
        cands = certify_normalized(nrm, Ks, P_ss, g, "h2", residualize=False,
                                   back=(lambda K: _map_delta(K, g.dt)) if delta else None)
        entry.update(rinfo, candidates=[(cd.label, cd.achieved, cd.passed) for cd in cands])
        search.offer(cands, np.sqrt(level) * c)

    # the minimiser itself first (no extra solve); the well-conditioned re-solves only if needed
    attempts.append({"nu": nu1, "status": "stage 1 point"})
    offer(nu1, attempts[-1])
    bound = cp.Parameter(nonneg=True, name="nu_level")
    prob2 = cp.Problem(cp.Minimize(cp.trace(v.X) + cp.trace(v.Y)), cons + [cp.trace(W) <= bound])
    for b in _BACKOFFS:
        if search.done:
            break
        bound.value = nu1 * (1 + b) + 1e-14
        rec = solve_sdp(prob2, solver, solver_opts, accurate=False)
        entry = {"nu": bound.value, "status": rec.status}
        attempts.append(entry)
        if rec.has_point:
            offer(bound.value, entry)
    info["controller_attempts"] = attempts
    return search, np.sqrt(nu1) * c, info, prob2, v


def lmi_h2(P_ss, g: GeneralizedPlant, *, solver, solver_opts, gap_tol: float, t0: float) -> SynthesisResult:
    """H2 synthesis by LMIs (see the module docstring)."""
    check_stabilizable_detectable(g)
    disc = g.dt > 0
    if not disc and np.any(g.D11):
        # D11 + D12 Dk D21 = 0 has a solution iff D11 lies in range(D12) from the left and in the row
        # space of D21 from the right: D11 = D12 D12⁺ D11 D21⁺ D21 (to rounding)
        rest = g.D11 - g.D12 @ np.linalg.pinv(g.D12) @ g.D11 @ np.linalg.pinv(g.D21) @ g.D21
        D = np.block([[g.D11, g.D12], [g.D21, np.zeros((g.ny, g.nu))]])
        if np.linalg.norm(rest, 2) > 100 * max(D.shape) * EPS * np.linalg.norm(D, 2):
            raise AssumptionError("no finite H2 norm: D11 != 0 cannot be cancelled by D12 Dk D21 "
                                  f"(the part of D11 outside range(D12) × rowspace(D21) has norm "
                                  f"{np.linalg.norm(rest, 2):.3g}); every controller leaves a feedthrough "
                                  "from w to z, and the continuous H2 norm of such a loop is infinite")
    lb, c = h2_lower_bound(g)
    best, info_all = None, {"passes": []}
    forms = (True, False) if disc else (False,)
    def proven(best) -> bool:
        return best is not None and best[0].passed and best[0].achieved <= lb.value * (1 + gap_tol)

    # other performance splits while not proven optimal; the shift form only when the δ form gave
    # no certified controller
    for delta, split in itertools.product(forms, retry_splits(g.nx)):
        if proven(best) or (split == 1.0 and best is not None and best[0].passed):
            break
        scale = c
        # the δ form is balanced as such: TB01ID on the shift form (A ≈ I, B ~ Ts) would not scale it
        src = _delta_form(g) if delta else g
        for _ in range(2):
            nrm = normalize_plant(src, orthonormal=False, gamma_scale=scale, split=split)
            search, gam1, info, prob, v = _solve_once(P_ss, g, nrm, delta, solver, solver_opts, gap_tol, lb)
            info.update(split=split)
            info_all["passes"].append(info)
            cand = search.best
            if cand is not None and (best is None or certified_better(cand.passed, cand.achieved, best[0].passed, best[0].achieved)):
                best = (cand, search.level, prob, v)
            # near ν = 0 the norm √ν carries the solver's absolute tolerance: rescale by the first value
            if not (np.isfinite(gam1) and 0 < gam1 < 1e-3 * scale):
                break
            scale = gam1
    seconds = time.perf_counter() - t0
    common = dict(lower_bound=lb, method="lmi", norm="h2", gap_tol=gap_tol, info=info_all)
    if best is None:
        cert = Certificate((Check("H2 LMI solved", False, detail="no pass produced a controller"),))
        return make_result(K=None, gamma=np.inf, closed_loop=None, certificate=cert, seconds=seconds, **common)
    cand, level, prob, v = best
    return make_result(K=cand.K, gamma=cand.achieved, closed_loop=cand.closed_loop, certificate=cand.certificate,
                       gamma_solver=level, seconds=seconds, problem=prob, variables=v, **common)
