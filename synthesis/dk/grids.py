"""Frequency grids of the D-K iteration: the dense check grid and the decades beyond the design band."""

from __future__ import annotations

import numpy as np


def check_grid(omega, factor: int = 10) -> np.ndarray:
    """A grid ``factor`` times denser than ``omega`` that contains every point of it (geometric
    interpolation between neighbours; linear where ``omega`` starts at 0)."""
    omega = np.asarray(omega, float)
    if factor < 1 or int(factor) != factor:
        raise ValueError(f"check factor must be a positive integer, got {factor}")
    t = np.arange(factor) / factor
    a, b = omega[:-1], omega[1:]
    with np.errstate(divide="ignore"):
        geo = (a > 0)[:, None]
        seg = np.where(geo, a[:, None] * (b / np.where(a > 0, a, 1))[:, None] ** t[None],
                       a[:, None] + (b - a)[:, None] * t[None])
    return np.r_[seg.ravel(), omega[-1]]


def outside_band(omega: np.ndarray, dt: float, n: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """``n`` log-spaced frequencies in the decade below and above the grid (discrete: below Nyquist)."""
    lo = omega[0] * np.logspace(-1, 0, n, endpoint=False) if omega[0] > 0 else np.zeros(0)
    hi = omega[-1] * np.logspace(0, 1, n + 1)[1:]
    if dt > 0:
        hi = hi[hi * dt < np.pi * (1 - 1e-9)]
    return lo, hi
