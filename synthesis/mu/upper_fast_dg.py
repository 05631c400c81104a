"""``method="fast"`` with 1×1 real scalars: the vectorised Fan–Tits–Doyle D-G upper bound.

From the complex optimum, ``λ_max(A^H A + j(Ĝ A − A^H Ĝ^T))`` (``A = D_l M D_r⁻¹``,
``Ĝ = D_r⁻¹ G D_l⁻¹``) is minimised over ``(log d, ĝ)`` by the Newton homotopy of
:mod:`synthesis.mu.upper_fast` on ``(1/t) log Σ exp(t λ_k)`` — a local method (convex in ĝ for
fixed d, not jointly), run from two starts (the complex optimum and D = I) keeping the better;
every iterate is a valid bound; checked against the LMI in tests.
"""

from __future__ import annotations

import numpy as np

from .scalings import diag_scalings
from .structure import BlockStructure
from .upper_fast import backtrack, damped_newton_step, sigma_max_diag


def _dg_parts(M, v, bs, nx, Esel, derivs=True):
    """H(x, ĝ) = A^H A + j Σ_k ĝ_k (E_k A − A^H E_k^T) with A = D_l M D_r⁻¹ (the D-G matrix of
    Fan–Tits–Doyle after the congruence by D_r⁻¹, ``Ĝ = D_r⁻¹ G D_l⁻¹``), and its first/second
    derivatives in ``v = (x_free, ĝ)``.  ``λ_max(H) = β²`` is the D-G bound of these scalings."""
    L, R = bs.selectors()
    x = np.concatenate([v[:, :nx], np.zeros((v.shape[0], 1))], axis=1)
    g = v[:, nx:]
    dl, dr = np.exp(x @ L), np.exp(x @ R)
    A = dl[:, :, None] * M / dr[:, None, :]
    Ah = np.conj(np.swapaxes(A, 1, 2))

    def J(B):  # j(E B − B^H E^T) summed with weights later; returns (..., K, n, n)
        EB = np.einsum("kpc,...cq->...kpq", Esel, B)
        return 1j * (EB - np.conj(np.swapaxes(EB, -1, -2)))

    JA = J(A)  # (nf, K, n, n)
    H = Ah @ A + np.einsum("fk,fkpq->fpq", g, JA)
    if not derivs:
        return H
    Lf, Rf = L[:nx], R[:nx]
    Ai = Lf[None, :, :, None] * A[:, None] - A[:, None] * Rf[None, :, None, :]  # (nf, nx, nc, nr)
    Aij = (Lf[None, :, None, :, None] * Lf[None, None, :, :, None] * A[:, None, None]
           - Lf[None, :, None, :, None] * A[:, None, None] * Rf[None, None, :, None, :]
           - Lf[None, None, :, :, None] * A[:, None, None] * Rf[None, :, None, None, :]
           + A[:, None, None] * (Rf[None, :, None, None, :] * Rf[None, None, :, None, :]))
    Aih = np.conj(np.swapaxes(Ai, -1, -2))
    Hx = Aih @ A[:, None] + Ah[:, None] @ Ai + np.einsum("fk,fikpq->fipq", g, J(Ai))
    Hxx = (np.conj(np.swapaxes(Aij, -1, -2)) @ A[:, None, None] + Ah[:, None, None] @ Aij
           + Aih[:, :, None] @ Ai[:, None, :] + Aih[:, None, :] @ Ai[:, :, None]
           + np.einsum("fk,fijkpq->fijpq", g, J(Aij)))
    Hg = JA
    Hxg = J(Ai)  # (nf, nx, K, n, n)
    return H, Hx, Hxx, Hg, Hxg


