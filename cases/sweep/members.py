"""Random members of a model set, evaluated on a frequency grid: the worker side of a Monte-Carlo sweep.

Members are stable real-rational perturbations on the boundary ``‖Δ̄‖∞ = 1`` (where the supremum
over a full complex block is attained, by the maximum-modulus principle), block by block:

* full ``r × c`` block: ``Δ̄(s) = U diag(a_1(s), …, a_m(s)) Vᵀ`` with random orthonormal real
  ``U`` (r × m), ``V`` (c × m), ``m = min(r, c)``, and independent all-passes ``a_k``;
* repeated complex scalar: ``a(s) I``;
* real scalar: ``δ I``, ``δ`` uniform in ``[−1, 1]`` (interior points matter for real parameters).

An all-pass is ``± Π_{i=1,2} (p_i − s)/(p_i + s)`` with ``p_i`` log-uniform over the grid's decades
(one decade beyond each end), or in discrete time ``± Π (z⁻¹ − q_i)/(1 − q_i z⁻¹)`` with ``q_i``
uniform in ``(−1, 1)``.  Each batch draws from its own stream ``SeedSequence(seed, spawn_key=(batch,))``,
so the samples do not depend on how the batches are spread over workers.

A member ``P = F_u(H, W_γ Δ̄)`` (Oomen 2014 eq. (7)) and its weighted closed loop
``W T(P, C) V`` with ``T(P, C) = [P; I](I + C P)^{-1}[C, I]`` (Oomen eq. (5)) are evaluated here
from the set's frequency data — deliberately not through :func:`uncertainty.closed_loop_matrix`,
the map the skewed-μ bound is computed on, so that the check is independent of it.  This module
needs only NumPy, so a sandbox process starts fast.
"""

from __future__ import annotations

import numpy as np

__all__ = ["sample_members", "monte_carlo_row"]


def _points(omega: np.ndarray, dt: float) -> np.ndarray:
    return np.exp(1j * omega * dt) if dt > 0 else 1j * omega


def _allpass(lam: np.ndarray, dt: float, omega: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One random stable all-pass of order 2 evaluated at the points ``lam`` (s or z)."""
    sign = rng.choice((-1.0, 1.0))
    if dt > 0:
        zi = 1.0 / lam
        return sign * np.prod([(zi - q) / (1 - q * zi) for q in rng.uniform(-0.999, 0.999, 2)], axis=0)
    pos = omega[omega > 0]
    lo, hi = (np.log10(pos.min()) - 1, np.log10(pos.max()) + 1) if pos.size else (-1.0, 1.0)
    return sign * np.prod([(p - lam) / (p + lam) for p in 10.0 ** rng.uniform(lo, hi, 2)], axis=0)


def _orthonormal(rng: np.random.Generator, n: int, m: int) -> np.ndarray:
    q, r = np.linalg.qr(rng.standard_normal((n, m)))
    return q * np.sign(np.diag(r))


def sample_members(blocks, omega, dt: float, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` random normalised perturbations ``Δ̄_k(jω)`` (see the module doc), shape
    ``(n, n_freq, n_rows, n_cols)``; each is the response of a stable real-rational ``Δ̄_k`` with
    ``‖Δ̄_k‖∞ ≤ 1``.  ``blocks``: ``(kind, rows, cols)`` per block, kinds as in
    :class:`synthesis.mu.Block`; ``omega`` in rad/s; ``dt`` the sample time (0: continuous)."""
    omega = np.asarray(omega, float).ravel()
    lam = _points(omega, dt)
    n_rows, n_cols = sum(b[1] for b in blocks), sum(b[2] for b in blocks)
    out = np.zeros((n, omega.size, n_rows, n_cols), complex)
    for k in range(n):
        r0 = c0 = 0
        for kind, rows, cols in blocks:
            sl = (k, slice(None), slice(r0, r0 + rows), slice(c0, c0 + cols))
            if kind == "real":
                out[sl] = rng.uniform(-1.0, 1.0) * np.eye(rows)
            elif kind == "repeated_complex":
                out[sl] = _allpass(lam, dt, omega, rng)[:, None, None] * np.eye(rows)
            else:
                m = min(rows, cols)
                U, V = _orthonormal(rng, rows, m), _orthonormal(rng, cols, m)
                a = np.stack([_allpass(lam, dt, omega, rng) for _ in range(m)], axis=1)     # (n_freq, m)
                out[sl] = np.einsum("im,fm,jm->fij", U, a, V)
            r0, c0 = r0 + rows, c0 + cols
    return out


def monte_carlo_row(task) -> dict:
    """Row of one batch: per-frequency maximum over its members of ``σ̄(W T(P, C) V)``, the batch's
    largest peak and the index of the member that reached it.

    ``task.data``: ``H`` (n_freq, n_cols + ny, n_rows + nu), ``wg`` (n_freq,) the bound ``W_γ(jω)``,
    ``C`` (n_freq, nu, ny), ``W``/``V`` (n_freq, ny+nu, ny+nu), ``omega``, ``dt``, ``blocks``;
    settings ``seed``, ``batch``, ``samples``.  Raises ``ValueError`` if a member's LFT is ill-posed.
    """
    d, opt = task.data, task.options
    rng = np.random.default_rng(np.random.SeedSequence(opt["seed"], spawn_key=(opt["batch"],)))
    Dbar = sample_members(d["blocks"], d["omega"], d["dt"], opt["samples"], rng)
    Hf, Cf, Wf, Vf = d["H"], d["C"], d["W"], d["V"]
    nf, nu, ny = Cf.shape
    nr, nc = Dbar.shape[2:]
    H11, H12, H21, H22 = Hf[:, :nc, :nr], Hf[:, :nc, nr:], Hf[:, nc:, :nr], Hf[:, nc:, nr:]
    I_u = np.broadcast_to(np.eye(nu), (nf, nu, nu))
    CI = np.concatenate([Cf, I_u], axis=2)
    best = np.zeros(nf)
    peaks = np.empty(len(Dbar))
    for k, Db in enumerate(Dbar):
        D = d["wg"][:, None, None] * Db
        R = np.eye(nc) - H11 @ D
        if np.any(np.linalg.cond(R) > 1e12):
            raise ValueError(f"member {k} of batch {opt['batch']}: ill-posed LFT (I − H11 Δ singular)")
        P = H22 + H21 @ D @ np.linalg.solve(R, H12)
        T = np.concatenate([P, I_u], axis=1) @ np.linalg.solve(I_u + Cf @ P, CI)
        s = np.linalg.svd(Wf @ T @ Vf, compute_uv=False)[:, 0]
        best = np.maximum(best, s)
        peaks[k] = s.max()
    k = int(np.argmax(peaks))
    return {"samples": len(Dbar), "max_per_frequency": best.tolist(), "peak": float(peaks[k]), "worst_member": k}
