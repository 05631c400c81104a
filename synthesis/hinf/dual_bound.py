"""A proven lower bound on the H∞ optimum from a dual-feasible point of the elimination LMIs.

:func:`evaluate_dual` turns any candidate ``(Z1, Z2, W12)`` — the multipliers a solver returns with
the primal, or the solution of :func:`dual_problem` — into a bound that holds in floating point:
``Z1``, ``Z2`` are projected onto the PSD cone and normalised to ``⟨Z1, G1⟩ + ⟨Z2, G2⟩ = 1``
exactly, the diagonal blocks of ``W`` are *rebuilt* from them through the adjoint maps (so the
equality constraints of the dual hold by construction, not to the solver's tolerance), the
coupling block ``W12`` is shrunk, if needed, until ``W ⪰ 0`` is verified by its smallest
eigenvalue, and weak duality (see :mod:`synthesis.hinf.elimination`) gives the bound, less a
rounding allowance.

A solver's multipliers sit on the boundary of the dual cone, where the rebuilt ``W`` is singular
up to rounding; :func:`dual_problem` therefore asks for ``W ⪰ δ I`` — a margin that survives the
rebuild — at the price of a bound lower by about ``δ (tr R + tr S)`` of an optimal primal point.
Such a point exists when the primal optimal set is bounded (the optimum is attained); otherwise
the margin problem is infeasible and no bound is claimed.
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from ..sdp import SolveRecord, solve_sdp
from .elimination import EliminationLmi

__all__ = ["DualPoint", "evaluate_dual", "dual_problem", "dual_lower_bound"]

_EPS = np.finfo(float).eps


@dataclass(frozen=True)
class DualPoint:
    """A verified dual-feasible point: ``value`` is the lower bound it proves (in the units of the
    LMI it belongs to), ``min_eig_W`` the smallest eigenvalue of the rebuilt ``W`` (≥ 0),
    ``shrink`` the factor applied to ``W12``, ``allowance`` the rounding allowance subtracted."""

    value: float
    min_eig_W: float
    shrink: float
    allowance: float

    def __str__(self) -> str:
        return (f"dual point with λmin(W) = {self.min_eig_W:.2e}, W12 shrunk by {self.shrink:.6g}, "
                f"rounding allowance {self.allowance:.1e}")


def _psd_part(Z: np.ndarray) -> np.ndarray:
    Z = (Z + Z.T) / 2
    w, V = np.linalg.eigh(Z)
    return (V * np.maximum(w, 0.0)) @ V.T


def evaluate_dual(lmi: EliminationLmi, Z1: np.ndarray, Z2: np.ndarray, W12: np.ndarray) -> DualPoint | None:
    """The bound proven by ``(Z1, Z2, W12)`` (see the module docstring), or ``None`` if no
    shrinking of ``W12`` makes the rebuilt ``W`` positive semidefinite."""
    if Z1 is None or Z2 is None or W12 is None:
        return None
    Z = [_psd_part(np.asarray(Z1, float)), _psd_part(np.asarray(Z2, float))]
    s = sum(float(np.sum(Z[k] * lmi.gamma_weight(k))) for k in (0, 1))
    if not (np.isfinite(s) and s > 0):
        return None
    Z = [Zk / s for Zk in Z]
    W12 = np.asarray(W12, float) / s
    W11, W22 = lmi.adjoint(0, Z[0]), lmi.adjoint(1, Z[1])
    W11, W22 = (W11 + W11.T) / 2, (W22 + W22.T) / 2
    n = lmi.n
    scale = max(float(np.linalg.norm(W11, 2)), float(np.linalg.norm(W22, 2)), 1e-300)
    tol = 100 * 2 * n * _EPS * scale
    e11, e22 = np.linalg.eigvalsh(W11)[0], np.linalg.eigvalsh(W22)[0]
    if e11 <= tol or e22 <= tol:
        return None
    # largest θ with [[W11, θ W12], [θ W12ᵀ, W22]] ⪰ 0 is 1/σ̄(W11^{-1/2} W12 W22^{-1/2})
    def isqrt(M):
        w, V = np.linalg.eigh(M)
        return (V / np.sqrt(w)) @ V.T
    sig = float(np.linalg.norm(isqrt(W11) @ W12 @ isqrt(W22), 2))
    theta = 1.0 if sig < 1 - 1e-9 else (1 - 1e-9) / sig
    W = np.block([[W11, theta * W12], [theta * W12.T, W22]])
    lmin = float(np.linalg.eigvalsh(W)[0])
    if lmin <= tol:
        return None
    terms = [float(np.sum(Z[k] * lmi.constant(k))) for k in (0, 1)] + [-2 * theta * float(np.trace(W12))]
    allowance = 100 * sum(Zk.size for Zk in Z) * _EPS * sum(abs(t) for t in terms)
    return DualPoint(value=sum(terms) - allowance, min_eig_W=lmin, shrink=theta, allowance=allowance)


def dual_problem(lmi: EliminationLmi, delta: float):
    """The dual of the γ-minimisation with the margins ``W ⪰ δ I``, ``Z1, Z2 ⪰ δ I``: variables ``(Z1, Z2, W12)``;
    returns ``(problem, (Z1, Z2, W12))``."""
    k1, k2 = lmi.sizes()
    n = lmi.n
    Z1 = cp.Variable((k1, k1), symmetric=True, name="Z1")
    Z2 = cp.Variable((k2, k2), symmetric=True, name="Z2")
    W12 = cp.Variable((n, n), name="W12")
    W = cp.bmat([[lmi.adjoint(0, Z1), W12], [W12.T, lmi.adjoint(1, Z2)]])
    # the margin on Z as well: the returned Z is then PSD without a projection that would move W
    cons = [(W + W.T) / 2 >> delta * np.eye(2 * n), Z1 >> delta * np.eye(k1), Z2 >> delta * np.eye(k2),
            cp.trace(lmi.gamma_weight(0) @ Z1) + cp.trace(lmi.gamma_weight(1) @ Z2) == 1]
    obj = cp.trace(lmi.constant(0) @ Z1) + cp.trace(lmi.constant(1) @ Z2) - 2 * cp.trace(W12)
    return cp.Problem(cp.Maximize(obj), cons), (Z1, Z2, W12)


def dual_lower_bound(lmi: EliminationLmi, solver=None, solver_opts=None,
                     deltas=(1e-7, 1e-9)) -> tuple[DualPoint | None, list[SolveRecord]]:
    """Solve :func:`dual_problem` for each margin in ``deltas`` (in the units of the normalised
    problem) and return the best verified point, with the solve records."""
    best, records = None, []
    for delta in deltas:
        prob, (Z1, Z2, W12) = dual_problem(lmi, delta)
        rec = solve_sdp(prob, solver, solver_opts)
        records.append(rec)
        if not rec.has_point:
            continue
        pt = evaluate_dual(lmi, Z1.value, Z2.value, W12.value)
        if pt is not None and (best is None or pt.value > best.value):
            best = pt
    return best, records
