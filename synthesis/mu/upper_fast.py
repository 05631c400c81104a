"""``method="fast"`` for full complex blocks: the diagonal-D upper bound at all frequencies at once.

``σ̄(e^X M e^{−X})`` is convex in the diagonal ``X`` (Sezginer & Overton 1990), so the smooth
Schatten-norm surrogate ``(1/t) log Σ_k σ_k^t`` is minimised in NumPy by a damped Newton method
with the exact (spectral divided-difference) Hessian, following a homotopy ``t = 2 → 2·10⁹`` (×10
per stage) that starts at the Frobenius (Osborne) optimum; the bound returned is the exact σ̄ at
the best iterate.  A frequency leaves the homotopy once σ̄ meets the power-iteration lower bound
(then it is μ itself) or stops improving.  Warm starts across frequencies are unnecessary: each
frequency starts from its own closed-form-iterated Osborne point.
"""

from __future__ import annotations

import numpy as np

from .scalings import diag_scalings
from .structure import BlockStructure


def osborne(M: np.ndarray, bs: BlockStructure, iters: int = 60) -> np.ndarray:
    """Block Osborne balancing: minimise ‖D_l M D_r⁻¹‖_F over log-scalings ``x`` (last = 0).

    Each sweep sets ``x_i`` to the exact minimiser with the others fixed (closed form:
    ``e^{4 x_i} = row-energy-into-i / column-energy-out-of-i``); convex, so it converges.  The
    ``(n_freq, N)`` result starts the Newton homotopy.
    """
    nf = M.shape[0]
    N = len(bs)
    L, R = bs.selectors()
    P = np.abs(M) ** 2  # (nf, n_cols, n_rows)
    # block energy matrix E[k, a, b] = Σ_{p∈C_a, q∈R_b} |M_pq|²
    E = np.einsum("ap,kpq,bq->kab", L, P, R)
    x = np.zeros((nf, N))
    tiny = 1e-300
    for _ in range(iters):
        x_old = x.copy()
        for i in range(N - 1):
            # terms with a == i (rows of block i, scaled by e^{2x_i}), b != i
            num = np.sum(np.delete(E[:, i, :] * np.exp(-2 * x), i, axis=1), axis=1)  # Σ_b≠i E_ib e^{-2x_b}
            den = np.sum(np.delete(E[:, :, i] * np.exp(2 * x), i, axis=1), axis=1)  # Σ_a≠i E_ai e^{2x_a}
            # f(x_i) = e^{2x_i} num + e^{-2x_i} den  ->  e^{4 x_i} = den / num
            ok = (num > tiny) & (den > tiny)
            x[ok, i] = 0.25 * np.log(den[ok] / num[ok])
        if np.max(np.abs(x - x_old)) < 1e-10:
            break
    return np.clip(x, -300, 300)


def _phi_parts(lam, p):
    """φ(λ) = exp(p (log λ − c)) with ``c = log λ_max`` held constant, its derivative
    φ'(λ) = (p/λ_max) exp((p−1)(log λ − c)) and the first divided differences of φ'."""
    lmax = lam[:, -1:]
    floor = np.maximum(lmax, 1e-300) * 1e-30
    lam = np.maximum(lam, floor)
    ll = np.log(lam / lmax)
    phi = np.exp(p * ll)
    q = p - 1.0
    psi = (p / lmax) * np.exp(q * ll)  # φ'
    a, b = lam[:, :, None], lam[:, None, :]
    pa, pb = psi[:, :, None], psi[:, None, :]
    diff = a - b
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # ψ(a) − ψ(b) = ψ(b) expm1(q log(a/b)): accurate when a ≈ b
        r = np.log(a / b)
        num = np.where(pa >= pb, -pa * np.expm1(-q * r), pb * np.expm1(q * r))
        dd = num / diff
    same = (diff == 0) | ~np.isfinite(dd)
    d2 = q * psi / lam  # ψ'
    dd = np.where(same, 0.5 * (d2[:, :, None] + d2[:, None, :]), dd)
    return phi, psi, dd


