"""Structured singular value μ: block structures, certified upper and lower bounds, skewed μ.

Conventions (DESIGN.md): the perturbation ``Δ = blockdiag(Δ_1, …, Δ_N)`` has block ``Δ_i`` of size
``rows_i × cols_i``, so ``Δ`` is ``Σrows × Σcols`` and the matrix ``M`` it closes is
``Σcols × Σrows``; the loop is ``det(I − M Δ)`` and

    μ_Δ(M) = 1 / min{ σ̄(Δ) : Δ structured, det(I − M Δ) = 0 }   (0 if no Δ makes it singular).

One idea per module:

* :mod:`~synthesis.mu.structure` — :class:`Block`, :class:`BlockStructure`;
* :mod:`~synthesis.mu.scalings` — the D and D-G upper bounds (Doyle 1982; Fan, Tits & Doyle 1991)
  and :func:`upper_bound_value`, which re-evaluates what given scalings prove;
* upper-bound methods (``method=``): :mod:`~synthesis.mu.upper_fast` (``"fast"``, full complex
  blocks: Newton homotopy on a Schatten surrogate, all frequencies at once),
  :mod:`~synthesis.mu.upper_fast_dg` (``"fast"`` with 1×1 real scalars: the D-G bound the same
  way), :mod:`~synthesis.mu.upper_lmi` (``"lmi"``: the exact convex optimum per frequency, the
  reference), :mod:`~synthesis.mu.upper_slicot` (``"slicot"``: SLICOT AB13MD);
* lower bounds with their destabilising Δ: :mod:`~synthesis.mu.lower_complex` (power
  iteration), :mod:`~synthesis.mu.lower_mixed` (real parameters), :mod:`~synthesis.mu.lower`;
* :mod:`~synthesis.mu.bounds` — :func:`mu_bounds`; :mod:`~synthesis.mu.skewed` — :func:`skewed_mu`
  (Oomen et al. 2014, eq. (32)) and its scaled matrix :func:`scale_performance`;
  :mod:`~synthesis.mu.inputs` — the checks of ``M``, ``omega`` and the options both take;
  :mod:`~synthesis.mu.result` — :class:`MuBounds`, :class:`SkewedMu`;
  :mod:`~synthesis.mu.certificate` — :func:`mu_certificate`.
"""

from .bounds import mu_bounds
from .certificate import mu_certificate
from .result import MuBounds, SkewedMu
from .scalings import upper_bound_value
from .skewed import scale_performance, skewed_mu
from .structure import Block, BlockStructure

__all__ = [
    "Block",
    "BlockStructure",
    "MuBounds",
    "SkewedMu",
    "mu_bounds",
    "mu_certificate",
    "scale_performance",
    "skewed_mu",
    "upper_bound_value",
]
