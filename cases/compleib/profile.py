"""Performance profiles (Dolan & Moré, Math. Program. 91, 2002): the fraction of problems each solver
solves within a factor τ of the best solver on that problem."""

from __future__ import annotations

import numpy as np

__all__ = ["performance_ratios", "performance_profile", "plot_profiles"]


def performance_ratios(costs) -> np.ndarray:
    """``r[p, s] = c[p, s] / min_s c[p, s]`` (Dolan–Moré eq. (1)) for costs ``(n_problems, n_solvers)``
    (smaller is better, positive); a failure (``inf``/``nan``) has ratio ``inf``, and so has every
    solver on a problem that none solved."""
    c = np.asarray(costs, float)
    if c.ndim != 2:
        raise ValueError(f"costs must be (n_problems, n_solvers), got shape {c.shape}")
    c = np.where(np.isfinite(c), c, np.inf)
    if np.any(c <= 0):
        raise ValueError("costs must be positive (a zero cost has no ratio)")
    best = c.min(axis=1, keepdims=True)
    with np.errstate(invalid="ignore"):
        r = c / best
    return np.where(np.isfinite(best), r, np.inf)


def performance_profile(costs, taus) -> np.ndarray:
    """``ρ_s(τ) = |{p : r[p, s] ≤ τ}| / n_problems`` (Dolan–Moré eq. (2)) on the grid ``taus``;
    shape ``(len(taus), n_solvers)``."""
    r = performance_ratios(costs)
    taus = np.asarray(taus, float).ravel()
    return (r[None, :, :] <= taus[:, None, None]).mean(axis=1)


def plot_profiles(ax, costs, labels, *, excess: bool = False, title: str = "", xlabel: str | None = None) -> None:
    """Step plot of the profiles on ``ax``.  ``excess``: the x-axis is ``τ − 1`` on a log scale (for
    accuracy, where the interesting factors are 1 + 1e-8 … 1 + 1e-1); else ``τ`` on a log₂ scale."""
    r = performance_ratios(costs)
    finite = r[np.isfinite(r)]
    if excess:
        pos = finite[finite > 1] - 1
        lo = max(pos.min() / 2, 1e-12) if pos.size else 1e-8
        hi = max(pos.max() * 2, lo * 10) if pos.size else 1e-2
        x = np.geomspace(lo, hi, 400)
        taus = 1 + x
    else:
        hi = max(finite.max() * 1.2, 2.0) if finite.size else 2.0
        taus = x = np.geomspace(1.0, hi, 400)
    rho = performance_profile(costs, taus)
    for k, lab in enumerate(labels):
        ax.step(x, rho[:, k], where="post", label=lab)
    ax.set_xscale("log", base=10 if excess else 2)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel(xlabel or ("τ − 1 (relative excess over the best)" if excess else "τ (factor of the best)"))
    ax.set_ylabel("fraction of plants within τ")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
