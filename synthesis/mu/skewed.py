"""Skewed μ (Oomen et al. 2014, eq. (32)): the worst-case gain of the performance channel with the
uncertainty size fixed at 1, by bisection on the μ bounds of the scaled matrix ``S_α M``."""

from __future__ import annotations

import time

import numpy as np

from ..core.certificate import Certificate, Check
from ..core.numerics import STRUCTURE_RTOL, bisect_log
from .bounds import mu_bounds
from .certificate import structure_residual
from .inputs import default_rng, frequency_data, method_options
from .lower import lower_bound
from .result import SkewedMu
from .scalings import upper_bound_value
from .structure import BlockStructure, as_structure, scalar_only
from .upper_fast import upper_fast_diag
from .upper_fast_dg import upper_fast_dg_multistart


def scale_performance(M, blocks, alpha) -> np.ndarray:
    """``S_α M`` (Oomen et al. 2014, eq. (32)): the rows of ``M`` (n_freq, n_cols, n_rows) that
    close the performance block of ``blocks`` divided by ``alpha`` (a scalar or (n_freq,)), so that
    ``μ_Δ(S_α M) ≤ 1`` says the worst-case performance gain is at most α.  Returns a new array.
    Raises ``ValueError`` when no block is marked ``performance``."""
    bs = as_structure(blocks)
    if bs.performance_index is None:
        raise ValueError("scale_performance needs a performance block: build the structure with "
                         "BlockStructure.from_list(..., performance=index)")
    cs = bs.col_slices[bs.performance_index]
    Ms = np.array(M, dtype=complex)
    Ms[:, cs, :] = Ms[:, cs, :] / np.broadcast_to(np.asarray(alpha, float), Ms.shape[:1])[:, None, None]
    return Ms


