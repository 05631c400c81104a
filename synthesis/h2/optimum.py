"""The H2 optimum of a regular plant in closed form: two Riccati equations and two traces.

Completing the square with the control Riccati solution ``X`` and conditioning on the
measurements (certainty equivalence) splits the optimal cost into a full-information part and an
estimation part.

Continuous time (Zhou, Doyle & Glover 1996, Thm 14.7; ``D11 = 0``, ``R = D12ᵀD12``):

    X = Ric(A, B2, C1ᵀC1, R, C1ᵀD12),  F = −R⁻¹(B2ᵀX + D12ᵀC1),
    Y = Ric(Aᵀ, C2ᵀ, B1B1ᵀ, D21D21ᵀ, B1D21ᵀ),
    min ‖T_zw‖2² = tr(B1ᵀ X B1) + tr(R F Y Fᵀ).

Discrete time (shift operator, proper controllers): with the DARE solutions ``X`` (control) and
``Y`` (one-step predictor), ``R_x = D12ᵀD12 + B2ᵀXB2``, ``F = −R_x⁻¹(B2ᵀXA + D12ᵀC1)``,
``F0 = −R_x⁻¹(B2ᵀXB1 + D12ᵀD11)``, the optimal ``u_k`` is the conditional mean of
``F x_k + F0 w_k`` given ``y_0 … y_k``, whose error covariance is the update of
``Σ = blkdiag(Y, I)`` by ``y_k = [C2, D21] [x_k; w_k]``:

    min ‖T_zw‖2² = tr(B1ᵀXB1 + D11ᵀD11 − F0ᵀR_xF0) + tr(R_x G Σ⁺ Gᵀ),   G = [F, F0],
    Σ⁺ = Σ − Σ Hᵀ (H Σ Hᵀ)⁻¹ H Σ,   H = [C2, D21].

The value is evidence of the optimum with the Riccati residuals attached (the lower bound of
``h2syn``); ``value`` is 0 for a problem whose optimum is 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..lti import GeneralizedPlant

__all__ = ["H2Optimum", "h2_optimum", "discrete_h2_controller"]


@dataclass(frozen=True)
class H2Optimum:
    """``value`` = min ‖T_zw‖2 of the plant; ``residual`` the larger relative residual of the two
    Riccati equations (their accuracy), ``X``, ``Y`` the solutions."""

    value: float
    residual: float
    X: np.ndarray
    Y: np.ndarray

    def __str__(self) -> str:
        return f"H2 optimum {self.value:.12g} from the two Riccati equations (relative residual {self.residual:.1e})"


def _care_residual(A, B, Q, R, S, X) -> float:
    K = np.linalg.solve(R, B.T @ X + S.T)
    res = A.T @ X + X @ A - (X @ B + S) @ K + Q
    scale = max(np.linalg.norm(A.T @ X, 1) * 2, np.linalg.norm(Q, 1), np.linalg.norm(X @ B @ K, 1), 1e-300)
    return float(np.linalg.norm(res, 1) / scale)


def _dare_residual(A, B, Q, R, S, X) -> float:
    M = R + B.T @ X @ B
    K = np.linalg.solve(M, B.T @ X @ A + S.T)
    res = A.T @ X @ A - X - (A.T @ X @ B + S) @ K + Q
    scale = max(np.linalg.norm(A.T @ X @ A, 1), np.linalg.norm(X, 1), np.linalg.norm(Q, 1), 1e-300)
    return float(np.linalg.norm(res, 1) / scale)


def h2_optimum(g: GeneralizedPlant) -> H2Optimum:
    """The closed-form H2 optimum of the regular plant ``g`` (``D22 = 0``; ``D12`` full column rank,
    ``D21`` full row rank; continuous plants need ``D11 = 0``).  Raises ``numpy.linalg.LinAlgError``
    when a Riccati equation has no stabilising solution."""
    A, B1, B2, C1, C2, D11, D12, D21 = g.A, g.B1, g.B2, g.C1, g.C2, g.D11, g.D12, g.D21
    R, V = D12.T @ D12, D21 @ D21.T
    if g.dt == 0:
        X = sla.solve_continuous_are(A, B2, C1.T @ C1, R, s=C1.T @ D12)
        Y = sla.solve_continuous_are(A.T, C2.T, B1 @ B1.T, V, s=B1 @ D21.T)
        F = -np.linalg.solve(R, B2.T @ X + D12.T @ C1)
        val = np.trace(B1.T @ X @ B1) + np.trace(R @ F @ Y @ F.T)
        res = max(_care_residual(A, B2, C1.T @ C1, R, C1.T @ D12, X),
                  _care_residual(A.T, C2.T, B1 @ B1.T, V, B1 @ D21.T, Y))
    else:
        X = sla.solve_discrete_are(A, B2, C1.T @ C1, R, s=C1.T @ D12)
        Y = sla.solve_discrete_are(A.T, C2.T, B1 @ B1.T, V, s=B1 @ D21.T)
        Rx = R + B2.T @ X @ B2
        F = -np.linalg.solve(Rx, B2.T @ X @ A + D12.T @ C1)
        F0 = -np.linalg.solve(Rx, B2.T @ X @ B1 + D12.T @ D11)
        Sig = sla.block_diag(Y, np.eye(g.nw))
        H = np.hstack([C2, D21])
        Sp = Sig - Sig @ H.T @ np.linalg.solve(H @ Sig @ H.T, H @ Sig)
        G = np.hstack([F, F0])
        val = np.trace(B1.T @ X @ B1 + D11.T @ D11 - F0.T @ Rx @ F0) + np.trace(Rx @ G @ Sp @ G.T)
        res = max(_dare_residual(A, B2, C1.T @ C1, R, C1.T @ D12, X),
                  _dare_residual(A.T, C2.T, B1 @ B1.T, V, B1 @ D21.T, Y))
    return H2Optimum(float(np.sqrt(max(val, 0.0))), res, X, Y)


def discrete_h2_controller(g: GeneralizedPlant):
    """The H2-optimal controller of the regular discrete plant ``g`` (``D22 = 0``), from the same two
    DAREs: a one-step predictor ``x̂`` whose innovation ``e = y − C2 x̂`` updates ``[x; w]``, and
    ``u = F x̂_{k|k} + F0 ŵ_{k|k}``, i.e. ``u = (F − M C2) x̂ + M y`` with
    ``M = (F Y C2ᵀ + F0 D21ᵀ) R_y⁻¹``, ``R_y = D21D21ᵀ + C2YC2ᵀ``, and
    ``x̂⁺ = (A + L C2 + B2 (F − M C2)) x̂ + (B2 M − L) y``, ``L = −(AYC2ᵀ + B1D21ᵀ) R_y⁻¹``.
    (SLICOT's SB10ED computes this controller; slycot does not wrap it.)  Returns
    ``(Ak, Bk, Ck, Dk)``."""
    A, B1, B2, C1, C2, D11, D12, D21 = g.A, g.B1, g.B2, g.C1, g.C2, g.D11, g.D12, g.D21
    R, V = D12.T @ D12, D21 @ D21.T
    X = sla.solve_discrete_are(A, B2, C1.T @ C1, R, s=C1.T @ D12)
    Y = sla.solve_discrete_are(A.T, C2.T, B1 @ B1.T, V, s=B1 @ D21.T)
    Rx = R + B2.T @ X @ B2
    F = -np.linalg.solve(Rx, B2.T @ X @ A + D12.T @ C1)
    F0 = -np.linalg.solve(Rx, B2.T @ X @ B1 + D12.T @ D11)
    Ry = V + C2 @ Y @ C2.T
    L = -np.linalg.solve(Ry.T, (A @ Y @ C2.T + B1 @ D21.T).T).T
    M = np.linalg.solve(Ry.T, (F @ Y @ C2.T + F0 @ D21.T).T).T
    return A + L @ C2 + B2 @ (F - M @ C2), B2 @ M - L, F - M @ C2, M
