"""The D-K loop of :func:`musyn`, its input checks and its stop rule."""

from __future__ import annotations

import sys
import time
from typing import Callable

import numpy as np

from ..lti import as_ss, freqresp, lft_lower, partition, stability_margin
from .certify import finish
from .grids import check_grid
from .result import DKStep, MusynResult
from .scalings import as_structure, fit_scalings, fit_summary, scalar_slots, scaled_plant
from .search import direct_search
from .steps import hinfsyn_k_step, magfit_d_fit, mu_d_step, sb10ad_k_step


def stop_rule(value, prev, tol, stop_on_increase, name, it) -> str | None:
    """Why a D-K loop stops after iteration ``it`` (the monitored ``value`` vs its previous one), or None."""
    if prev is None:
        return None
    if value > prev and stop_on_increase:
        return f"{name} increased at iteration {it}"
    if abs(value - prev) < tol * prev:
        return f"converged (relative {name} change < {tol:g})"
    return None


def default_log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def setup_problem(P, blocks, nmeas, ncon, omega, max_iter, k_step, d_step, d_fit, max_order, fit_factor,
                  check_factor):
    """Validated inputs of :func:`musyn` / :func:`skewed_musyn`: ``(P, bs, dt, omega, kfun, dfun,
    ffun, slots, om_fit)``; raises ``ValueError`` naming the bad argument."""
    P = as_ss(P, "plant P")
    partition(P, nmeas, ncon)
    bs = as_structure(blocks)
    dt = float(P.dt or 0)
    if omega is None:
        omega = (np.logspace(-3, 3, 61) if dt == 0 else
                 np.logspace(np.log10(np.pi / dt) - 4, np.log10(np.pi / dt), 61))
    omega = np.asarray(omega, float).ravel()
    if omega.size < 2 or not np.all(np.isfinite(omega)) or np.any(np.diff(omega) <= 0) or omega[0] < 0:
        raise ValueError("omega must be a finite, strictly increasing, non-negative grid of >= 2 points")
    if dt > 0 and omega[-1] * dt > np.pi * (1 + 1e-12):
        raise ValueError(f"omega exceeds the Nyquist frequency pi/dt = {np.pi / dt:.6g} rad/s")
    if int(check_factor) != check_factor or check_factor < 10:
        raise ValueError(f"check_factor must be an integer >= 10, got {check_factor}")
    if max_iter < 1:
        raise ValueError(f"max_iter must be >= 1, got {max_iter}")
    nz, nw = P.noutputs - nmeas, P.ninputs - ncon
    if bs.n_cols != nz or bs.n_rows != nw:
        raise ValueError(f"blocks have {bs.n_cols} outputs x {bs.n_rows} inputs but P has {nz} "
                         f"performance/uncertainty outputs and {nw} inputs")
    if isinstance(k_step, str):
        if k_step == "riccati":
            kfun = sb10ad_k_step
        elif k_step in ("lmi", "hinfsyn-riccati"):
            kfun = hinfsyn_k_step("lmi" if k_step == "lmi" else "riccati")
        else:
            raise ValueError(f"unknown k_step {k_step!r}; use 'riccati', 'lmi', 'hinfsyn-riccati' or a callable")
    else:
        kfun = k_step
    dfun = mu_d_step(d_step) if isinstance(d_step, str) else d_step
    ffun = d_fit if d_fit is not None else magfit_d_fit(max_order)
    if int(fit_factor) != fit_factor or fit_factor < 1:
        raise ValueError(f"fit_factor must be a positive integer, got {fit_factor}")
    # the D-step and D-fit grid: the design grid refined fit_factor times (it contains omega), so the
    # fitted scalings are pinned between design points too
    om_fit = check_grid(omega, int(fit_factor)) if fit_factor > 1 else omega
    return P, bs, dt, omega, kfun, dfun, ffun, scalar_slots(bs), om_fit


