"""Where Q designs are evaluated: transfer functions at complex points and the design grid (the
default one, or a user's under the rule of :func:`synthesis.lti.validate_omega`; the certificate's
grid is :func:`synthesis.lti.dense_grid` of it)."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..lti import validate_omega


def eval_points(A, B, C, D, lam) -> np.ndarray:
    """``C (λI - A)^{-1} B + D`` at the complex points ``lam``: ``(n_points, n_out, n_in)``."""
    lam = np.asarray(lam, complex).ravel()
    n = A.shape[0]
    if n == 0:
        return np.broadcast_to(D.astype(complex), (lam.size,) + D.shape).copy()
    H, Qm = sla.hessenberg(A, calc_q=True)
    X = np.linalg.solve(lam[:, None, None] * np.eye(n) - H[None], np.broadcast_to((Qm.T @ B).astype(complex), (lam.size, n, B.shape[1])))
    return (C @ Qm)[None] @ X + D[None]


def default_grid(poles: np.ndarray, dt: float) -> np.ndarray:
    """The default design grid (rad/s) for maps with the given ``poles``: discrete, 150 log-spaced
    points over the top three decades plus 100 linearly spaced ones up to π/dt; continuous, 200
    log-spaced points from a hundredth of the slowest to a hundred times the fastest pole."""
    if dt > 0:
        # log spacing for the low band plus linear spacing up to Nyquist, where FIR/GOBF
        # responses oscillate on a linear frequency scale.
        wn = np.pi / dt
        return np.unique(np.r_[np.geomspace(wn * 1e-3, wn, 150), np.linspace(wn / 100, wn, 100)])
    m = np.abs(poles[np.abs(poles) > 0]) if poles.size else np.array([1.0])
    return np.geomspace(max(m.min(), 1e-6) / 100, m.max() * 100, 200)


def design_grid(omega, dt: float) -> np.ndarray:
    """A user's design grid (rad/s): at least two real, finite, non-negative, strictly increasing
    frequencies, below the Nyquist frequency ``π/dt`` for a discrete plant; ``ValueError`` otherwise."""
    return validate_omega(omega, dt, "QDesign omega", min_points=2)
