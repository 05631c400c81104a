"""``method="slicot"``: SLICOT AB13MD (via ``slycot.ab13md``), the classic Fan–Tits–Doyle code.

Square full complex blocks and 1×1 real scalars only (cold-started at each frequency).  AB13MD's
own number is not trusted: the reported bound is the larger of it and the bound its returned
(D, G) certify when re-evaluated (:func:`synthesis.mu.upper_bound_value`) — or, where those do not
prove AB13MD's number, the bound that D-G scalings refined from them prove.
"""

from __future__ import annotations

import numpy as np
import slycot

from .scalings import diag_to_matrices, upper_bound_value
from .structure import BlockStructure
from .upper_fast_dg import upper_fast_dg


def slicot_structure(bs: BlockStructure) -> tuple[np.ndarray, np.ndarray]:
    """AB13MD's description ``(NBLOCK, ITYPE)`` of ``bs`` (block sizes; 1 real, 2 complex).

    Raises ``ValueError`` for a structure AB13MD cannot express: non-square blocks, real scalars
    other than 1×1, repeated complex scalars."""
    for i, b in enumerate(bs):
        if b.rows != b.cols:
            raise ValueError(f"method='slicot' (AB13MD) needs square blocks; block {i} is {b.rows}x{b.cols}")
        if b.kind == "real" and b.rows != 1:
            raise ValueError(f"method='slicot' (AB13MD) handles only 1x1 real scalars; block {i} is δ·I_{b.rows}")
        if b.kind == "repeated_complex" and b.rows != 1:
            raise ValueError(f"method='slicot' (AB13MD) cannot express a repeated complex scalar δ·I_{b.rows} (block {i})")
    nblock = np.array([b.rows for b in bs], dtype=np.int64)
    itype = np.array([1 if b.kind == "real" else 2 for b in bs], dtype=np.int64)
    return nblock, itype


def upper_slicot(M, bs):
    """AB13MD at every frequency of the square ``M`` (n_freq, n, n); returns ``(upper, D_left,
    D_right, G or None, refined)``: AB13MD's numbers, scalings that prove them (``refined``
    (n_freq,) marks where AB13MD's own scalings did not and were refined) or prove less.  Raises
    ``ValueError`` for a structure AB13MD cannot express (:func:`slicot_structure`)."""
    nblock, itype = slicot_structure(bs)
    nf, n = M.shape[0], M.shape[1]
    up = np.zeros(nf)
    D = np.zeros((nf, n, n), complex)
    G = np.zeros((nf, n, n), complex) if bs.has_real else None
    for k in range(nf):
        Z = np.asfortranarray(M[k].astype(complex))
        # cold start at every frequency: AB13MD warm-started with the x of a neighbouring
        # frequency was seen to never return on purely real structures
        bound, d, g, _ = slycot.ab13md(Z, nblock, itype)
        up[k] = float(bound)
        D[k] = np.diag(np.asarray(d, float))
        if G is not None:
            G[k] = np.diag(np.asarray(g, float))
    refined = np.zeros(nf, bool)
    if G is not None:
        D, G, refined = _prove(M, bs, up, D, G)
    return up, D, D.copy(), G, refined


def _prove(M, bs: BlockStructure, up, D, G):
    """D-G scalings proving AB13MD's numbers ``up`` where its own ``(D, G)`` do not.

    AB13MD's shortcut for a 1×1 matrix and a real scalar returns the exact μ (0 for a non-real
    entry) with ``D = 1, G = 0``, which prove only σ̄; elsewhere its scalings prove its number to
    ~1e-7.  Where the re-evaluated bound exceeds AB13MD's by more than 1e-6 relative, the D-G
    Newton homotopy (:func:`~synthesis.mu.upper_fast_dg.upper_fast_dg`) starts from AB13MD's
    ``(D, G)`` and keeps whatever it proves below their re-evaluation."""
    reval = upper_bound_value(M, D, D, G)
    weak = np.nonzero(reval > up * (1 + 1e-6))[0]
    refined = np.zeros(M.shape[0], bool)
    if weak.size == 0:
        return D, G, refined
    starts = [sl.start for sl in bs.col_slices]
    d = np.maximum(np.real(np.diagonal(D[weak], axis1=1, axis2=2))[:, starts], 1e-300)
    x0 = np.log(d) - np.log(d[:, -1:])
    real = [sl.start for b, sl in zip(bs, bs.col_slices) if b.kind == "real"]
    g0 = np.real(G[weak][:, real, real]) / d[:, -1:] ** 2  # G scales with D²: the last block's d is 1
    u, x, Gr = upper_fast_dg(M[weak], bs, x0, g0=g0)
    better = u < reval[weak]
    Dr, _ = diag_to_matrices(x[better], bs)
    D, G = D.copy(), G.copy()
    D[weak[better]] = Dr
    G[weak[better]] = Gr[better]
    refined[weak[better]] = True
    return D, G, refined