def skewed_mu(M, blocks, method: str = "fast", omega=None, lower: bool = True, solver: str | None = None,
              rng=None, rtol: float = 1e-7, tol: float = 1e-8) -> SkewedMu:
    """Skewed structured singular value (Oomen et al. 2014, eq. (32)) per frequency.

    With ``Δ = diag(Δ_u, Δ_p)`` (``Δ_p`` the block marked ``performance``), the main-loop theorem
    gives ``μ_Δ(S_α M) < 1  ⇔  μ_u(M_uu) < 1 and sup_{σ̄(Δ_u) ≤ 1} σ̄(F_u(M, Δ_u)) < α``, where
    ``S_α`` divides M's performance rows by α.  So

        μ_s(M) = sup_{σ̄(Δ_u) ≤ 1} σ̄(F_u(M, Δ_u)) = inf{ α > 0 : μ_Δ(S_α M) ≤ 1 },

    the worst-case performance gain at that frequency with the uncertainty size fixed at 1.
    ``upper`` bisects (in log α, vectorised over frequencies) on the μ upper bound of ``method``:
    the returned value ``α`` has ``μ_upper(S_α M) ≤ 1`` proven by the returned scalings.  ``lower``
    bisects on the μ lower bound; a Δ with ``det(I − S_α M Δ) = 0`` and ``σ̄(Δ) ≤ 1`` gives
    ``Δ' = diag(Δ_u, Δ_p/α)`` destabilising M with ``σ̄(Δ_u) ≤ 1``, so ``μ_s ≥ 1/σ̄(Δ_p/α)``, and the
    bisection goes on from that value (above α where ``σ̄(Δ_u) < 1``).  Relative accuracy of the
    bisections: ``rtol``.

    Raises ``ValueError`` as :func:`mu_bounds`, and when no block is marked ``performance``.

    Examples
    --------
    >>> import numpy as np
    >>> from synthesis import BlockStructure, skewed_mu
    >>> M = np.array([[0.5, 1.0], [1.0, 0.0]])     # F_u(M, δ) = δ / (1 - 0.5 δ): sup over |δ| <= 1 is 2
    >>> bs = BlockStructure.from_list([[1, 1], [1, 1]], performance=1)
    >>> sm = skewed_mu(M, bs)
    >>> round(float(sm.upper[0]), 3), round(float(sm.lower[0]), 3), sm.certificate.passed
    (2.0, 2.0, True)
    """
    t0 = time.perf_counter()
    bs = as_structure(blocks)
    pidx = bs.performance_index
    if pidx is None:
        raise ValueError("skewed_mu needs a performance block: build the structure with "
                         "BlockStructure.from_list(..., performance=index)")
    if len(bs) < 2:
        raise ValueError("skewed_mu needs at least one uncertainty block besides the performance block")
    method_options(method, bs, solver, rtol, tol, "skewed_mu")
    Mf, om = frequency_data(M, bs, omega, "skewed_mu")
    gen = default_rng(rng, "skewed_mu")
    nf = Mf.shape[0]

    def up_at(alpha, idx):
        Ms = scale_performance(Mf[idx], bs, alpha)
        if method == "fast" and scalar_only(bs):
            # the bisection only needs the values; the final α is re-certified through mu_bounds
            u, x = upper_fast_diag(Ms, bs)
            if bs.has_real:
                u = upper_fast_dg_multistart(Ms, bs, x, None)[0]
            return u, None
        r = mu_bounds(Ms, bs, method=method, lower=False, solver=solver)
        return r.upper, r

    # bracket: grow α until μ_upper(S_α M) ≤ 1 (impossible where RS is not proven)
    smax = np.linalg.svd(Mf, compute_uv=False)[:, 0]
    hi = np.maximum(smax, 1e-12) * 2.0
    ok = np.zeros(nf, bool)
    for _ in range(40):
        idx = np.nonzero(~ok)[0]
        if idx.size == 0:
            break
        u, _ = up_at(hi[idx], idx)
        good = u <= 1.0
        ok[idx[good]] = True
        hi[idx[~good]] *= 4.0
    lo = hi / 4.0
    # shrink lo until μ_upper > 1 (or α is negligible)
    low_ok = np.zeros(nf, bool)
    for _ in range(60):
        idx = np.nonzero(ok & ~low_ok)[0]
        if idx.size == 0:
            break
        u, _ = up_at(lo[idx], idx)
        above = u > 1.0
        low_ok[idx[above]] = True
        shrink = idx[~above]
        hi[shrink] = lo[shrink]
        lo[shrink] /= 4.0
        tiny = lo < 1e-14 * np.maximum(smax, 1e-300)
        low_ok |= tiny & ok
    on = np.nonzero(ok)[0]
    if on.size:
        hi[on] = bisect_log(lambda x, i: up_at(x, on[i])[0] <= 1.0, lo[on], hi[on], rtol)
    upper = np.where(ok, hi, np.inf)
    alpha_cert = np.where(ok, hi, 1.0)
    final = mu_bounds(scale_performance(Mf, bs, alpha_cert), bs, method=method, lower=False, solver=solver)
    D_left, D_right, G = final.D_left, final.D_right, final.G

    # lower bound: largest α with μ_lower(S_α M) >= 1, with the Δ it certifies
    lower_s = np.zeros(nf)
    Delta = np.zeros((nf, bs.n_rows, bs.n_cols), complex)
    rs_p, cs_p = bs.row_slices[pidx], bs.col_slices[pidx]
    unc = np.ones(bs.n_rows, bool)
    unc[rs_p] = False

    def low_at(alpha, idx):
        Ms = scale_performance(Mf[idx], bs, alpha)
        return lower_bound(Ms, bs, gen, 6, 150)

    def record(alpha, idx, lvals, Dl):
        valid = lvals >= 1.0
        if not np.any(valid):
            return valid
        D = Dl[valid].copy()
        D[:, :, cs_p] /= alpha[valid][:, None, None]  # Δ' = Δ S_α
        Du = D[:, unc][:, :, np.r_[0:cs_p.start, cs_p.stop:bs.n_cols]]
        nu = np.linalg.svd(Du, compute_uv=False)[:, 0] if Du.size else np.zeros(D.shape[0])
        npf = np.linalg.svd(D[:, rs_p, cs_p], compute_uv=False)[:, 0]
        val = np.where((nu <= 1 + 1e-12) & (npf > 0), 1.0 / np.maximum(npf, 1e-300), 0.0)
        ii = idx[valid]
        better = val > lower_s[ii]
        lower_s[ii[better]] = val[better]
        Delta[ii[better]] = D[better]
        return valid

    if lower:
        # robust stability lost (μ_lower of the uncertainty part ≥ 1) means μ_s = ∞
        bsu = BlockStructure(tuple(b for i, b in enumerate(bs) if i != pidx))
        rows_u = np.nonzero(unc)[0]
        cols_u = np.r_[0:cs_p.start, cs_p.stop:bs.n_cols]
        lu, Du = lower_bound(Mf[:, cols_u][:, :, rows_u], bsu, gen, 6, 150)
        lost = lu >= 1.0
        if np.any(lost):
            Dfull = np.zeros((int(lost.sum()), bs.n_rows, bs.n_cols), complex)
            Dfull[:, rows_u[:, None], cols_u[None, :]] = Du[lost]
            Delta[lost] = Dfull
            lower_s[lost] = np.inf
        a_hi = np.where(np.isfinite(upper), upper, hi) * (1 + 1e-6)
        a_lo = np.zeros(nf)

        def raise_lower_end(ii):
            # a success at α certifies the value its Δ gives, usually well above α: the bisection
            # goes on from there (capped at the bracket's top, where the search then stops)
            lo_b[ii] = np.minimum(np.maximum(lo_b[ii], lower_s[ii]), a_hi_b[ii])
        active = ~lost
        idx = np.nonzero(active)[0]
        if idx.size:
            lv, Dl = low_at(a_hi[idx], idx)
            v = record(a_hi[idx], idx, lv, Dl)
            a_lo[idx[v]] = a_hi[idx[v]]
            a_hi_b = a_hi.copy()
            # initial lower end of the bracket
            lo_b = np.where(a_lo > 0, a_lo, a_hi / 4.0)
            done = a_lo > 0
            for _ in range(40):
                ii = np.nonzero(active & ~done)[0]
                if ii.size == 0:
                    break
                lv, Dl = low_at(lo_b[ii], ii)
                v = record(lo_b[ii], ii, lv, Dl)
                done[ii[v]] = True
                raise_lower_end(ii[v])
                a_hi_b[ii[~v]] = lo_b[ii[~v]]
                lo_b[ii[~v]] /= 4.0
                tiny = lo_b < 1e-14 * np.maximum(smax, 1e-300)
                done |= tiny
            for _ in range(200):
                ii = np.nonzero(active & done & (a_hi_b / np.maximum(lo_b, 1e-300) - 1 > rtol) & (lo_b > 0))[0]
                if ii.size == 0:
                    break
                mid = np.sqrt(lo_b[ii] * a_hi_b[ii])
                lv, Dl = low_at(mid, ii)
                v = record(mid, ii, lv, Dl)
                lo_b[ii[v]] = mid[v]
                raise_lower_end(ii[v])
                a_hi_b[ii[~v]] = mid[~v]

    # certificate
    checks = []
    fin = np.isfinite(upper)
    r = float(np.max(np.where(fin, lower_s / np.where(fin, upper, 1.0), 0.0)))
    checks.append(Check("lower <= upper", r <= 1 + tol, r, 1 + tol))
    reval = upper_bound_value(scale_performance(Mf, bs, alpha_cert), D_left, D_right, G)
    worst = float(np.max(np.where(fin, reval, 0.0)))
    checks.append(Check("upper certified", worst <= 1 + tol, worst, 1 + tol,
                        "max μ bound of S_α M re-evaluated from the scalings at α = upper"))
    pos = lower_s > 0
    if np.any(pos):
        Dp, Mp = Delta[pos], Mf[pos]
        smin = np.linalg.svd(np.eye(bs.n_cols) - Mp @ Dp, compute_uv=False)[:, -1]
        sD = np.linalg.svd(Dp, compute_uv=False)[:, 0]
        sM = np.linalg.svd(Mp, compute_uv=False)[:, 0]
        sing = float(np.max(smin / (1 + sM * sD)))
        checks.append(Check("Delta singular", sing <= tol, sing, tol, "σ_min(I − MΔ)/(1+σ̄(M)σ̄(Δ))"))
        cols_u = np.r_[0:cs_p.start, cs_p.stop:bs.n_cols]
        Du = Dp[:, unc][:, :, cols_u]
        nu = float(np.max(np.linalg.svd(Du, compute_uv=False)[:, 0])) if Du.size else 0.0
        checks.append(Check("Delta uncertainty <= 1", nu <= 1 + STRUCTURE_RTOL, nu, 1 + STRUCTURE_RTOL))
        npf = np.linalg.svd(Dp[:, rs_p, cs_p], compute_uv=False)[:, 0]
        lp = lower_s[pos]
        fl = np.isfinite(lp)
        err = float(np.max(np.abs(npf[fl] * lp[fl] - 1))) if np.any(fl) else 0.0
        checks.append(Check("lower = 1/σ̄(Delta_perf)", err <= tol, err, tol))
        st = structure_residual(Dp, bs)
        checks.append(Check("Delta structured", st <= STRUCTURE_RTOL, st, STRUCTURE_RTOL))
    cert = Certificate(tuple(checks))
    return SkewedMu(
        omega=om, upper=upper, lower=lower_s, D_left=D_left, D_right=D_right, G=G, Delta=Delta, method=method,
        seconds=time.perf_counter() - t0, certificate=cert, blocks=bs,
    )
