"""Lower bounds of μ for structures with real blocks.

For mixed structures: a random search over the real parameters with the complex part solved by
the power iteration (:mod:`synthesis.mu.lower_complex`) on the reduced (upper-LFT) matrix; for
purely real 1×1 scalars, exact roots of the bilinear ``det(I − MΔ)`` in random pairs of δ's.
Every candidate is an explicit structured ``Δ`` with ``det(I − M Δ) = 0``.
"""

from __future__ import annotations

import numpy as np

from .lower_complex import lower_complex
from .structure import BlockStructure


def _lower_real_pairs(M, bs, ridx, rows_r, cols_r, rng, best_low, best_D, n_cand):
    """Purely real scalar structures (1×1 blocks): with all but two δ's fixed, ``det(I − MΔ)`` is
    bilinear, ``a + b δ_i + c δ_j + d δ_i δ_j``; it vanishes for real δ's where
    ``Im[(a + b δ_i) conj(c + d δ_i)] = 0`` (a real quadratic in δ_i) and then
    ``δ_j = −(a + b δ_i)/(c + d δ_i)``.  Random pairs and random fixed values are tried; each root
    is an exact destabilising real Δ, so the bound is ``1/max|δ|``."""
    nf = M.shape[0]
    nR = len(ridx)
    In = np.eye(bs.n_cols)
    scale = np.where(best_low > 0, 1.0 / np.maximum(best_low, 1e-300),
                     1.0 / (np.linalg.norm(M, ord=2, axis=(1, 2)) + 1e-300))
    for trial in range(n_cand):
        i, j = rng.choice(nR, size=2, replace=False)
        rest = rng.uniform(-1, 1, size=(nf, nR)) * scale[:, None] * (0.0 if trial == 0 else 1.0)
        corners = {}
        for (u, v) in ((0, 0), (1, 0), (0, 1), (1, 1)):
            dv = rest.copy()
            dv[:, i], dv[:, j] = u, v
            D = np.zeros((nf, bs.n_rows, bs.n_cols))
            D[:, rows_r, cols_r] = dv
            corners[(u, v)] = np.linalg.det(In - M @ D)
        a = corners[(0, 0)]
        b = corners[(1, 0)] - a
        c = corners[(0, 1)] - a
        d = corners[(1, 1)] - corners[(1, 0)] - corners[(0, 1)] + a
        q2 = np.imag(b * np.conj(d))
        q1 = np.imag(a * np.conj(d)) + np.imag(b * np.conj(c))
        q0 = np.imag(a * np.conj(c))
        disc = q1 ** 2 - 4 * q2 * q0
        with np.errstate(all="ignore"):
            sq = np.sqrt(np.maximum(disc, 0.0))
            roots = np.stack([(-q1 + sq) / (2 * q2), (-q1 - sq) / (2 * q2),
                              np.where(np.abs(q2) < 1e-300, -q0 / q1, np.nan)], axis=1)
        for k in range(roots.shape[1]):
            di = roots[:, k]
            with np.errstate(all="ignore"):
                dj = -(a + b * di) / (c + d * di)
            valid = (disc >= 0) & np.isfinite(di) & np.isfinite(dj) & (np.abs(np.imag(dj)) <= 1e-9 * (1 + np.abs(dj)))
            dv = rest.copy()
            dv[:, i] = np.where(valid, di, 0.0)
            dv[:, j] = np.where(valid, np.real(dj), 0.0)
            mx = np.max(np.abs(dv), axis=1)
            val = np.where(valid & (mx > 0), 1.0 / np.maximum(mx, 1e-300), 0.0)
            better = val > best_low
            if np.any(better):
                D = np.zeros((int(better.sum()), bs.n_rows, bs.n_cols), complex)
                D[:, rows_r, cols_r] = dv[better]
                best_D[better] = D
                best_low = np.where(better, val, best_low)
    return best_low, best_D


