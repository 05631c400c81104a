"""The final check of a D-K result: μ on the dense check grid with its lower bound, and the
certificate's checks."""

from __future__ import annotations

import time

import numpy as np

from ..certificate import Certificate, Check
from ..lti import freqresp, lft_lower, poles, stability_margin
from ..mu import mu_bounds, skewed_mu
from .grids import check_grid, outside_band
from .result import MusynResult
from .scalings import fitted_bound, scale_perf_rows, siso_inverse


def finish(P, K, bs, slots, used_W, omega, om_fit, nmeas, ncon, gamma, check_factor, check_method, *,
           history, it_best, next_fits, stop, mb_design, t_start, say, alpha=None) -> MusynResult:
    """The result of :func:`musyn` / :func:`skewed_musyn` for the best controller ``K``: μ of
    ``F_l(P, K)`` on the check grid (≥ 10× denser than ``omega``, containing it) with the lower
    bound, and the checks of the certificate.  ``alpha``: skewed mode — the bounds are the skewed μ
    (:func:`synthesis.mu.skewed_mu`, last block = performance), the fitted scalings are checked on
    ``S_α N`` and ``α`` must bound the check-grid skewed μ.  ``upper`` is per frequency the smaller
    of two valid bounds in plain mode (``mu_bounds``' and ``σ̄(D_l N D_r⁻¹)`` with the fitted D)."""
    def bounds(N, lower):
        if alpha is None:
            return mu_bounds(N, bs, method=check_method, lower=lower)
        return skewed_mu(N, bs, method=check_method, lower=lower)

    label = "mu" if alpha is None else "skewed mu"
    dt = float(P.dt or 0)
    om_c = check_grid(omega, int(check_factor))
    if dt > 0:
        om_c = om_c[om_c * dt <= np.pi]
    cl = lft_lower(P, K, nmeas, ncon)
    margin = float(stability_margin(cl))
    Ncheck = freqresp(cl, om_c)
    bc = bounds(Ncheck, True)
    if alpha is not None:
        Ncheck = scale_perf_rows(Ncheck, bs, alpha)
    up_mu, lo = np.asarray(bc.upper), np.asarray(bc.lower)
    gap = float(np.max(np.min(np.abs(om_c[None, :] - omega[:, None]), axis=1) / np.maximum(omega, 1e-300)))
    # the fitted scalings themselves certify σ̄(D_l N D_r⁻¹) as a second, optimiser-free upper bound
    # per frequency; it also checks the K-step's γ independently of AB13DD
    up_fit = fitted_bound(Ncheck, bs, slots, used_W, om_c)
    up = np.minimum(up_mu, up_fit) if alpha is None else up_mu
    peak = float(np.max(up))
    checks = [
        Check("closed loop stable", margin > 0, margin, 0.0, "stability margin of F_l(P, K)"),
        Check("check grid contains design grid", bool(gap <= 1e-12), gap, 1e-12,
              f"max relative distance of a design frequency to the check grid ({om_c.size} points)"),
        Check(f"{label} lower <= upper", bool(np.all(lo <= up * (1 + 1e-6))), float(np.max(lo / up)), 1.0,
              "max lower/upper over the check grid"),
        Check("K-step gamma re-checked", bool(np.max(up_fit) <= gamma * (1 + 1e-6)), float(np.max(up_fit)),
              gamma, "max over the check grid of σ̄(D_l N D_r⁻¹) with the fitted D <= K-step γ"
              + ("" if alpha is None else f" (performance rows divided by α = {alpha:.6g})")),
    ]
    lo_b, hi_b = outside_band(omega, dt)
    om_out = np.r_[lo_b, hi_b]
    if om_out.size:
        mu_out = float(np.max(bounds(freqresp(cl, om_out), False).upper))
        checks.append(Check(f"{label} outside the design band", bool(mu_out <= peak * (1 + 1e-6)), mu_out,
                            peak, f"peak {label} upper on {om_out.size} points in the decade "
                            "beyond each end of the design grid <= the reported peak"))
    for lbl, W in zip((sl[2] for sl in slots), used_W):
        zp = np.r_[poles(W), poles(siso_inverse(W))]
        marg = (1 - np.max(np.abs(zp))) if dt > 0 else -np.max(zp.real) if zp.size else np.inf
        checks.append(Check(f"scaling {lbl} stable, minimum phase", bool(marg > 0), float(marg), 0.0,
                            "stability margin of the poles and zeros of d(s)"))
    cert_mu = getattr(bc, "certificate", None)
    if cert_mu is not None:
        checks.append(Check(f"{label} bounds certificate", bool(cert_mu.passed),
                            detail=f"{label} bounds on the check grid"))
    if alpha is not None:
        checks.append(Check("alpha certified by a scaled K-step", it_best > 1, detail=(
            "‖D S_α F_l(P, K) D⁻¹‖∞ ≤ 1 by the γ-iteration (continuum)" if it_best > 1 else
            "only the first, unscaled K-step succeeded: α is the fit-grid skewed μ")))
        checks.append(Check("skewed mu <= alpha", bool(peak <= alpha * (1 + 1e-6)), peak, alpha,
                            "check-grid skewed μ upper vs the K-step's level"))
    say(f"{'dk' if alpha is None else 'skewed dk'} done: best iteration {it_best}, "
        + ("" if alpha is None else f"alpha {alpha:.5f}, ")
        + f"{label} {peak:.5f} (check grid, {om_c.size} pts), lower {np.max(lo):.5f}; {stop}")
    return MusynResult(
        K=K, mu=peak, mu_lower=float(np.max(lo)), mu_omega=float(om_c[int(np.argmax(up))]), gamma=gamma,
        omega=omega, omega_check=om_c, bounds=bc, history=tuple(history), best_iteration=it_best,
        scalings=used_W, scaling_labels=tuple(sl[2] for sl in slots), next_scalings=next_fits,
        stop_reason=stop, certificate=Certificate(tuple(checks)),
        seconds=time.perf_counter() - t_start, design_bounds=mb_design, omega_fit=om_fit, alpha=alpha,
    )
