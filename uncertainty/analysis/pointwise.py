"""μ bounds at a batch of frequencies, in the form the frequency cover and the analyses use."""

from __future__ import annotations

import numpy as np

from synthesis.mu import Block, BlockStructure, mu_bounds

from .cover import Scaling

__all__ = ["complexified", "mu_method", "PointBounds", "point_bounds"]


def complexified(bs: BlockStructure) -> BlockStructure:
    """The structure with every real block replaced by a complex one of the same size (a larger set,
    so its μ bounds the mixed μ from above, and continuously in frequency)."""
    return BlockStructure(tuple(
        (Block("complex", 1, 1, b.performance) if b.rows == 1 else Block("repeated_complex", b.rows, b.cols))
        if b.kind == "real" else b for b in bs))


def mu_method(bs: BlockStructure) -> str:
    """The upper-bound method of :func:`synthesis.mu.mu_bounds` for ``bs``: SLICOT AB13MD for mixed
    structures it can express (1×1 real scalars, square full complex blocks) — its D-G bound costs
    about a millisecond per frequency, against a fixed second or two per call of the vectorised
    D-G homotopy — else ``"fast"`` (exact diagonal-D optimum for full complex blocks)."""
    if bs.has_real and all((b.kind == "real" and b.rows == 1) or (b.kind == "complex" and b.rows == b.cols) for b in bs):
        return "slicot"
    return "fast"


class PointBounds:
    """Per-frequency bounds: ``upper``/``lower`` (n,), ``Delta`` (n, n_rows, n_cols), a list of
    candidate :class:`Scaling` per frequency, and whether every μ certificate passed."""

    def __init__(self, upper, lower, Delta, scalings, certified):
        self.upper, self.lower, self.Delta, self.scalings, self.certified = upper, lower, Delta, scalings, certified


def point_bounds(Mf: np.ndarray, bs: BlockStructure, *, rng, lower: bool = True,
                 method: str | None = None) -> PointBounds:
    """μ bounds of ``Mf`` (n_freq, n_cols, n_rows).  With real blocks the complex-structure D
    scalings are added as a second candidate per frequency: near a frequency where the mixed μ is
    discontinuous, the D-G optimum certifies only a vanishing interval, the complex one a
    neighbourhood (:mod:`uncertainty.analysis.cover`)."""
    method = mu_method(bs) if method is None else method
    mb = mu_bounds(Mf, bs, method=method, lower=lower, rng=rng)
    scs = [[Scaling(mb.D_left[i], mb.D_right[i], None if mb.G is None else mb.G[i])] for i in range(Mf.shape[0])]
    ok = mb.certificate.passed
    upper = mb.upper
    if bs.has_real:
        mc = mu_bounds(Mf, complexified(bs), method="fast", lower=False)
        ok = ok and mc.certificate.passed
        for i in range(Mf.shape[0]):
            scs[i].append(Scaling(mc.D_left[i], mc.D_right[i], None))
    return PointBounds(upper, mb.lower, mb.Delta, scs, ok)