def _surrogate(M, x, bs, p, derivs=True):
    """F(x) = (1/2p) log Σ_k λ_k(H)^p with ``H = A^H A``, ``A = D_l M D_r⁻¹`` (i.e. the
    Schatten-2p norm of A, in log form), its gradient and Hessian in the free variables
    ``x[:, :-1]``.  Returns (F, g, Hess, sigma_max)."""
    L, R = bs.selectors()
    dl, dr = np.exp(x @ L), np.exp(x @ R)
    A = dl[:, :, None] * M / dr[:, None, :]
    H = np.conj(np.swapaxes(A, 1, 2)) @ A
    if not derivs:
        lam = np.maximum(np.linalg.eigvalsh(H), 0.0)
        lmax = np.maximum(lam[:, -1], 1e-300)
        with np.errstate(divide="ignore"):
            ll = np.log(np.maximum(lam, lmax[:, None] * 1e-30) / lmax[:, None])
        F = 0.5 * np.log(lmax) + np.log(np.sum(np.exp(p * ll), axis=1)) / (2 * p)
        return F, None, None, np.sqrt(lmax)
    lam, V = np.linalg.eigh(H)
    lam = np.maximum(lam, 0.0)
    smax = np.sqrt(lam[:, -1])
    phi, dphi, dd = _phi_parts(lam, p)
    T = phi.sum(axis=1)
    F = 0.5 * np.log(np.maximum(lam[:, -1], 1e-300)) + np.log(T) / (2 * p)
    if not derivs:
        return F, None, None, smax
    Lf, Rf = L[:-1], R[:-1]  # free variables (last block fixed at 0)
    Ah = np.conj(np.swapaxes(A, 1, 2))
    # H_i = −(S_i H + H S_i) + 2 A^H L_i A ;  in the eigenbasis Ĥ_i = V^H H_i V
    SH = Rf[None, :, :, None] * H[:, None]  # (nf, k, n, n)   S_i H
    HS = H[:, None] * Rf[None, :, None, :]
    AhLA = np.einsum("fpr,kr,frq->fkpq", Ah, Lf, A)
    Hi = -(SH + HS) + 2 * AhLA
    Vh = np.conj(np.swapaxes(V, 1, 2))
    Hhat = Vh[:, None] @ Hi @ V[:, None]  # (nf, k, n, n)
    dT = np.einsum("fn,fknn->fk", dphi, Hhat).real
    # second-order part: tr(Φ' H_ij), Φ' = V diag(φ') V^H, with H_ij as derived from A(x)
    Fp = (V * dphi[:, None, :]) @ Vh  # (nf, n, n)
    # tr(Φ' X) for the terms of H_ij:
    #  S_iS_jH + HS_iS_j        -> δ_ij 2 Re tr(S_i H Φ')
    #  S_iHS_j + S_jHS_i        -> 2 Re Σ_{p∈R_i,q∈R_j} H_pq Φ'_qp
    #  −2(S_jK_i + K_iS_j) − 2(S_iK_j + K_jS_i), K_i = A^H L_i A
    #                           -> −4 Re[tr(S_j K_i Φ') + tr(S_i K_j Φ')]
    #  4 A^H L_iL_j A           -> δ_ij 4 tr(L_i A Φ' A^H)
    HF = H @ Fp
    t1 = np.einsum("kp,fpp->fk", Rf, HF).real
    B = H * np.swapaxes(Fp, 1, 2)  # H_pq Φ'_qp
    t2 = np.einsum("ip,fpq,jq->fij", Rf, B, Rf).real
    KF = AhLA @ Fp[:, None]  # (nf, k, n, n): K_i Φ'
    t3 = np.einsum("jp,fipp->fij", Rf, KF).real  # tr(S_j K_i Φ')
    AFA = A @ Fp @ Ah
    t4 = np.einsum("kr,frr->fk", Lf, AFA).real
    k = Lf.shape[0]
    eye = np.eye(k)
    d2T = 2 * t1[:, :, None] * eye + 2 * t2 - 4 * (t3 + np.swapaxes(t3, 1, 2)) + 4 * t4[:, :, None] * eye
    d2T = d2T + np.einsum("fkl,fikl,fjlk->fij", dd, Hhat, Hhat).real
    g = dT / (2 * p * T[:, None])
    Hs = (d2T / T[:, None, None] - dT[:, :, None] * dT[:, None, :] / T[:, None, None] ** 2) / (2 * p)
    return F, g, 0.5 * (Hs + np.swapaxes(Hs, 1, 2)), smax


def sigma_max_diag(M, x, bs):
    """``σ̄(D_l M D_r⁻¹)`` per frequency for the diagonal log-scalings ``x`` (n_freq, n_blocks)."""
    dl, dr = diag_scalings(x, bs)
    A = dl[:, :, None] * M / dr[:, None, :]
    return np.linalg.svd(A, compute_uv=False)[:, 0]


def damped_newton_step(Hs: np.ndarray, g: np.ndarray, n_log: int) -> tuple[np.ndarray, np.ndarray]:
    """Regularised Newton direction ``−Hs⁻¹ g`` per row (``Hs`` (m, k, k) is PSD up to rounding;
    its spectrum is clipped below), shortened so that no log-scaling — the first ``n_log`` of the
    ``k`` variables — moves by more than 2 (a factor e²) per iteration.  Returns ``(step (m, k),
    dec (m,))`` with ``dec = −gᵀ step`` the squared Newton decrement."""
    w, U = np.linalg.eigh(Hs)
    wmax = np.maximum(np.max(np.abs(w), axis=1, keepdims=True), 1e-300)
    w = np.maximum(w, 1e-12 * wmax + 1e-300)
    step = -np.einsum("fij,fj,fkj,fk->fi", U, 1.0 / w, U, g)
    big = np.max(np.abs(step[:, :n_log]), axis=1) if n_log else np.zeros(step.shape[0])
    step = step * np.minimum(1.0, 2.0 / np.maximum(big, 1e-300))[:, None]
    return step, -np.einsum("fi,fi->f", g, step)