def _dg_surrogate(M, v, bs, nx, Esel, t, derivs=True):
    """F = (1/t) log Σ_k exp(t λ_k(H)) ≥ λ_max(H), gradient and Hessian in v."""
    if not derivs:
        lam = np.linalg.eigvalsh(_dg_parts(M, v, bs, nx, Esel, derivs=False))
        c = lam[:, -1]
        return c + np.log(np.sum(np.exp(t * (lam - c[:, None])), axis=1)) / t, None, None, c
    H, Hx, Hxx, Hg, Hxg = _dg_parts(M, v, bs, nx, Esel)
    nf, n = H.shape[0], H.shape[1]
    K = Hg.shape[1]
    nv = nx + K
    Ha = np.concatenate([Hx, Hg], axis=1)  # (nf, nv, n, n)
    Hab = np.zeros((nf, nv, nv, n, n), complex)
    Hab[:, :nx, :nx] = Hxx
    Hab[:, :nx, nx:] = Hxg
    Hab[:, nx:, :nx] = np.swapaxes(Hxg, 1, 2)
    lam, V = np.linalg.eigh(H)
    c = lam[:, -1]
    e = lam - c[:, None]
    phi = np.exp(t * e)
    T = phi.sum(axis=1)
    dphi = t * phi
    a, b = e[:, :, None], e[:, None, :]
    with np.errstate(all="ignore"):
        diff = a - b
        pa, pb = phi[:, :, None], phi[:, None, :]
        num = np.where(pa >= pb, -pa * np.expm1(-t * diff), pb * np.expm1(t * diff))
        dd = t * num / diff
    same = (diff == 0) | ~np.isfinite(dd)
    dd = np.where(same, 0.5 * t * t * (pa + pb), dd)
    Vh = np.conj(np.swapaxes(V, 1, 2))
    Hhat = Vh[:, None] @ Ha @ V[:, None]
    dT = np.einsum("fn,fann->fa", dphi, Hhat).real
    Fp = (V * dphi[:, None, :]) @ Vh
    d2T = np.einsum("fqp,fabpq->fab", Fp, Hab).real + np.einsum("fkl,fakl,fblk->fab", dd, Hhat, Hhat).real
    F = c + np.log(T) / t
    g = dT / (t * T[:, None])
    Hs = (d2T / T[:, None, None] - dT[:, :, None] * dT[:, None, :] / T[:, None, None] ** 2) / t
    return F, g, 0.5 * (Hs + np.swapaxes(Hs, 1, 2)), c


