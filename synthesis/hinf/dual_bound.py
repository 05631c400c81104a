"""A proven lower bound on the H∞ optimum from a dual-feasible point of the elimination LMIs.

:func:`evaluate_dual` turns a candidate ``(Z1, Z2, W12)`` — the multipliers the solver returns with
the primal — into a bound that holds in floating point:
``Z1``, ``Z2`` are projected onto the PSD cone and normalised to ``⟨Z1, G1⟩ + ⟨Z2, G2⟩ = 1``
exactly, the diagonal blocks of ``W`` are *rebuilt* from them through the adjoint maps (so the
equality constraints of the dual hold by construction, not to the solver's tolerance), the
coupling block ``W12`` is shrunk, if needed, until ``W ⪰ 0`` is verified by its smallest
eigenvalue, and weak duality (see :mod:`synthesis.hinf.elimination`) gives the bound, less a
rounding allowance.

A solver's multipliers sit on the boundary of the dual cone, where the rebuilt ``W`` can be
singular up to rounding; then no bound is claimed.  That is the common case when the primal optimal
set is unbounded (an infimum approached by growing ``R`` or ``S``): the dual then has no strictly
feasible point at all, and a floating-point proof of its feasibility is out of reach (a dual with
a margin ``W ⪰ δ I`` is then infeasible: on the COMPleib plants the solvers report exactly that).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .elimination import EliminationLmi

__all__ = ["DualPoint", "evaluate_dual"]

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
