"""Minimal LFT realisations: the structured Kalman decomposition of an uncertain system.

An uncertain system is the constant matrix ``M`` closed by the structured operator
``diag(1/s I_n, Δ_1 ⊗ ..., Δ_N ⊗ ...)``: with the "next" coordinates ``[ẋ; z]`` and the "state"
coordinates ``[x; w]`` (``x = ẋ/s``, ``w_g = (I_k ⊗ Δ_g) z_g`` for ``k`` copies of element
``g``), ``next = M11 state + M12 u``, ``y = M21 state + M22 u``.  A copy subspace ``S_g ⊂ R^k`` of
each coordinate group defines the structured subspaces ``R^c ⊗ S_g`` (next side) and
``R^r ⊗ S_g`` (state side), which commute with ``I_k ⊗ Δ_g``.  The reachable structured subspace
is the smallest one containing ``Im M12`` and invariant under ``M11``; restricting to it (and,
dually, to the observable one) removes copies of an element and states that the algebra does not
need, without changing ``F_u(M, Δ)`` for any ``Δ`` (Beck & Doyle 1999, "A necessary and
sufficient minimality condition for uncertain systems", IEEE TAC 44(10); D'Andrea & Khatri 1997).
The result is minimal among structured realisations in non-commuting variables; products of
distinct elements that commute (``δ1 δ2 − δ2 δ1 = 0``) are not exploited.

Reduced coordinates keep a subset of the original copies ("pivots"): ``next_kept = L next`` and
``state = T state_kept`` with ``L T = I`` and ``T`` the identity on the pivots, so merging two
identical copies keeps one of them unchanged (a realisation that matches a hand-built one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

__all__ = ["CoordinateGroup", "structured_reduction"]

# a copy direction is new when its component outside the current span exceeds this fraction of
# the size of its block of [M11, M12] (the staircase rule: rounding errors are eps·‖M‖, so a
# candidate is never normalised before the test — that would amplify them)
_RANK_TOL = 1e-10


@dataclass(frozen=True)
class CoordinateGroup:
    """``copies`` copies of a block with ``rows`` state-side and ``cols`` next-side coordinates
    per copy (states: ``rows = cols = 1``; an element ``Δ`` of size ``rows × cols``)."""

    rows: int
    cols: int
    copies: int


def _offsets(groups, side: str) -> np.ndarray:
    dims = [(g.rows if side == "state" else g.cols) * g.copies for g in groups]
    return np.cumsum([0] + dims)


def _reachable_copies(M11: np.ndarray, M12: np.ndarray, groups, ref: float) -> list[np.ndarray]:
    """Orthonormal bases ``Q_g`` (``copies × k'``) of the reachable copy subspaces; ``ref`` is the
    norm of the whole realisation, the unit of rounding noise."""
    on = _offsets(groups, "next")
    Q = [np.zeros((g.copies, 0)) for g in groups]
    # rounding noise is relative to the whole matrix: a block whose entries are all noise has no scale
    floor = 1e-14 * max(ref, 1e-300) / _RANK_TOL
    scale = [max(np.linalg.norm(M11[on[i]:on[i + 1]]), np.linalg.norm(M12[on[i]:on[i + 1]]), floor)
             for i in range(len(groups))]
    cand = M12
    for _ in range(sum(g.copies for g in groups) + 1):
        new_dirs = []
        for i, g in enumerate(groups):
            if g.copies == 0:
                new_dirs.append(np.zeros((0, 0)))
                continue
            X = cand[on[i]:on[i + 1]]
            # each next-side vector of this group, as (copies × cols), contributes its columns
            Y = X.T.reshape(X.shape[1], g.copies, g.cols).transpose(1, 0, 2).reshape(g.copies, -1)
            if Q[i].shape[1]:
                Y = Y - Q[i] @ (Q[i].T @ Y)
            added = np.zeros((g.copies, 0))
            if Y.size and Q[i].shape[1] < g.copies:
                U, s, _ = np.linalg.svd(Y, full_matrices=False)
                added = U[:, s > _RANK_TOL * scale[i]]
                if added.shape[1]:
                    # re-orthonormalise against the current basis (one more Gram-Schmidt pass)
                    added = added - Q[i] @ (Q[i].T @ added)
                    added, _ = np.linalg.qr(added)
                    Q[i] = np.hstack([Q[i], added])
            new_dirs.append(added)
        if not any(d.shape[1] for d in new_dirs):
            return Q
        # the image under M11 of the new state-side directions
        Tn = sla.block_diag(*[np.kron(d, np.eye(g.rows)) for d, g in zip(new_dirs, groups)])
        cand = M11 @ Tn
    return Q


def _pivot_basis(Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(T, L)`` spanning ``Im Q`` with ``T`` the identity on pivot copies and ``L`` selecting them."""
    k, r = Q.shape
    if r == k:
        return np.eye(k), np.eye(k)
    if r == 0:
        return np.zeros((k, 0)), np.zeros((0, k))
    _, _, piv = sla.qr(Q.T, pivoting=True, mode="economic")
    piv = np.sort(piv[:r])
    T = Q @ np.linalg.inv(Q[piv])
    T[piv] = np.eye(r)
    L = np.zeros((r, k))
    L[np.arange(r), piv] = 1.0
    return T, L


def _reduce_reachable(M, n_next, n_state, groups):
    M11, M12 = M[:n_next, :n_state], M[:n_next, n_state:]
    Q = _reachable_copies(M11, M12, groups, float(np.linalg.norm(M)))
    if all(q.shape[1] == g.copies for q, g in zip(Q, groups)):
        return M, groups, False
    TL = [_pivot_basis(q) for q in Q]
    T_state = sla.block_diag(*[np.kron(T, np.eye(g.rows)) for (T, _), g in zip(TL, groups)])
    L_next = sla.block_diag(*[np.kron(L, np.eye(g.cols)) for (_, L), g in zip(TL, groups)])
    top = np.hstack([L_next @ M11 @ T_state, L_next @ M12])
    bottom = np.hstack([M[n_next:, :n_state] @ T_state, M[n_next:, n_state:]])
    new = tuple(CoordinateGroup(g.rows, g.cols, q.shape[1]) for q, g in zip(Q, groups))
    return np.vstack([top, bottom]), new, True


def structured_reduction(M: np.ndarray, groups: tuple[CoordinateGroup, ...]) -> tuple[np.ndarray, tuple]:
    """Remove unreachable, then unobservable, structured coordinates of ``M``.

    ``M`` is ``(n_next + p) × (n_state + m)`` with the coordinate groups in order (next side
    ``Σ cols·copies`` rows, state side ``Σ rows·copies`` columns).  Returns the reduced matrix and
    the groups with their new copy counts (possibly 0).  ``F_u(M, Δ)`` is unchanged for every
    structured ``Δ`` (module docstring).
    """
    groups = tuple(groups)
    n_next, n_state = int(_offsets(groups, "next")[-1]), int(_offsets(groups, "state")[-1])
    if n_next == 0:
        return M, groups
    M, groups, _ = _reduce_reachable(M, n_next, n_state, groups)
    # observability = reachability of the transposed LFT (element blocks transposed)
    n_next, n_state = int(_offsets(groups, "next")[-1]), int(_offsets(groups, "state")[-1])
    tg = tuple(CoordinateGroup(g.cols, g.rows, g.copies) for g in groups)
    Mt = M.T
    Mt, tg, changed = _reduce_reachable(Mt, n_state, n_next, tg)
    if changed:
        M = Mt.T
        groups = tuple(CoordinateGroup(g.cols, g.rows, g.copies) for g in tg)
    return M, groups
