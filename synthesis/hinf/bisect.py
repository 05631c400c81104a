"""A γ-bisection over any verified attempt (used by γ-iterations that certify each trial)."""

from __future__ import annotations

__all__ = ["bisect_gamma"]


def bisect_gamma(attempt, lo: float, hi: float, best, rtol: float):
    """Bisect a γ-iteration on ``[lo, hi]``: ``attempt(γ)`` returns a result (e.g. a controller that
    is verified to achieve γ) or ``None``; ``best = attempt(hi)`` must already have succeeded.
    Returns ``(hi, best, calls)`` with ``hi`` the smallest verified γ to relative accuracy ``rtol``."""
    calls = 0
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        r = attempt(mid)
        calls += 1
        if r is None:
            lo = mid
        else:
            hi, best = mid, r
    return hi, best, calls