def backtrack(value, z: np.ndarray, step: np.ndarray, F: np.ndarray, dec: np.ndarray, n_log: int):
    """Vectorised Armijo backtracking from the points ``z`` (m, k) along ``step``: each row's step
    is halved (at most 40 times) until ``value(rows, z_new) ≤ F − 1e-4 s dec`` for the rows still
    searching; the log-scalings (the first ``n_log`` variables) are kept in [−300, 300].  Returns
    ``(z_new, moved (m,) bool)``; a row that could not move keeps its point."""
    s = np.ones(len(z))
    done = np.zeros(len(z), bool)
    znew = z.copy()
    for _ in range(40):
        todo = np.nonzero(~done)[0]
        zt = z[todo] + s[todo, None] * step[todo]
        zt[:, :n_log] = np.clip(zt[:, :n_log], -300, 300)
        Ft = value(todo, zt)
        ok = np.isfinite(Ft) & (Ft <= F[todo] - 1e-4 * s[todo] * dec[todo])
        znew[todo[ok]] = zt[ok]
        done[todo[ok]] = True
        if np.all(done):
            break
        s[todo[~ok]] *= 0.5
    return znew, done


def upper_fast_diag(M: np.ndarray, bs: BlockStructure, lower_hint=None, t_max: float = 2e9,
                    t_factor: float = 10.0, max_newton: int = 30):
    """Diagonal-D upper bound for all frequencies at once; returns ``(upper, x)``.

    Valid for any structure (a diagonal ``d_i I`` commutes with every block kind), and the exact
    optimum of the D-scaling for full complex blocks.  The homotopy in ``t`` is run on the
    frequencies still active: a frequency stops when its exact σ̄ meets ``lower_hint`` (a valid
    lower bound, so it is then optimal) or when a ten-fold increase of ``t`` improves σ̄ by less
    than 1e-13 relative (the surrogate's minimiser has converged to σ̄'s).
    """
    nf = M.shape[0]
    N = len(bs)
    x = osborne(M, bs)
    best = sigma_max_diag(M, x, bs)
    xbest = x.copy()
    if N == 1:
        return best, xbest
    lh = np.zeros(nf) if lower_hint is None else np.asarray(lower_hint, float)
    alive = best > lh * (1 + 1e-12)
    stage_best = best.copy()
    t = 2.0
    while np.any(alive):
        p = t / 2.0
        idx = np.nonzero(alive)[0]
        Ma, xa = M[idx], x[idx]
        for _ in range(max_newton):
            if idx.size == 0:
                break
            F, g, Hs, smax = _surrogate(Ma, xa, bs, p)
            better = smax < best[idx]
            best[idx[better]] = smax[better]
            xbest[idx[better]] = xa[better]
            # a log-scaling step of more than e^2 per iteration is never needed after Osborne
            step, dec = damped_newton_step(Hs, g, N - 1)
            active = dec > 1e-15
            if not np.any(active):
                break
            # backtracking on the surrogate, only where still moving (the last block's x stays 0)
            sub = np.nonzero(active)[0]
            xs = xa[sub]

            def value(rows, z, xs=xs, sub=sub):
                return _surrogate(Ma[sub[rows]], np.concatenate([z, xs[rows, -1:]], axis=1), bs, p, derivs=False)[0]

            znew, done = backtrack(value, xs[:, :-1], step[sub], F[sub], dec[sub], N - 1)
            xa[sub] = np.concatenate([znew, xs[:, -1:]], axis=1)
            # frequencies whose line search could not move are converged for this t
            keep = np.ones(idx.size, bool)
            keep[sub[~done]] = False
            keep &= active
            x[idx] = xa
            idx, Ma, xa = idx[keep], Ma[keep], xa[keep]
        x[idx] = xa
        ids = np.nonzero(alive)[0]
        smax = sigma_max_diag(M[ids], x[ids], bs)
        better = smax < best[ids]
        best[ids[better]] = smax[better]
        xbest[ids[better]] = x[ids[better]]
        if t >= t_max:
            break
        alive[ids] = best[ids] > lh[ids] * (1 + 1e-12)
        if t >= 200.0:
            # a smooth optimum (simple top singular value) is reached once σ̄ stops improving;
            # at a kink the error falls ~1/t, so a 10x step in t still improves it visibly
            alive[ids] &= stage_best[ids] - best[ids] > 1e-13 * best[ids]
        stage_best = best.copy()
        t = min(t_factor * t, t_max)
    return best, xbest
