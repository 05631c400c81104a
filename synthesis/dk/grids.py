"""Frequency grids of the D-K iteration: the dense check grid and the decades beyond the design band."""

from __future__ import annotations

import numpy as np

from ..lti import dense_grid


def check_grid(omega, factor: int = 10) -> np.ndarray:
    """A grid ``factor`` times denser than ``omega`` that contains every point of it
    (:func:`synthesis.lti.dense_grid`, the one dense-grid rule of the package)."""
    return dense_grid(omega, factor, "check grid")


def outside_band(omega: np.ndarray, dt: float, n: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """``n`` log-spaced frequencies in the decade below and above the grid (discrete: below Nyquist)."""
    lo = omega[0] * np.logspace(-1, 0, n, endpoint=False) if omega[0] > 0 else np.zeros(0)
    hi = omega[-1] * np.logspace(0, 1, n + 1)[1:]
    if dt > 0:
        hi = hi[hi * dt < np.pi * (1 - 1e-9)]
    return lo, hi
