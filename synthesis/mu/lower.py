"""The μ lower bound of a structure: the power iteration for complex structures
(:mod:`synthesis.mu.lower_complex`), the real-parameter search where there are real blocks
(:mod:`synthesis.mu.lower_mixed`).  Either returns ``(lower (n_freq,), Delta (n_freq, n_rows,
n_cols))`` with ``det(I − M Δ) = 0`` and ``σ̄(Δ) = 1/lower`` (``Δ = 0`` where ``lower == 0``)."""

from __future__ import annotations

from .lower_complex import lower_complex
from .lower_mixed import lower_mixed


def lower_bound(Mf, bs, rng, restarts, iters):
    """``(lower, Delta)`` for ``Mf`` (n_freq, n_cols, n_rows); ``restarts``/``iters`` of the power
    iteration (complex structures)."""
    if bs.has_real:
        return lower_mixed(Mf, bs, rng)
    return lower_complex(Mf, bs, rng, restarts=restarts, iters=iters)
