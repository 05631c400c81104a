"""Lower bounds of μ for complex structures: the Packard–Fan–Doyle power iteration.

The power iteration (Packard & Doyle 1993, §9) is vectorised over frequencies and restarts, then
refined by realigning Q with the exact eigenvectors of QM.  Every lower bound comes with the
explicit structured ``Δ`` with ``det(I − M Δ) = 0`` and ``σ̄(Δ) = 1/lower``, so it is valid
whatever the iteration did.
"""

from __future__ import annotations

import numpy as np

from .structure import BlockStructure


def _crandn(rng, shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def _normalise(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def _power_Q(M: np.ndarray, bs: BlockStructure, rng, restarts: int, iters: int, init=None):
    """Packard–Fan–Doyle power iteration (Packard & Doyle 1993, §9) for complex structures.

    Batched over ``(n_freq, restarts)``.  Iterates on ``a, w ∈ C^{n_rows}`` and ``b, z ∈ C^{n_cols}``:
    ``b ∝ M a``; ``z_i = (‖w_i‖/‖b_i‖) b_i`` (full) or ``(w_i^H b_i/|w_i^H b_i|) w_i`` (repeated);
    ``w ∝ M^H z``; ``a_i = (‖b_i‖/‖w_i‖) w_i`` (full) or ``q_i b_i`` with ``q_i`` the conjugate
    phase of ``w_i^H b_i`` (repeated).  Its fixed points are the stationary points of
    ``ρ(Q M)`` over the structured unitary ``Q``; the structured ``Q`` built from the final vectors is
    returned, shape (n_freq, restarts, n_rows, n_cols).
    """
    nf = M.shape[0]
    nr, nc = bs.n_rows, bs.n_cols
    a = _normalise(_crandn(rng, (nf, restarts, nr)))
    w = _normalise(_crandn(rng, (nf, restarts, nr)))
    if init is not None:
        a[:, 0], w[:, 0] = init
    rs, cs = bs.row_slices, bs.col_slices
    eps = 1e-300
    L, R = bs.selectors()
    full = np.array([b.is_full for b in bs])
    Lf, Rf = L[full], R[full]  # full-block selectors
    # repeated scalars: paired positions (row index r_k of Δ with column index c_k) and their block
    rep_r = np.concatenate([np.arange(r.start, r.stop) for b, r in zip(bs, rs) if not b.is_full] or [np.zeros(0, int)])
    rep_c = np.concatenate([np.arange(c.start, c.stop) for b, c in zip(bs, cs) if not b.is_full] or [np.zeros(0, int)])
    rep_id = np.concatenate([np.full(b.rows, k) for k, b in enumerate([b for b in bs if not b.is_full])] or [np.zeros(0, int)])
    nrep = int(np.sum(~full))
    S = np.zeros((nrep, rep_r.size))
    S[rep_id, np.arange(rep_r.size)] = 1.0
    Mt = np.swapaxes(M, 1, 2)
    Mc = np.conj(M)

    def b_from_a(a):
        return _normalise(a @ Mt)  # (nf, R, n_rows) @ (nf, n_rows, n_cols): b = M a per restart

    def rep_phase(w, b):
        ip = (np.conj(w[..., rep_r]) * b[..., rep_c]) @ S.T  # w_i^H b_i per repeated block
        return (ip / np.maximum(np.abs(ip), eps)) @ S  # expanded to the paired positions

    def nrm(v, sel):
        return np.sqrt(np.maximum((v.real ** 2 + v.imag ** 2) @ sel.T, 0.0))

    for it in range(iters):
        b = b_from_a(a)
        z = np.zeros_like(b)
        if Lf.size:
            ratio = nrm(w, Rf) / np.maximum(nrm(b, Lf), eps)
            z += b * (ratio @ Lf)
        if nrep:
            z[..., rep_c] = rep_phase(w, b) * w[..., rep_r]
        w = _normalise(z @ Mc)  # w = M^H z
        a_new = np.zeros_like(w)
        if Rf.size:
            ratio = nrm(b, Lf) / np.maximum(nrm(w, Rf), eps)
            a_new += w * (ratio @ Rf)
        if nrep:
            a_new[..., rep_r] = np.conj(rep_phase(w, b)) * b[..., rep_c]
        a_new = _normalise(a_new)
        if it % 10 == 9 and np.min(np.abs(np.sum(np.conj(a_new) * a, axis=-1))) > 1 - 1e-14:
            a = a_new
            break
        a = a_new
    b = b_from_a(a)
    Q = np.zeros((nf, restarts, nr, nc), complex)
    for blk, r, c in zip(bs, rs, cs):
        if blk.is_full:
            wh = _normalise(w[..., r])
            bh = _normalise(b[..., c])
            Q[..., r, c] = wh[..., :, None] * np.conj(bh[..., None, :])
        else:
            ip = np.sum(np.conj(w[..., r]) * b[..., c], axis=-1)
            ph = np.where(np.abs(ip) > eps, np.conj(ip) / np.maximum(np.abs(ip), eps), 1.0)
            Q[..., r, c] = ph[..., None, None] * np.eye(blk.rows)
    return Q, (a, w)


def _best_from_Q(M, Q):
    """ρ(Q M) per candidate, best candidate per frequency: returns (lower, Delta = Q/λ, Q)."""
    QM = np.einsum("fkrc,fcs->fkrs", Q, M)
    lam = np.linalg.eigvals(QM)
    idx = np.argmax(np.abs(lam), axis=-1)
    lmax = np.take_along_axis(lam, idx[..., None], axis=-1)[..., 0]  # (nf, R)
    kbest = np.argmax(np.abs(lmax), axis=1)
    nf = M.shape[0]
    lb = lmax[np.arange(nf), kbest]
    Qb = Q[np.arange(nf), kbest]
    low = np.abs(lb)
    Delta = np.where(low[:, None, None] > 0, Qb / np.where(low > 0, lb, 1.0)[:, None, None], 0.0)
    return low, Delta, Qb


def _refine_Q(M, bs: BlockStructure, Q, sweeps: int):
    """Fixed-point refinement from exact eigenvectors: given Q, realign each block of Q with the
    dominant right/left eigenvectors of ``Q M`` (first-order ascent of |λ|).  A sweep is kept only
    where it increases ρ(QM), so the bound never decreases; frequencies that stall drop out."""
    rs, cs = bs.row_slices, bs.col_slices
    Q = Q.copy()
    act = np.arange(M.shape[0])
    lam, V = np.linalg.eig(Q @ M)
    cur = np.max(np.abs(lam), axis=-1)
    for _ in range(sweeps):
        if act.size == 0:
            break
        Ma, la, Va = M[act], lam, V
        na = act.size
        k = np.argmax(np.abs(la), axis=-1)
        l0 = la[np.arange(na), k]
        x = Va[np.arange(na), :, k]
        try:
            W = np.linalg.inv(Va)
        except np.linalg.LinAlgError:
            break
        y = np.conj(W[np.arange(na), k, :])  # left eigenvector: y^H = row k of V^{-1}, y^H x = 1
        b = np.einsum("fcr,fr->fc", Ma, x)
        cfac = np.conj(l0)  # (y^H x = 1)
        Qn = np.zeros((na,) + Q.shape[1:], complex)
        for blk, r, c in zip(bs, rs, cs):
            yi, bi = y[:, r], b[:, c]
            if blk.is_full:
                ph = np.exp(-1j * np.angle(cfac))
                Qn[:, r, c] = ph[:, None, None] * _normalise(yi)[:, :, None] * np.conj(_normalise(bi))[:, None, :]
            else:
                ip = cfac * np.sum(np.conj(yi) * bi, -1)
                ph = np.where(np.abs(ip) > 0, np.conj(ip) / np.maximum(np.abs(ip), 1e-300), 1.0)
                Qn[:, r, c] = ph[:, None, None] * np.eye(blk.rows)
        lamn, Vn = np.linalg.eig(Qn @ Ma)
        new = np.max(np.abs(lamn), axis=-1)
        acc = new > cur[act] * (1 + 1e-15)
        Q[act[acc]] = Qn[acc]
        cur[act[acc]] = new[acc]
        act, lam, V = act[acc], lamn[acc], Vn[acc]
    return Q


def lower_complex(M, bs: BlockStructure, rng, restarts: int = 6, iters: int = 150, neighbours: bool = True,
                  sweeps: int = 30):
    """Complex-structure lower bound with its certificate Δ (see module docstring)."""
    Q, _ = _power_Q(M, bs, rng, restarts, iters)
    low, Delta, Qb = _best_from_Q(M, Q)
    # warm start across frequencies: each frequency also tries its neighbours' best Q
    nf = M.shape[0]
    if nf > 1 and neighbours:
        cand = np.stack([Qb, np.roll(Qb, 1, 0), np.roll(Qb, -1, 0)], axis=1)
        low2, Delta2, Qb2 = _best_from_Q(M, cand)
        better = low2 > low
        low = np.where(better, low2, low)
        Qb = np.where(better[:, None, None], Qb2, Qb)
    if sweeps:
        Qb = _refine_Q(M, bs, Qb, sweeps=sweeps)
    low, Delta, Qb = _best_from_Q(M, Qb[:, None])
    return low, Delta
