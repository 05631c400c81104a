"""Dynamic overbound ``W_γ`` of a validation bound γ(ω) (Oomen et al. 2014, Sec. IV-E3, eq. (30)).

``P_dyn = {P ∈ P_RCR : ‖W_γ^{-1} Δ‖∞ ≤ 1}`` contains the true system when ``|W_γ(jω_i)| ≥ γ(ω_i)``
at every validation frequency (Nevanlinna–Pick argument of the paper's ref. [35]).  The fit itself is
:func:`synthesis.magfit.overbound_fit` (one-sided log-Chebyshev magnitude fit, stable and minimum
phase, ``min_i |W_γ|/γ_i ≥ 1`` certified), not re-implemented here; this module adds the static bound
``sup γ`` (the set ``P_sta``), the tightness report and an independent re-check.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from synthesis.certificate import Certificate, Check
from synthesis.lti import freqresp, is_stable, poles
from synthesis.magfit import MagFit, overbound_fit
from synthesis.norms import hinfnorm

__all__ = ["Overbound", "overbound"]


@dataclass(frozen=True)
class Overbound:
    """``W`` (SISO StateSpace, stable, minimum phase, ``|W(jω_i)| ≥ γ_i``), ``order``, ``static``
    (``sup_i γ_i``), ``max_ratio`` / ``mean_ratio`` (of ``|W(jω_i)|/γ_i`` over the data, ≥ 1: the
    tightness), ``static_max_ratio`` / ``static_mean_ratio`` (the same for the constant ``sup γ``),
    ``fit`` (the :class:`synthesis.magfit.MagFit`), ``certificate`` (re-evaluated here), ``peak``
    (``‖W_γ‖∞`` over the whole axis, AB13DD; ``P_dyn ⊆ P_sta`` iff ``peak ≤ static``)."""

    W: control.StateSpace
    order: int
    static: float
    max_ratio: float
    mean_ratio: float
    static_max_ratio: float
    static_mean_ratio: float
    fit: MagFit
    certificate: Certificate
    peak: float


def overbound(omega, gamma, order: int | None = 2, *, dt: float = 0.0, max_order: int = 4,
              floor: float | None = None, cap: float | None = None, **fit_kwargs) -> Overbound:
    """Stable, minimum-phase ``W_γ`` of low order with ``|W_γ(jω_i)| ≥ γ(ω_i)`` as tight as possible.

    ``omega`` (m,) rad/s, strictly increasing (sort and merge grids first, e.g. ``ValidationBound.omega``);
    ``gamma`` (m,) ≥ 0; ``order``: McMillan degree, or ``None`` to let the fit pick the lowest good
    order up to ``max_order``; ``dt``: sample time of the data (0 = continuous).  ``floor``: zero
    bounds are raised to ``floor`` (default ``1e-9 · max γ``) because a log fit needs ``γ > 0``.
    ``cap``: also require ``‖W_γ‖∞ ≤ cap`` (``> sup γ``; e.g. ``sup γ (1 + 1e-4)`` so that
    ``P_dyn ⊆ P_sta`` up to that factor, which the paper's ordering of the two sets assumes); the
    fit imposes it on a grid and the certificate re-checks it by an H∞ norm (AB13DD) to 1e-6.
    Other keywords go to :func:`synthesis.magfit.overbound_fit`.

    Returns :class:`Overbound`.  Raises ``ValueError`` on NaN/inf or negative γ, mismatched
    lengths, all-zero γ, or a bad frequency grid (from the fit).
    """
    omega = np.asarray(omega, float).ravel()
    gamma = np.asarray(gamma, float).ravel()
    if omega.shape != gamma.shape:
        raise ValueError(f"omega has {omega.size} points but gamma has {gamma.size}")
    if not np.all(np.isfinite(gamma)):
        raise ValueError("gamma contains NaN or infinite entries")
    if np.any(gamma < 0):
        raise ValueError("gamma must be non-negative")
    gmax = float(gamma.max(initial=0.0))
    if gmax <= 0:
        raise ValueError("gamma is zero everywhere: the static bound 0 needs no dynamic overbound")
    g = np.maximum(gamma, 1e-9 * gmax if floor is None else float(floor))
    if cap is not None and not cap > gmax:
        raise ValueError(f"cap = {cap} must exceed sup γ = {gmax:.6g}")
    fit = overbound_fit(omega, g, order, dt=dt, max_order=max_order, upper=cap, **fit_kwargs)
    W = fit.W
    # independent re-check of the claims (the fit's certificate is not trusted blindly)
    mag = np.abs(freqresp(W, omega)[:, 0, 0])
    ratio = mag / g
    Wi_poles = np.linalg.eigvals(_zeros_matrix(W)) if W.nstates else np.zeros(0)
    minphase = _in_region(Wi_poles, dt)
    checks = (
        Check("|W_γ| ≥ γ at every data point", bool(np.all(mag >= gamma)), float(ratio.min()), 1.0),
        Check("W_γ stable", W.nstates == 0 or is_stable(W), detail=f"poles {np.round(poles(W), 6)}"),
        Check("W_γ minimum phase (invertible feedthrough, stable zeros)", minphase),
        Check("magfit certificate", fit.certificate.passed),
    )
    peak = float(hinfnorm(W)[0])
    if cap is not None:
        checks += (Check("‖W_γ‖∞ ≤ cap", bool(peak <= cap * (1 + 1e-6)), peak, float(cap),
                         "AB13DD peak of |W_γ| over the whole axis"),)
    return Overbound(W=W, order=fit.order, static=gmax, max_ratio=float(ratio.max()),
                     mean_ratio=float(ratio.mean()), static_max_ratio=float((gmax / g).max()),
                     static_mean_ratio=float((gmax / g).mean()), fit=fit, certificate=Certificate(checks), peak=peak)


def _zeros_matrix(W) -> np.ndarray:
    """``A − B D^{-1} C``: its eigenvalues are the zeros of the SISO ``W`` (the poles of ``W^{-1}``)."""
    A, B, C, D = (np.asarray(M, float) for M in (W.A, W.B, W.C, W.D))
    if abs(D[0, 0]) <= 1e-300:
        return np.full_like(A, np.inf)
    return A - B @ C / D[0, 0]


def _in_region(z, dt) -> bool:
    if z.size == 0:
        return True
    if not np.all(np.isfinite(z)):
        return False
    return bool(np.all(np.abs(z) < 1)) if dt else bool(np.all(z.real < 0))