def musyn(P, blocks, nmeas: int, ncon: int, omega=None, *, max_iter: int = 10, tol: float = 1e-3,
          k_step: str | Callable = "riccati", d_step: str | Callable = "fast",
          d_fit: Callable | None = None, max_order: int = 4, fit_weighting="uniform", fit_factor: int = 4,
          check_factor: int = 10, check_method: str = "fast", stop_on_increase: bool = True,
          relaxation: float = 1.0, search: int = 0, search_tie: bool = False,
          log: Callable[[str], None] | None = default_log) -> MusynResult:
    """D-K iteration for ``P`` with uncertainty structure ``blocks`` (see the module docstring).

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant, inputs ``[w_Δ; w; u]``, outputs ``[z_Δ; z; y]`` (``y``: last ``nmeas``,
        ``u``: last ``ncon``); the blocks (uncertainty blocks, then the performance block last)
        close the first outputs/inputs.  Continuous or discrete.
    blocks : BlockStructure or list
        As ``BlockStructure.from_list`` (e.g. ``[[1, 1], [1, 1], [2, 2]]``).
    omega : array, rad/s
        Design grid (default ``logspace(-3, 3, 61)``; discrete: up to Nyquist).
    max_iter, tol : int, float
        At most ``max_iter`` K-steps; stop when ``|μ_k − μ_{k−1}| < tol μ_{k−1}``.
    k_step : "riccati" | "lmi" | "hinfsyn-riccati" | callable(Ps, nmeas, ncon) -> (K, gamma)
    d_step : "fast" | "lmi" | "slicot" | callable(N, blocks) -> MuBounds
    d_fit : callable(omega, mag, dt, weights) -> MagFit, default ``magfit_d_fit(max_order)``.
    max_order : int
        Highest D-fit order per scalar (automatic selection below it; default 4).
    fit_weighting : "uniform" (default), "mu" (see :func:`_fit_weights`) or callable(mu) -> weights.
        On the distillation problem uniform weighting does better: the D-scales away from the μ
        peak shape the next K-step too.
    fit_factor : int
        The D-step and D-fit run on the design grid refined ``fit_factor`` times (default 4,
        containing it; ``result.omega_fit``); ``history.mu`` is the peak there.
    relaxation : float
        Update of the scaling data in log space, ``d ← d_prev (d_step / d_prev)^relaxation``
        (1 = plain D-K iteration).
    search : int
        After the D-K loop, a budget of K-steps for a direct (Nelder–Mead) search of
        ``min_K ‖D_l F_l(P, K) D_r⁻¹‖∞`` over the pole/zero-section parameters of the scalings,
        started at the best controller's fitted D-scales (0 = off).  Every parameter value is a
        stable, minimum-phase scaling, so each point is a valid μ upper bound; the result is kept
        only if its μ on the D-step grid is lower, and is logged as one ``kind="search"`` entry.
    search_tie : bool
        Search one scaling shared by all scaled scalars (started at the geometric mean of their
        fits) — fewer parameters; valid for any structure (a common ``d`` commutes with every
        block) but a restriction of the D set.
    check_factor : int ≥ 10
        Density of the final check grid relative to ``omega``.
    stop_on_increase : bool
        Stop at the first μ increase (the best controller is kept either way).
    log : callable(str) or None
        One line per iteration (default: stderr).

    Returns :class:`MusynResult`.  Raises ``ValueError`` for bad sizes/grids, ``RuntimeError``
    when the first K-step fails (no stabilising controller).
    """
    t_start = time.perf_counter()
    P, bs, dt, omega, kfun, dfun, ffun, slots, om_fit = setup_problem(
        P, blocks, nmeas, ncon, omega, max_iter, k_step, d_step, d_fit, max_order, fit_factor, check_factor)
    say = log or (lambda _m: None)

    history: list[DKStep] = []
    fits = None
    best = None  # (mu, iteration, K, gamma, fits, bounds, next fits)
    stop = "max_iter"
    for it in range(1, max_iter + 1):
        t0 = time.perf_counter()
        Ps = scaled_plant(P, bs, nmeas, ncon, fits)
        try:
            K, gamma = kfun(Ps, nmeas, ncon)
        except Exception as exc:
            if best is None:
                raise RuntimeError(f"first K-step failed (no stabilising controller found): {exc}") from exc
            stop = f"K-step failed at iteration {it}: {exc}"
            say(f"dk {it:2d}: K-step failed ({exc}); stopping")
            break
        cl = lft_lower(P, K, nmeas, ncon)
        if stability_margin(cl) <= 0:
            stop = f"closed loop unstable at iteration {it}"
            if best is None:
                raise RuntimeError("first K-step: closed loop with the unscaled plant is unstable")
            break
        mb = dfun(freqresp(cl, om_fit), bs)
        mu_peak = float(np.max(mb.upper))
        orders, errs = fit_summary(fits)
        # fit this K's D-scales now (they are also the result's "next" scalings)
        new_fits = fit_scalings(mb, bs, slots, ffun, om_fit, dt, fit_weighting, fits, relaxation)
        secs = time.perf_counter() - t0
        history.append(DKStep(it, float(gamma), mu_peak, orders, errs, secs))
        say(f"dk {it:2d}: gamma {gamma:.5f}  mu {mu_peak:.5f}  orders {list(orders)}  {secs:5.2f} s")
        prev = history[-2].mu if len(history) > 1 else None
        if best is None or mu_peak < best[0]:
            best = (mu_peak, it, K, float(gamma), tuple(fits) if fits else (), mb, new_fits)
        why = stop_rule(mu_peak, prev, tol, stop_on_increase, "mu", it)
        if why:
            stop = why
            break
        fits = new_fits

    mu_d, it_best, K, gamma, used_fits, mb_design, next_fits = best
    used_W = tuple(f.W for f in used_fits)
    if search > 0 and slots:
        t0 = time.perf_counter()
        start = next_fits
        sW, sK, sg, nev = direct_search(P, bs, nmeas, ncon, kfun, start, search, search_tie,
                                        om_fit, ffun, dt, say)
        if sK is not None and stability_margin(lft_lower(P, sK, nmeas, ncon)) > 0:
            mb = dfun(freqresp(lft_lower(P, sK, nmeas, ncon), om_fit), bs)
            mu_s = float(np.max(mb.upper))
            orders = tuple(int(W.nstates) for W in sW)
            secs = time.perf_counter() - t0
            history.append(DKStep(len(history) + 1, float(sg), mu_s, orders, (), secs, "search"))
            say(f"dk {len(history):2d}: gamma {sg:.5f}  mu {mu_s:.5f}  orders {list(orders)}  "
                f"{secs:5.2f} s  (direct search, {nev} K-steps)")
            if mu_s < mu_d:
                next_fits = fit_scalings(mb, bs, slots, ffun, om_fit, dt, fit_weighting)
                mu_d, it_best, K, gamma, used_W, mb_design = mu_s, len(history), sK, float(sg), tuple(sW), mb
                stop += f"; then direct search ({nev} K-steps)"
    return finish(P, K, bs, slots, used_W, omega, om_fit, nmeas, ncon, gamma, check_factor, check_method,
                  history=history, it_best=it_best, next_fits=next_fits, stop=stop, mb_design=mb_design,
                  t_start=t_start, say=say)