def upper_fast_dg(M, bs: BlockStructure, x0, lower_hint=None, g0=None, t0: float = 10.0, t_max: float = 1e10,
                  max_newton: int = 30):
    """Vectorised D-G upper bound for full complex blocks plus 1×1 real scalars.

    Starts from the log-scalings ``x0`` (n_freq, n_blocks; the last block's 0), e.g. the complex
    D-optimum, with ``G = 0`` — or with the real blocks' entries of ``G`` given as ``g0`` (n_freq,
    n_real_blocks), in M's coordinates for the scalings ``x0`` — and minimises ``λ_max(H(x, ĝ))`` (see
    :func:`_dg_parts`) by the same damped-Newton homotopy as the complex case, on the surrogate
    ``(1/t) log Σ exp(t λ_k)`` (M normalised per frequency so λ_max starts at 1).  A descent method
    on a problem that is convex in ĝ for fixed x; every iterate is a valid D-G bound, and the
    best is returned as ``(upper, x, G)`` with G in Δ's shape (n_freq, n_rows, n_cols)."""
    nf = M.shape[0]
    N = len(bs)
    nx = N - 1
    ridx = [i for i, b in enumerate(bs) if b.kind == "real"]
    K = len(ridx)
    Esel = np.zeros((K, bs.n_rows, bs.n_cols))
    for k, i in enumerate(ridx):
        Esel[k, bs.row_slices[i].start, bs.col_slices[i].start] = 1.0
    scale = sigma_max_diag(M, x0, bs)
    scale = np.where(scale > 0, scale, 1.0)
    Mn = M / scale[:, None, None]
    # Ĝ = D_r⁻¹ G D_l⁻¹ / scale: a real 1×1 block's entry is divided by its d² (D_l = D_r = d there)
    g_hat = np.zeros((nf, K)) if g0 is None else np.asarray(g0, float) / (np.exp(2 * x0[:, ridx]) * scale[:, None])
    v = np.concatenate([x0[:, :nx], g_hat], axis=1)
    lam0 = np.linalg.eigvalsh(_dg_parts(Mn, v, bs, nx, Esel, derivs=False))[:, -1]
    best = lam0.copy()
    vbest = v.copy()
    lh = np.zeros(nf) if lower_hint is None else (np.asarray(lower_hint, float) / scale) ** 2
    alive = best > lh * (1 + 1e-12)
    stage_best = best.copy()
    t = t0
    while np.any(alive):
        idx = np.nonzero(alive)[0]
        for _ in range(max_newton):
            if idx.size == 0:
                break
            F, gr, Hs, lmx = _dg_surrogate(Mn[idx], v[idx], bs, nx, Esel, t)
            better = lmx < best[idx]
            best[idx[better]] = lmx[better]
            vbest[idx[better]] = v[idx[better]]
            # at most e^2 per iteration on the log-scalings; ĝ is not clipped: at a near-imaginary
            # real block its optimum is ~1/d² (thousands), which steps of 2 would crawl to
            step, dec = damped_newton_step(Hs, gr, nx)
            active = dec > 1e-16
            if not np.any(active):
                break
            sub = np.nonzero(active)[0]

            def value(rows, z, sub=sub, idx=idx):
                return _dg_surrogate(Mn[idx[sub[rows]]], z, bs, nx, Esel, t, derivs=False)[0]

            v[idx[sub]], done = backtrack(value, v[idx[sub]], step[sub], F[sub], dec[sub], nx)
            keep = np.ones(idx.size, bool)
            keep[sub[~done]] = False
            keep &= active
            idx = idx[keep]
        ids = np.nonzero(alive)[0]
        lm = np.linalg.eigvalsh(_dg_parts(Mn[ids], v[ids], bs, nx, Esel, derivs=False))[:, -1]
        better = lm < best[ids]
        best[ids[better]] = lm[better]
        vbest[ids[better]] = v[ids[better]]
        if t >= t_max:
            break
        alive[ids] = best[ids] > lh[ids] * (1 + 1e-12)
        if t >= 1e3:
            alive[ids] &= stage_best[ids] - best[ids] > 1e-13 * np.abs(best[ids])
        stage_best = best.copy()
        t = min(10.0 * t, t_max)
    x = np.concatenate([vbest[:, :nx], np.zeros((nf, 1))], axis=1)
    dl, dr = diag_scalings(x, bs)
    # Ĝ = D_r⁻¹ G D_l⁻¹ in the normalised problem; undo both: G = scale · D_r Ĝ D_l
    G = np.einsum("fk,kpc->fpc", vbest[:, nx:], Esel) * (dr[:, :, None] * dl[:, None, :]) * scale[:, None, None]
    return scale * np.sqrt(np.maximum(best, 0.0)), x, G.astype(complex)


def upper_fast_dg_multistart(M, bs, x_complex, lower_hint):
    """:func:`upper_fast_dg` from two starts — the complex D-optimum and unit scalings — keeping
    the better bound per frequency: the joint (log d, ĝ) problem is not convex, and on random
    tests a single start occasionally stalled ~1e-5 above the LMI optimum."""
    starts = [x_complex, np.zeros_like(x_complex)]
    best = None
    for x0 in starts:
        u, x, G = upper_fast_dg(M, bs, x0, lower_hint=lower_hint)
        if best is None:
            best = [u, x, G]
            continue
        b = u < best[0]
        best[0] = np.where(b, u, best[0])
        best[1] = np.where(b[:, None], x, best[1])
        best[2] = np.where(b[:, None, None], G, best[2])
    return tuple(best)