def lower_mixed(M, bs: BlockStructure, rng, n_dirs: int = 16, n_radii: int = 6):
    """Mixed real/complex lower bound: ``Δ = diag(δ-part, Δ_c)``.

    For a real part ``δ`` (fixed), ``det(I − MΔ) = det(I − M_rr δ) det(I − M_c(δ) Δ_c)`` with the
    reduced matrix ``M_c(δ) = M_cc + M_cr δ (I − M_rr δ)⁻¹ M_rc``; the complex part is solved by the
    power iteration on ``M_c(δ)`` and the candidate's bound is ``1/max(|δ|_∞, 1/μ_c)``.  The real
    part is searched over random directions and radii (plus δ = 0), then refined locally.  With no
    complex block, real eigenvalues of ``Q M`` for real diagonal sign patterns ``Q`` are used.
    """
    nf = M.shape[0]
    ridx = [i for i, b in enumerate(bs) if b.kind == "real"]
    cidx = [i for i, b in enumerate(bs) if b.kind != "real"]
    rs, cs = bs.row_slices, bs.col_slices
    rows_r = np.concatenate([np.arange(rs[i].start, rs[i].stop) for i in ridx])
    cols_r = np.concatenate([np.arange(cs[i].start, cs[i].stop) for i in ridx])
    nR = len(ridx)
    # expand per-real-block scalars to the diagonal of δ (n_rr entries)
    expand = np.concatenate([np.full(bs.blocks[i].rows, k) for k, i in enumerate(ridx)])
    best_low = np.zeros(nf)
    best_D = np.zeros((nf, bs.n_rows, bs.n_cols), complex)

    if not cidx:
        # purely real: candidates Q = diag(s), s in [-1, 1]^nR (vertices + random); a real eigenvalue
        # λ of Q M gives the real Δ = Q/λ.
        nv = min(2 ** nR, 64)
        S = rng.choice([-1.0, 1.0], size=(nv, nR))
        S = np.vstack([S, rng.uniform(-1, 1, size=(n_dirs, nR))])
        for s in S:
            Q = np.zeros((bs.n_rows, bs.n_cols))
            Q[rows_r, cols_r] = s[expand]
            lam = np.linalg.eigvals(Q[None] @ M)
            real = np.abs(lam.imag) <= 1e-10 * np.maximum(np.abs(lam), 1e-300)
            mag = np.where(real, np.abs(lam.real), 0.0)
            k = np.argmax(mag, axis=1)
            val = mag[np.arange(nf), k]
            lr = lam[np.arange(nf), k].real
            better = val > best_low
            best_low = np.where(better, val, best_low)
            best_D[better] = Q[None] / lr[better, None, None]
        if nR >= 2 and all(bs.blocks[i].rows == 1 for i in ridx):
            best_low, best_D = _lower_real_pairs(M, bs, ridx, rows_r, cols_r, rng, best_low, best_D, n_dirs)
        return best_low, best_D

    rows_c = np.concatenate([np.arange(rs[i].start, rs[i].stop) for i in cidx])
    cols_c = np.concatenate([np.arange(cs[i].start, cs[i].stop) for i in cidx])
    bsc = BlockStructure(tuple(bs.blocks[i] for i in cidx))
    # M is n_cols x n_rows: its rows follow Δ's columns
    Mrr = M[:, cols_r][:, :, rows_r]
    Mrc = M[:, cols_r][:, :, rows_c]
    Mcr = M[:, cols_c][:, :, rows_r]
    Mcc = M[:, cols_c][:, :, rows_c]
    nrr = rows_r.size

    def evaluate(dvec, iters=25, sweeps=0):
        """dvec: (nf, C, nR) candidate real-block values -> best (lower, Delta, dvec) per frequency."""
        C = dvec.shape[1]
        dd = dvec[..., expand].reshape(nf * C, nrr)
        Dr = dd[:, :, None] * np.eye(nrr)
        rep = lambda X: np.repeat(X, C, axis=0)
        Ir = np.eye(nrr) - rep(Mrr) @ Dr
        okr = np.linalg.cond(Ir) < 1e10
        Ir = np.where(okr[:, None, None], Ir, np.eye(nrr))
        Mc = rep(Mcc) + rep(Mcr) @ Dr @ np.linalg.solve(Ir, rep(Mrc))
        lc, Dc = lower_complex(Mc, bsc, rng, restarts=2, iters=iters, neighbours=False, sweeps=sweeps)
        dmax = np.max(np.abs(dd), axis=1)
        inv = np.maximum(dmax, np.where(lc > 0, 1.0 / np.maximum(lc, 1e-300), np.inf))
        low = np.where(okr & np.isfinite(inv) & (inv > 0), 1.0 / inv, 0.0).reshape(nf, C)
        k = np.argmax(low, axis=1)
        sel = np.arange(nf) * C + k
        Delta = np.zeros((nf, bs.n_rows, bs.n_cols), complex)
        Delta[:, rows_r[:, None], cols_r[None, :]] = Dr[sel]
        Delta[:, rows_c[:, None], cols_c[None, :]] = Dc[sel]
        lowb = low[np.arange(nf), k]
        Delta = np.where((lowb > 0)[:, None, None], Delta, 0.0)
        return lowb, Delta, dvec[np.arange(nf), k]

    best_low, best_D, _ = evaluate(np.zeros((nf, 1, nR)))
    best_dir = np.zeros((nf, nR))
    scale = np.where(best_low > 0, best_low, np.linalg.norm(M, ord=2, axis=(1, 2)) + 1e-300)
    radii = np.linspace(1.0 / n_radii, 1.0, n_radii)

    def take(res, best_low, best_D, best_dir):
        low, D, d = res
        better = low > best_low
        best_D = np.where(better[:, None, None], D, best_D)
        best_dir = np.where(better[:, None], d, best_dir)
        return np.where(better, low, best_low), best_D, best_dir, better

    s = rng.uniform(-1, 1, size=(nf, n_dirs, nR))
    # half of the entries on the vertices ±1, where real-μ worst cases often sit
    s = np.where(rng.random((nf, n_dirs, nR)) < 0.5, np.sign(s), s)
    s /= np.maximum(np.max(np.abs(s), axis=2, keepdims=True), 1e-300)
    cand = (s[:, :, None, :] * radii[None, None, :, None]).reshape(nf, n_dirs * n_radii, nR) / scale[:, None, None]
    best_low, best_D, best_dir, _ = take(evaluate(cand), best_low, best_D, best_dir)
    # local refinement around the best real part
    step = 0.2 / scale
    for _ in range(8):
        cand = best_dir[:, None, :] + step[:, None, None] * rng.standard_normal((nf, 8, nR))
        best_low, best_D, best_dir, better = take(evaluate(cand), best_low, best_D, best_dir)
        step = np.where(better, step, 0.6 * step)
    # the complex part of the best candidate solved accurately
    best_low, best_D, best_dir, _ = take(evaluate(best_dir[:, None, :], iters=150, sweeps=30), best_low, best_D, best_dir)
    return best_low, best_D
