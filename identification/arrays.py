"""Validated numeric inputs of the identification package: real signals, integer counts, DFT bins.

Measured signals, amplitudes, phases and variances are real: a complex array is never cut to its real
part, a string or object array never reaches NumPy's conversion errors, and a count given as 2.5 is
never truncated to 2.
"""

from __future__ import annotations

import numbers

import numpy as np

__all__ = ["real_array", "real_number", "whole_number", "dft_bins"]


def real_array(x, name: str) -> np.ndarray:
    """``x`` as a float array, or ``ValueError`` naming ``name`` for non-numeric or complex entries
    (the imaginary part is not dropped) and for NaN/inf."""
    try:
        a = np.asarray(x)
    except ValueError as exc:  # ragged nested sequences
        raise ValueError(f"{name}: not a rectangular numeric array ({exc})") from None
    if a.dtype.kind == "c":
        raise ValueError(f"{name}: must be real, got complex entries")
    if a.dtype.kind not in "biuf":
        raise ValueError(f"{name}: must be real numbers, got {a.dtype} entries")
    a = a.astype(float)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or infinite entries")
    return a


def real_number(x, name: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    """``x`` as a finite ``float`` (``> 0`` with ``positive``, ``>= 0`` with ``nonnegative``), or
    ``ValueError``: booleans, strings and complex numbers are not accepted as real numbers."""
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Real) or not np.isfinite(x) \
            or (positive and x <= 0) or (nonnegative and x < 0):
        need = "a finite positive" if positive else "a finite non-negative" if nonnegative else "a finite real"
        raise ValueError(f"{name} must be {need} number, got {x!r}")
    return float(x)


def whole_number(x, name: str, minimum: int = 0) -> int:
    """``x`` as an ``int`` ≥ ``minimum``, or ``ValueError``: a fractional value (2.5) is rejected,
    not truncated; booleans and strings are not counts."""
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Real):
        raise ValueError(f"{name} must be an integer >= {minimum}, got {x!r}")
    if not np.isfinite(x) or x != int(x) or int(x) < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {x!r}")
    return int(x)


def dft_bins(lines, highest: int, name: str = "lines") -> np.ndarray:
    """Excited DFT bins as a sorted int array in ``1 .. highest``, or ``ValueError`` for an empty or
    non-1-D array, fractional bins (2.5 is not truncated), bins out of range or repeated bins."""
    k = real_array(lines, name)
    if k.ndim != 1 or k.size == 0 or not np.all(np.equal(np.mod(k, 1), 0)):
        raise ValueError(f"{name} must be a non-empty 1-D array of integer DFT bins (a bin 2.5 is not truncated)")
    k = k.astype(int)
    if np.any(k < 1) or np.any(k > highest):
        raise ValueError(f"{name} must lie in 1..{highest}")
    if np.unique(k).size != k.size:
        raise ValueError(f"{name} contain repeated bins")
    return np.sort(k)
