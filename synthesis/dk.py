"""μ-synthesis by D-K iteration (Doyle 1985; Skogestad & Postlethwaite 2005, §8.12; Packard &
Doyle 1993, §10), continuous and discrete time.

Each iteration alternates three swappable steps (plain callables, as in dkpy):

* **K-step** ``k_step(Ps, nmeas, ncon) -> (K, gamma)``: an H∞ controller for the *scaled* plant
  ``Ps = diag(D_l, I) P diag(D_r⁻¹, I)``; ``gamma = ‖D_l F_l(P, K) D_r⁻¹‖∞``.  Built-ins:
  ``"riccati"`` (SLICOT SB10AD in its bisection mode, see :func:`sb10ad_k_step`), ``"lmi"`` and
  ``"hinfsyn-riccati"`` (``synthesis.hinf.hinfsyn`` with that method).
* **D-step** ``d_step(N, blocks) -> MuBounds``: the μ upper bound of the closed loop
  ``N = F_l(P, K)(jω)`` with its scalings (``synthesis.mu.mu_bounds``, default ``method="fast"``),
  on the design grid refined ``fit_factor`` times.
* **D-fit** ``d_fit(omega, mag, dt, weights) -> MagFit``: a stable, minimum-phase rational fit of
  each scaling magnitude (``synthesis.magfit.magfit`` with automatic order selection up to
  ``max_order``).

Scalings.  With ``Δ = blockdiag(Δ_i)``, ``Δ_i`` of size ``rows_i × cols_i``, the closed loop
``N`` maps ``[w_Δ; w]`` (Σrows) to ``[z_Δ; z]`` (Σcols); the D-scales are ``D_l = blockdiag(d_i I_{cols_i})``
on the outputs and ``D_r = blockdiag(d_i I_{rows_i})`` on the inputs (so non-square full blocks get
differently sized identities per side), normalised so the **last** block has ``d = 1`` (the
performance block when it is last).  For a repeated scalar ``δ I_n`` the optimal scaling is a
full Hermitian matrix; this D-K iteration **restricts it to its diagonal** (each diagonal entry's
magnitude is fitted as its own scalar), which is conservative but keeps every D-fit a magnitude
fit; the μ reported at the end is always the full-structure bound of ``mu_bounds``.  Real blocks
are treated as complex in the D-K loop (complex μ-synthesis; no G-scales are fitted).

Stopping: relative μ change below ``tol``, a μ increase (the best controller so far is kept), or
``max_iter``.  Optionally (``search > 0``) the loop is followed by a direct derivative-free search
of the scalings' pole/zero parameters on the true objective ``min_K ‖D_l F_l(P, K) D_r⁻¹‖∞``, which
escapes the points where the alternation stalls.  Each iteration logs one line (iteration, γ,
μ peak, fit orders, seconds) through ``log``.  The final controller's μ is re-evaluated on a check grid at least 10× denser than the
design grid (and containing it), with the lower bound, so the reported peak is not an artefact of
the grid.
"""

from __future__ import annotations

import functools
import sys
import time
from dataclasses import dataclass, field
from typing import Callable

import control
import numpy as np

from .certificate import Certificate, Check
from .hinf import bisect_gamma, hinfsyn
from .lti import (as_ss, bilinear_to_continuous, bilinear_to_discrete, freqresp, is_discrete,
                  lft_lower, partition, poles, ss_data, stability_margin)
from .magfit import MagFit, magfit
from .norms import hinfnorm

__all__ = ["musyn", "skewed_musyn", "MusynResult", "DKStep", "scaled_plant", "sb10ad_k_step", "hinfsyn_k_step",
           "mu_d_step", "magfit_d_fit", "check_grid"]


# ------------------------------------------------------------------------------------ results


@dataclass(frozen=True)
class DKStep:
    """One D-K iteration: the K-step on the plant scaled by the fits of the previous D-step
    (``kind="dk"``), or the optional direct search on the scalings (``kind="search"``).

    ``gamma``: ‖scaled closed loop‖∞ of the K-step; ``mu``: peak μ upper bound on the design grid
    for this ``K``; ``orders``/``fit_errors``: the D-fits used by this K-step (one per scaled
    scalar, empty for the first, unscaled, step); ``seconds``: wall time of the iteration.
    """

    iteration: int
    gamma: float
    mu: float
    orders: tuple[int, ...]
    fit_errors: tuple[float, ...]
    seconds: float
    kind: str = "dk"
    alpha: float | None = None


@dataclass(frozen=True)
class MusynResult:
    """Result of :func:`musyn`.

    ``K``: best controller (``ncon × nmeas``, plant's ``dt``, positive feedback ``u = K y``).
    ``mu``: peak μ upper bound of ``F_l(P, K)`` on the check grid — per frequency the smaller of
    two valid bounds, ``mu_bounds``' and ``σ̄(D_l N D_r⁻¹)`` with ``K``'s own fitted scalings
    (``bounds.upper`` keeps the former alone); ``mu_lower``: peak lower bound
    there; ``mu_omega``: frequency (rad/s) of the upper peak.  ``omega``/``omega_check``: design and
    check grids; ``bounds``: the check-grid ``MuBounds``.  ``history``: tuple of :class:`DKStep`;
    ``best_iteration``: index (1-based) of ``K`` in it.  ``scalings``: the stable, minimum-phase
    SISO D-scales (``StateSpace``, one per scaled scalar) of the scaled plant that produced ``K``
    (empty if ``K`` came from the unscaled first step); ``scaling_labels``: which block / diagonal
    entry each belongs to; ``next_scalings``: the ``MagFit`` of ``K``'s own D-step data.
    ``stop_reason``; ``certificate``; ``seconds``.
    ``design_bounds``/``omega_fit``: ``K``'s D-step result and its grid (the D-scale data).
    ``alpha`` (:func:`skewed_musyn` only): the performance level certified by the K-step,
    ``‖D_l S_α F_l(P, K) D_r⁻¹‖∞ ≤ 1`` with the fitted scalings; ``mu``/``mu_lower`` are then the
    *skewed* μ bounds on the check grid (``mu ≤ alpha``).
    """

    K: control.StateSpace
    mu: float
    mu_lower: float
    mu_omega: float
    gamma: float
    omega: np.ndarray
    omega_check: np.ndarray
    bounds: object
    history: tuple[DKStep, ...]
    best_iteration: int
    scalings: tuple[control.StateSpace, ...]
    scaling_labels: tuple[str, ...]
    next_scalings: tuple[MagFit, ...]
    stop_reason: str
    certificate: Certificate
    seconds: float
    design_bounds: object = field(default=None, repr=False)
    omega_fit: np.ndarray | None = field(default=None, repr=False)
    alpha: float | None = None


# ------------------------------------------------------------------------------ the three steps


def sb10ad_k_step(P, nmeas: int, ncon: int, *, gtol: float = 1e-4, gamma0: float | None = None,
                  check: bool = True):
    """K-step by SLICOT SB10AD in its *bisection* mode (``job=1``), returning ``(K, gamma)``.

    Bisection only, because the scan refinement (``job=3``) drives γ so close to the optimum that
    the controller formulas become singular on scaled D-K plants (closed loops with norms in the
    thousands on the S&P distillation problem); with ``gtol = 1e-4`` the controller is within 0.01 %
    of optimal and well conditioned.  If that controller misses SB10AD's γ (near-singular Riccati
    solutions; SB10AD's bisection can also accept a γ below the optimum), the γ-iteration is redone
    here with verified steps: a trial γ counts as feasible only if the central controller (``job=4``)
    reaches it by AB13DD.
    ``gamma`` is re-evaluated by AB13DD on the scaled closed loop
    (``check=False`` skips that and the stability test and returns SB10AD's admissible γ: for
    ranking candidates in the direct search, whose winner is re-checked).
    Discrete plants are solved in the bilinear (Tustin) coordinate, which preserves the H∞ norm,
    and the controller is mapped back.  Raises ``RuntimeError`` if SB10AD fails or the closed loop is
    unstable.
    """
    import slycot

    P = as_ss(P, "scaled plant")
    disc = is_discrete(P)
    Pc = bilinear_to_continuous(P) if disc else P
    A, B, C, D = ss_data(Pc)
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    g0 = gamma0 if gamma0 is not None else 1e3 * max(1.0, float(np.linalg.norm(D, 2)))
    last = None
    for _ in range(6):
        try:
            out = slycot.sb10ad(n, m, p, ncon, nmeas, g0, A, B, C, D, job=1, gtol=gtol)
            break
        except slycot.exceptions.SlycotArithmeticError as exc:  # γ0 not admissible: raise it
            last = exc
            g0 *= 100.0
    else:
        raise RuntimeError(f"SB10AD K-step failed: {last}")
    g_est = float(out[0])

    def controller(o):
        K = control.ss(*o[1:5], 0)
        return bilinear_to_discrete(K, P.dt) if disc else K

    K = controller(out)
    if not check:
        # SB10AD's own admissible γ (its bisection's upper end): used only to rank candidates
        return K, g_est

    def achieved(K):
        cl = lft_lower(P, K, nmeas, ncon)
        return hinfnorm(cl)[0] if stability_margin(cl) > 0 else np.inf

    def admissible(gam):
        """Central controller at γ (job=4), accepted only if its AB13DD norm is ≤ γ (1 + 1e-3)."""
        try:
            o = slycot.sb10ad(n, m, p, ncon, nmeas, gam, A, B, C, D, job=4)
        except slycot.exceptions.SlycotArithmeticError:
            return None
        Kc = controller(o)
        gk = achieved(Kc)
        return (Kc, gk) if gk <= gam * (1 + 1e-3) else None

    g = achieved(K)
    if g <= g_est * (1 + 1e-2):
        return K, g
    # SB10AD's bisection ended on a nearly singular controller (Riccati condition ~1e-7) that misses
    # its γ, or accepted a γ below the optimum.  Redo the γ-iteration with every candidate verified:
    # the central controller at the trial γ must reach it (AB13DD), else the γ counts as infeasible.
    best = admissible(g_est * (1 + 1e-3))
    if best is not None:
        return best
    hi = g_est * (1 + 1e-2)
    for _ in range(12):
        best = admissible(hi)
        if best is not None:
            break
        hi *= 2.0
    else:
        raise RuntimeError("SB10AD K-step: no verified admissible γ found")
    return bisect_gamma(admissible, 0.0, hi, best, max(gtol, 1e-4))[1]


def hinfsyn_k_step(method: str = "lmi", **kwargs) -> Callable:
    """A K-step calling ``synthesis.hinf.hinfsyn(P, nmeas, ncon, method=method, **kwargs)``.

    The callable raises ``RuntimeError`` when hinfsyn's certificate fails (no silent wrong K).
    """
    def step(P, nmeas, ncon):
        r = hinfsyn(P, nmeas, ncon, method=method, **kwargs)
        if r.K is None or not np.isfinite(r.gamma):
            raise RuntimeError(f"hinfsyn({method}) K-step failed: status {r.status}")
        return r.K, float(r.gamma)

    return step


def mu_d_step(method: str = "fast") -> Callable:
    """A D-step: ``mu_bounds(N, blocks, method=method, lower=False)`` on the design grid."""
    def step(N, blocks):
        from .mu import mu_bounds

        return mu_bounds(N, blocks, method=method, lower=False)

    return step


def magfit_d_fit(max_order: int = 4, order_tol: float = 0.01, tol: float = 1e-3, **kwargs) -> Callable:
    """A D-fit: :func:`synthesis.magfit.magfit` with automatic order selection up to ``max_order``
    (``tol``: relative accuracy of the fit error's bisection; 1e-3 is ample for a D-scale)."""
    def fit(omega, mag, dt=0.0, weights=None):
        # continuous: no D-scale root beyond 100× the last design frequency (see magfit's max_root)
        kw = {"max_root": 100.0 * float(np.max(omega)), **kwargs} if not dt else kwargs
        return magfit(omega, mag, None, dt=dt, max_order=max_order, order_tol=order_tol,
                      weights=weights, tol=tol, **kw)

    return fit


# --------------------------------------------------------------------------- scalings / plant


def _structure(blocks):
    from .mu import BlockStructure

    return blocks if isinstance(blocks, BlockStructure) else BlockStructure.from_list(blocks)


def _scalar_slots(bs) -> list[tuple[int, int | None, str]]:
    """The scalars the D-K loop fits: (block index, diagonal entry or None, label).  The last block is
    the normalisation (d = 1) and gets none."""
    slots = []
    for i, b in enumerate(bs.blocks[:-1]):
        if b.is_full:
            slots.append((i, None, f"block {i + 1}"))
        else:
            for j in range(b.rows):
                slots.append((i, j, f"block {i + 1} entry {j + 1}"))
    return slots


def _scaling_data(bounds, bs, slots) -> np.ndarray:
    """Magnitudes ``(n_freq, n_slots)`` of the D-step's scalings, normalised so the last block is 1.

    Full blocks use ``bounds.d``; repeated scalars use the diagonal of their block of ``D_left``
    (the diagonal restriction documented in the module docstring)."""
    d = np.asarray(bounds.d, dtype=float)
    Dl = np.asarray(bounds.D_left)
    cs = bs.col_slices
    last = cs[-1]
    norm = np.abs(Dl[:, last.start, last.start]) if Dl.size else np.ones(d.shape[0])
    cols = []
    for i, j, _ in slots:
        if j is None:
            cols.append(d[:, i] / d[:, -1])
        else:
            blk = Dl[:, cs[i], cs[i]]
            cols.append(np.sqrt(np.real(np.einsum("fkj,fkj->fj", np.conj(blk), blk)))[:, j] / norm)
    out = np.stack(cols, axis=1) if cols else np.zeros((d.shape[0], 0))
    if not np.all(np.isfinite(out)) or np.any(out <= 0):
        raise RuntimeError("D-step returned non-positive or non-finite scalings")
    return out


def _siso_inverse(W: control.StateSpace) -> control.StateSpace:
    A, B, C, D = ss_data(W)
    d = float(D[0, 0])
    return control.ss(A - B @ C / d, B / d, -C / d, np.array([[1.0 / d]]), W.dt)


def _static(k: int, dt) -> control.StateSpace:
    return control.ss(np.zeros((0, 0)), np.zeros((0, k)), np.zeros((k, 0)), np.eye(k), dt)


def scaled_plant(P, blocks, nmeas: int, ncon: int, fits=None) -> control.StateSpace:
    """``diag(D_l, I_ny) P diag(D_r⁻¹, I_nu)`` with the fitted scalings (module docstring).

    ``fits``: one stable, minimum-phase SISO ``MagFit`` (or ``StateSpace``) per scalar slot (full
    non-last blocks, then diagonal entries of repeated scalars), or ``None`` for ``D = I``.  The
    performance outputs/inputs of ``P`` beyond the blocks' sizes are left unscaled.
    Raises ``ValueError`` if the block sizes exceed ``P``'s channels.
    """
    P = as_ss(P, "plant P")
    bs = _structure(blocks)
    dt = P.dt or 0
    nz, nw = P.noutputs - nmeas, P.ninputs - ncon
    if bs.n_cols > nz or bs.n_rows > nw:
        raise ValueError(f"blocks need {bs.n_cols} outputs and {bs.n_rows} inputs of P besides y/u; "
                         f"P has {nz} and {nw}")
    slots = _scalar_slots(bs)
    if fits is None:
        return P
    fits = [f.W if isinstance(f, MagFit) else as_ss(f, "scaling") for f in fits]
    if len(fits) != len(slots):
        raise ValueError(f"need {len(slots)} scaling fits, got {len(fits)}")
    left, right = [], []
    k = 0
    for i, b in enumerate(bs.blocks):
        if i == len(bs.blocks) - 1:
            left.append(_static(b.cols, dt))
            right.append(_static(b.rows, dt))
            continue
        if b.is_full:
            W = fits[k]
            k += 1
            Wi = _siso_inverse(W)
            left += [W] * b.cols
            right += [Wi] * b.rows
        else:
            for _ in range(b.rows):
                W = fits[k]
                k += 1
                left.append(W)
                right.append(_siso_inverse(W))
    left.append(_static(P.noutputs - bs.n_cols, dt))
    right.append(_static(P.ninputs - bs.n_rows, dt))
    Dl = control.append(*left)
    Dr = control.append(*right)
    Ps = Dl * P * Dr
    A, B, C, D = ss_data(Ps)
    return control.ss(A, B, C, D, dt)


def check_grid(omega, factor: int = 10) -> np.ndarray:
    """A grid ``factor`` times denser than ``omega`` that contains every point of it (geometric
    interpolation between neighbours; linear where ``omega`` starts at 0)."""
    omega = np.asarray(omega, float)
    if factor < 1 or int(factor) != factor:
        raise ValueError(f"check factor must be a positive integer, got {factor}")
    t = np.arange(factor) / factor
    a, b = omega[:-1], omega[1:]
    with np.errstate(divide="ignore"):
        geo = (a > 0)[:, None]
        seg = np.where(geo, a[:, None] * (b / np.where(a > 0, a, 1))[:, None] ** t[None],
                       a[:, None] + (b - a)[:, None] * t[None])
    return np.r_[seg.ravel(), omega[-1]]


# ------------------------------------------------------------------- direct search on the scalings


def _sections(roots: np.ndarray) -> list[tuple[float, ...]]:
    """Monic real sections of ``Π (s − r)``: ``(a1, a0)`` for ``s² + a1 s + a0`` (a complex pair or
    two real roots) and ``(a0,)`` for a last lone real root; all coefficients > 0 for stable roots."""
    cs = [r for r in roots if r.imag > 1e-9 * max(1.0, abs(r))]
    rs = sorted(r.real for r in roots if abs(r.imag) <= 1e-9 * max(1.0, abs(r)))
    out = [(-2 * c.real, abs(c) ** 2) for c in cs]
    for i in range(0, len(rs) - 1, 2):
        out.append((-(rs[i] + rs[i + 1]), rs[i] * rs[i + 1]))
    if len(rs) % 2:
        out.append((-rs[-1],))
    return out


def _to_params(W: control.StateSpace):
    """(θ, layout) of a stable, minimum-phase biproper SISO ``W``: θ = logs of the high-frequency
    gain and of every section coefficient, so that any θ is again stable and minimum phase."""
    A, B, C, D = ss_data(W)
    d = float(D[0, 0])
    if A.shape[0] == 0:
        return np.array([np.log(d)]), ((), ())
    z = np.linalg.eigvals(A - B @ C / d)
    p = np.linalg.eigvals(A)
    zs, ps = _sections(z), _sections(p)
    vals = [np.log(d)] + [np.log(max(c, 1e-300)) for sec in zs + ps for c in sec]
    return np.array(vals), (tuple(len(x) for x in zs), tuple(len(x) for x in ps))


def _from_params(theta, layout, dt) -> control.StateSpace:
    zs, ps = layout
    k = 1
    def poly(sizes):
        nonlocal k
        out = np.array([1.0])
        for m in sizes:
            sec = np.r_[1.0, np.exp(theta[k:k + m])]
            k += m
            out = np.polymul(out, sec)
        return out
    num, den = poly(zs), poly(ps)
    W = control.ss(control.tf(np.exp(theta[0]) * num, den))
    A, B, C, D = ss_data(W)
    return control.ss(A, B, C, D, dt)


def _direct_search(P, bs, nmeas, ncon, kfun, start_fits, budget, tie, omega_fit, ffun, dt, say):
    """Derivative-free (Nelder–Mead) search of ``γ*(D) = min_K ‖D_l F_l(P, K) D_r⁻¹‖∞`` over the
    parameters of the scalings, each evaluation one K-step, each point ranked by the peak of
    ``σ̄(D_l N D_r⁻¹)`` over the D-step grid for that K-step's controller.  This minimises the μ-synthesis upper
    bound directly instead of alternating D and K (coordinate descent stalls at non-smooth points
    where neither step alone can improve, Packard & Doyle 1993 §10).  Returns (fits, K, gamma,
    evaluations) of the best point found."""
    import scipy.optimize as sopt

    nslot = len(start_fits)
    if tie:
        mags = np.stack([np.abs(freqresp(f.W, omega_fit)[:, 0, 0]) for f in start_fits], axis=1)
        gm = ffun(omega_fit, np.exp(np.mean(np.log(mags), axis=1)), dt, None)
        Ws = [gm.W]
    else:
        Ws = [f.W for f in start_fits]
    Wc = [bilinear_to_continuous(W) if dt > 0 else W for W in Ws]
    parts = [_to_params(W) for W in Wc]
    sizes = [p[0].size for p in parts]
    theta0 = np.concatenate([p[0] for p in parts])
    best = {"g": np.inf, "K": None, "theta": theta0}
    count = [0]

    def unpack(theta):
        out, k = [], 0
        for (t0, lay), n in zip(parts, sizes):
            W = _from_params(theta[k:k + n], lay, 0.0)
            out.append(bilinear_to_discrete(W, dt) if dt > 0 else W)
            k += n
        return out * nslot if tie else out

    fast = functools.partial(sb10ad_k_step, check=False) if kfun is sb10ad_k_step else kfun
    slots = _scalar_slots(bs)
    # rank on the D-step grid plus a decade beyond each end: outside the data the fitted D is free,
    # and a grid-only objective lets the search trade the band edges away
    omega_fit = np.r_[_outside_band(omega_fit, dt)[0], omega_fit, _outside_band(omega_fit, dt)[1]]

    def value(Wl):
        """max over the D-step grid of σ̄(D_l N D_r⁻¹) for the K-step's K: a μ upper bound of that K
        on the grid, cheap to evaluate and immune to a solver's optimistic γ."""
        K, g = fast(scaled_plant(P, bs, nmeas, ncon, Wl), nmeas, ncon)
        cl = lft_lower(P, K, nmeas, ncon)
        if stability_margin(cl) <= 0:
            return np.inf, K
        v = float(np.max(_fitted_bound(freqresp(cl, omega_fit), bs, slots, Wl, omega_fit)))
        if fast is not kfun and v > g * (1 + 1e-2):
            # SB10AD's bisection ended on a poor controller: take the verified K-step instead
            K, g = kfun(scaled_plant(P, bs, nmeas, ncon, Wl), nmeas, ncon)
            cl = lft_lower(P, K, nmeas, ncon)
            v = float(np.max(_fitted_bound(freqresp(cl, omega_fit), bs, slots, Wl, omega_fit)))
        return v, K

    def obj(theta):
        count[0] += 1
        try:
            v, K = value(unpack(theta))
        except Exception:
            return 1e6
        if not np.isfinite(v):
            return 1e6
        if v < best["g"]:
            best.update(g=v, K=K, theta=np.array(theta))
        if count[0] % 20 == 0:
            say(f"dk search: {count[0]} K-steps, best grid bound {best['g']:.5f}")
        return v

    # initial simplex: ±0.3 in every log-parameter (a 35 % change of a gain or a coefficient)
    n = theta0.size
    simplex = np.vstack([theta0] + [theta0 + 0.3 * np.eye(n)[i] for i in range(n)])
    sopt.minimize(obj, theta0, method="Nelder-Mead",
                  options=dict(maxfev=int(budget), initial_simplex=simplex, xatol=1e-4, fatol=1e-6))
    if best["K"] is None:
        return None, None, np.inf, count[0]
    Ws, K = unpack(best["theta"]), best["K"]
    cl = lft_lower(scaled_plant(P, bs, nmeas, ncon, Ws), K, nmeas, ncon)
    return Ws, K, (hinfnorm(cl)[0] if stability_margin(cl) > 0 else np.inf), count[0]



def _outside_band(omega: np.ndarray, dt: float, n: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """``n`` log-spaced frequencies in the decade below and above the grid (discrete: below Nyquist)."""
    lo = omega[0] * np.logspace(-1, 0, n, endpoint=False) if omega[0] > 0 else np.zeros(0)
    hi = omega[-1] * np.logspace(0, 1, n + 1)[1:]
    if dt > 0:
        hi = hi[hi * dt < np.pi * (1 - 1e-9)]
    return lo, hi


def _fitted_bound(N, bs, slots, Ws, omega) -> np.ndarray:
    """``σ̄(D_l(jω) N D_r(jω)⁻¹)`` per frequency with the rational scalings ``Ws`` (ones if none)."""
    nf = N.shape[0]
    dl = np.ones((nf, bs.n_cols), complex)
    dr = np.ones((nf, bs.n_rows), complex)
    cs, rs = bs.col_slices, bs.row_slices
    for (i, j, _), W in zip(slots, Ws):
        g = freqresp(W, omega)[:, 0, 0]
        if j is None:
            dl[:, cs[i]] = g[:, None]
            dr[:, rs[i]] = g[:, None]
        else:
            dl[:, cs[i].start + j] = g
            dr[:, rs[i].start + j] = g
    nz, nw = bs.n_cols, bs.n_rows
    A = dl[:, :, None] * N[:, :nz, :nw] / dr[:, None, :]
    return np.linalg.svd(A, compute_uv=False)[:, 0]


def _finish(P, K, bs, slots, used_W, omega, om_fit, nmeas, ncon, gamma, check_factor, check_method, *,
            history, it_best, next_fits, stop, mb_design, t_start, say, alpha=None) -> MusynResult:
    """The result of :func:`musyn` / :func:`skewed_musyn` for the best controller ``K``: μ of
    ``F_l(P, K)`` on the check grid (≥ 10× denser than ``omega``, containing it) with the lower
    bound, and the checks of the certificate.  ``alpha``: skewed mode — the bounds are the skewed μ
    (:func:`synthesis.mu.skewed_mu`, last block = performance), the fitted scalings are checked on
    ``S_α N`` and ``α`` must bound the check-grid skewed μ.  ``upper`` is per frequency the smaller
    of two valid bounds in plain mode (``mu_bounds``' and ``σ̄(D_l N D_r⁻¹)`` with the fitted D)."""
    from .mu import mu_bounds, skewed_mu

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
        Ncheck = _scale_perf_rows(Ncheck, bs, alpha)
    up_mu, lo = np.asarray(bc.upper), np.asarray(bc.lower)
    gap = float(np.max(np.min(np.abs(om_c[None, :] - omega[:, None]), axis=1) / np.maximum(omega, 1e-300)))
    # the fitted scalings themselves certify σ̄(D_l N D_r⁻¹) as a second, optimiser-free upper bound
    # per frequency; it also checks the K-step's γ independently of AB13DD
    up_fit = _fitted_bound(Ncheck, bs, slots, used_W, om_c)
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
    lo_b, hi_b = _outside_band(omega, dt)
    om_out = np.r_[lo_b, hi_b]
    if om_out.size:
        mu_out = float(np.max(bounds(freqresp(cl, om_out), False).upper))
        checks.append(Check(f"{label} outside the design band", bool(mu_out <= peak * (1 + 1e-6)), mu_out,
                            peak, f"peak {label} upper on {om_out.size} points in the decade "
                            "beyond each end of the design grid <= the reported peak"))
    for lbl, W in zip((sl[2] for sl in slots), used_W):
        zp = np.r_[poles(W), poles(_siso_inverse(W))]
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


def _fit_scalings(mb, bs, slots, ffun, om_fit, dt, weighting=None, prev=None, relaxation: float = 1.0):
    """The D-fits of a D-step result ``mb``: one ``MagFit`` per scalar slot of its scaling data
    (:func:`_scaling_data`), per-frequency weights by ``weighting`` (:func:`_fit_weights`), the data
    optionally relaxed in log space from the previous fits ``prev``,
    ``d ← d_prev (d / d_prev)^relaxation``."""
    dd = _scaling_data(mb, bs, slots)
    if relaxation != 1.0 and prev:
        prev_mag = np.stack([np.abs(freqresp(f.W, om_fit)[:, 0, 0]) for f in prev], axis=1)
        dd = prev_mag * (dd / prev_mag) ** relaxation
    wts = _fit_weights(np.asarray(mb.upper), weighting)
    return tuple(ffun(om_fit, dd[:, k], dt, wts) for k in range(dd.shape[1]))


def _fit_summary(fits) -> tuple[tuple[int, ...], tuple[float, ...]]:
    """Orders and errors of the D-fits a K-step used (empty for the unscaled first step)."""
    return (tuple(f.order for f in fits), tuple(f.error for f in fits)) if fits else ((), ())


def _scale_perf_rows(N, bs, alpha):
    """``S_α N``: the performance block's rows (outputs) of ``N`` (n_freq, ·, ·) divided by ``α``
    (``bs``' performance block is its last, :func:`_perf_structure`)."""
    from .mu import scale_performance

    return scale_performance(np.asarray(N, complex), bs, np.full(np.shape(N)[0], float(alpha)))


# ------------------------------------------------------------------------------------ musyn


def _stop_rule(value, prev, tol, stop_on_increase, name, it) -> str | None:
    """Why a D-K loop stops after iteration ``it`` (the monitored ``value`` vs its previous one), or None."""
    if prev is None:
        return None
    if value > prev and stop_on_increase:
        return f"{name} increased at iteration {it}"
    if abs(value - prev) < tol * prev:
        return f"converged (relative {name} change < {tol:g})"
    return None


def _default_log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _fit_weights(mu: np.ndarray, mode) -> np.ndarray | None:
    """Per-frequency D-fit weights.  ``"uniform"``: none.  ``"mu"``: the fit error allowed at ω
    grows as μ(ω) falls below the peak, ``w = 1 / (1 + log(peak/μ(ω)) / 0.05)``: a D error of
    ``ε`` changes the scaled σ̄ by at most a factor ``e^{2ε}``, so where μ has head-room of
    ``log(peak/μ)`` the fit may be proportionally worse without raising the next γ."""
    if mode is None or mode == "uniform":
        return None
    if callable(mode):
        return np.asarray(mode(mu), float)
    if mode == "mu":
        head = np.log(np.max(mu) / np.maximum(mu, 1e-300))
        return 1.0 / (1.0 + head / 0.05)
    raise ValueError(f"unknown fit weighting {mode!r}; use 'uniform', 'mu' or a callable")


def _setup(P, blocks, nmeas, ncon, omega, max_iter, k_step, d_step, d_fit, max_order, fit_factor,
           check_factor):
    """Validated inputs of :func:`musyn` / :func:`skewed_musyn`: ``(P, bs, dt, omega, kfun, dfun,
    ffun, slots, om_fit)``; raises ``ValueError`` naming the bad argument."""
    P = as_ss(P, "plant P")
    partition(P, nmeas, ncon)
    bs = _structure(blocks)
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
    return P, bs, dt, omega, kfun, dfun, ffun, _scalar_slots(bs), om_fit


def musyn(P, blocks, nmeas: int, ncon: int, omega=None, *, max_iter: int = 10, tol: float = 1e-3,
          k_step: str | Callable = "riccati", d_step: str | Callable = "fast",
          d_fit: Callable | None = None, max_order: int = 4, fit_weighting="uniform", fit_factor: int = 4,
          check_factor: int = 10, check_method: str = "fast", stop_on_increase: bool = True,
          relaxation: float = 1.0, search: int = 0, search_tie: bool = False,
          log: Callable[[str], None] | None = _default_log) -> MusynResult:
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
    P, bs, dt, omega, kfun, dfun, ffun, slots, om_fit = _setup(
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
        orders, errs = _fit_summary(fits)
        # fit this K's D-scales now (they are also the result's "next" scalings)
        new_fits = _fit_scalings(mb, bs, slots, ffun, om_fit, dt, fit_weighting, fits, relaxation)
        secs = time.perf_counter() - t0
        history.append(DKStep(it, float(gamma), mu_peak, orders, errs, secs))
        say(f"dk {it:2d}: gamma {gamma:.5f}  mu {mu_peak:.5f}  orders {list(orders)}  {secs:5.2f} s")
        prev = history[-2].mu if len(history) > 1 else None
        if best is None or mu_peak < best[0]:
            best = (mu_peak, it, K, float(gamma), tuple(fits) if fits else (), mb, new_fits)
        why = _stop_rule(mu_peak, prev, tol, stop_on_increase, "mu", it)
        if why:
            stop = why
            break
        fits = new_fits

    mu_d, it_best, K, gamma, used_fits, mb_design, next_fits = best
    used_W = tuple(f.W for f in used_fits)
    if search > 0 and slots:
        t0 = time.perf_counter()
        start = next_fits
        sW, sK, sg, nev = _direct_search(P, bs, nmeas, ncon, kfun, start, search, search_tie,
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
                next_fits = _fit_scalings(mb, bs, slots, ffun, om_fit, dt, fit_weighting)
                mu_d, it_best, K, gamma, used_W, mb_design = mu_s, len(history), sK, float(sg), tuple(sW), mb
                stop += f"; then direct search ({nev} K-steps)"
    return _finish(P, K, bs, slots, used_W, omega, om_fit, nmeas, ncon, gamma, check_factor, check_method,
                   history=history, it_best=it_best, next_fits=next_fits, stop=stop, mb_design=mb_design,
                   t_start=t_start, say=say)


# ------------------------------------------------------------------------------ skewed μ-synthesis


def _perf_structure(blocks):
    """The structure with its **last** block marked as the performance block (skewed μ)."""
    from dataclasses import replace

    from .mu import BlockStructure

    bs = _structure(blocks)
    pidx = bs.performance_index
    if pidx is not None and pidx != len(bs) - 1:
        raise ValueError(f"skewed μ-synthesis needs the performance block last; block {pidx + 1} of "
                         f"{len(bs)} is marked")
    if len(bs) < 2:
        raise ValueError("skewed μ-synthesis needs at least one uncertainty block before the performance block")
    return BlockStructure(bs.blocks[:-1] + (replace(bs.blocks[-1], performance=True),))


def _divide_outputs(P, rows: slice, alpha: float) -> control.StateSpace:
    A, B, C, D = (np.array(M, float, copy=True) for M in ss_data(P))
    C[rows] /= alpha
    D[rows] /= alpha
    return control.ss(A, B, C, D, P.dt)


def _alpha_k_step(Ps, bs, nmeas, ncon, kfun, alpha0, rtol, max_evals: int = 16):
    """Skewed K-step: the smallest ``α`` for which some ``K`` reaches ``‖S_α F_l(P_s, K)‖∞ ≤ 1``.

    ``γ(α) = min_K ‖S_α F_l(P_s, K)‖∞`` (by ``kfun``) is non-increasing in ``α`` (dividing more of the
    outputs can only lower the optimum), with ``γ ≈ c/α`` where the performance channel dominates
    and ``γ → γ_u`` (the robust-stability level) as ``α → ∞``.  The root of ``log γ(log α) = 0`` is
    bracketed by steps ``α ← α γ (1 ± 0.02)`` (exact when ``γ ∝ 1/α``), then refined by secant steps
    in ``(log α, log γ)`` inside the bracket (a bisection whenever a step shrinks it by less than
    half) to ``α_hi/α_lo − 1 ≤ rtol``, at most ``max_evals`` γ-iterations.  Returns
    ``(K, α, γ, evaluations)`` with ``γ(α) ≤ 1`` verified by ``kfun``.  Raises ``RuntimeError`` when
    no ``α`` up to ``10⁶ α₀`` is feasible (``γ_u ≥ 1``: robust stability is not reached with these
    scalings)."""
    rows = bs.col_slices[-1]
    evals = 0

    def gam(a):
        nonlocal evals
        evals += 1
        K, g = kfun(_divide_outputs(Ps, rows, a), nmeas, ncon)
        return K, float(g)

    a = float(alpha0)
    K, g = gam(a)
    lo = hi = None          # lo = (α, γ > 1); hi = (α, γ ≤ 1, K)
    width = np.inf          # log-width of the bracket before the last step
    while True:
        if g <= 1.0:
            hi = (a, g, K)
        else:
            lo = (a, g)
        if lo is not None and hi is not None:
            w = np.log(hi[0] / lo[0])
            if hi[0] / lo[0] - 1.0 <= rtol or evals >= max_evals:
                break
            x1, f1 = np.log(lo[0]), np.log(lo[1])
            x2, f2 = np.log(hi[0]), np.log(max(hi[1], 1e-300))
            # secant, kept inside the bracket; a bisection when the last step shrank it too little
            t = float(np.clip(f1 / (f1 - f2), 0.1, 0.9)) if w <= 0.5 * width else 0.5
            width = w
            a = float(np.exp(x1 + t * (x2 - x1)))
        elif evals >= max_evals:
            break
        elif hi is None:
            if evals >= 8:      # still infeasible: is any α feasible at all?
                if lo[0] >= 1e6 * float(alpha0):
                    raise RuntimeError("skewed K-step: γ(α) > 1 for every α up to 1e6·α₀; robust stability "
                                       "of the uncertainty blocks is not reached with these scalings")
                a = 1e6 * float(alpha0)
            else:
                a = a * g * 1.02
        else:
            a = a * max(g, 1e-3) * 0.98
        K, g = gam(a)
    if hi is None:
        raise RuntimeError(f"skewed K-step: no feasible α found in {evals} K-steps (last γ = {g:.4g} at α = {a:.4g})")
    return hi[2], hi[0], hi[1], evals


def skewed_musyn(P, blocks, nmeas: int, ncon: int, omega=None, *, alpha0: float | None = None,
                 max_iter: int = 6, tol: float = 1e-3, alpha_tol: float = 1e-3,
                 k_step: str | Callable = "riccati", d_step: str | Callable = "fast",
                 d_fit: Callable | None = None, max_order: int = 4, fit_factor: int = 4,
                 check_factor: int = 10, check_method: str = "fast", stop_on_increase: bool = True,
                 log: Callable[[str], None] | None = _default_log) -> MusynResult:
    """Skewed-μ synthesis by D-K iteration (Oomen et al. 2014, eqs. (31)–(32)): minimise the
    worst-case performance ``sup_{‖Δ_u‖∞ ≤ 1} ‖F_u(F_l(P, K), Δ_u)‖∞`` with the uncertainty size
    **fixed** at 1, instead of scaling uncertainty and performance together as plain μ does.

    The last block of ``blocks`` is the performance block, the others the uncertainty (``P`` laid out
    as for :func:`musyn`).  ``S_α`` divides the performance outputs by ``α``.  Iteration ``k``:

    * **K-step** (:func:`_alpha_k_step`, from ``k = 2``): with the scalings ``D_{k−1}`` of the
      uncertainty blocks (the performance block's ``d`` is 1), the smallest ``α_k`` and a ``K_k`` with
      ``‖D S_{α_k} F_l(P, K_k) D⁻¹‖∞ ≤ 1`` — a γ-iteration at each trial α, by ``k_step``.  By the
      main-loop theorem this *proves* ``J_WC(K_k) ≤ α_k`` at every frequency (AB13DD's norm is over
      the continuum, not a grid).
    * **D-step**: ``mu_bounds`` of ``S_{α_k} N_k(jω)`` on the fit grid (its peak is ≤ 1) and the
      D-fits of its scalings (:func:`musyn`'s rules), which the next K-step uses at a lower α.

    * The first K-step has no scalings (with ``D = I`` the performance inputs reach the uncertainty
      outputs at full weight, so no α may be feasible): it is a plain γ-iteration on ``S_{α0} P``
      and ``α_1`` is its closed loop's skewed μ on the fit grid.

    Stops when ``α`` changes by less than ``tol`` (relative), increases (the best ``K`` is kept), or
    after ``max_iter`` (≥ 2) K-steps.  ``alpha0``: the first step's performance scaling (default 1;
    a value near the expected ``J_WC`` balances the channels).  The final controller's skewed μ is re-evaluated on the ≥ 10× denser check
    grid with its lower bound (:func:`synthesis.mu.skewed_mu`), so ``lower ≤ J_WC ≤ mu ≤ alpha``.

    Returns :class:`MusynResult` with ``alpha`` set and ``mu``/``mu_lower`` the skewed-μ bounds;
    ``history[k].gamma`` is the K-step's ``‖D S_α F_l D⁻¹‖∞ ≤ 1``, ``history[k].mu`` the D-step's peak of
    ``μ(S_α N)``, ``history[k].alpha`` the level.  Raises ``ValueError`` for bad arguments (as
    :func:`musyn`, and a performance block that is not last), ``RuntimeError`` when the first
    K-step finds no robustly stabilising controller.
    """
    t_start = time.perf_counter()
    P, bs, dt, omega, kfun, dfun, ffun, slots, om_fit = _setup(
        P, blocks, nmeas, ncon, omega, max_iter, k_step, d_step, d_fit, max_order, fit_factor, check_factor)
    bs = _perf_structure(bs)
    if not (alpha_tol > 0 and tol > 0):
        raise ValueError(f"tol and alpha_tol must be positive, got {tol}, {alpha_tol}")
    from .mu import skewed_mu

    say = log or (lambda _m: None)
    if max_iter < 2:
        raise ValueError(f"skewed_musyn needs max_iter >= 2 (the first K-step has no scalings), got {max_iter}")
    alpha = 1.0 if alpha0 is None else float(alpha0)
    if not (np.isfinite(alpha) and alpha > 0):
        raise ValueError(f"alpha0 must be a positive number, got {alpha0}")
    history: list[DKStep] = []
    fits = None
    best = None  # (alpha, iteration, K, gamma, used fits, D-step bounds, next fits)
    stop = "max_iter"
    for it in range(1, max_iter + 1):
        t0 = time.perf_counter()
        Ps = scaled_plant(P, bs, nmeas, ncon, fits)
        if it == 1:
            # no scalings yet: D = I couples the performance inputs into the uncertainty outputs at
            # full weight (‖D S_α F D⁻¹‖ ≥ ‖F_{u,p}‖ for every α), so the first step is a plain K-step
            # on S_{α0} P and its level is the skewed μ of the closed loop on the fit grid
            try:
                K, gamma = kfun(_divide_outputs(Ps, bs.col_slices[-1], alpha), nmeas, ncon)
            except Exception as exc:
                raise RuntimeError(f"first K-step failed (no stabilising controller found): {exc}") from exc
            nev = 1
        else:
            try:
                K, alpha, gamma, nev = _alpha_k_step(Ps, bs, nmeas, ncon, kfun, alpha, alpha_tol)
            except Exception as exc:
                stop = f"K-step failed at iteration {it}: {exc}"
                say(f"skewed dk {it:2d}: K-step failed ({exc}); stopping")
                break
        cl = lft_lower(P, K, nmeas, ncon)
        if stability_margin(cl) <= 0:
            if it == 1:
                raise RuntimeError("first K-step: closed loop with the unscaled plant is unstable")
            stop = f"closed loop unstable at iteration {it}"
            break
        Nf = freqresp(cl, om_fit)
        if it == 1:
            alpha = float(np.max(skewed_mu(Nf, bs, method="fast", lower=False).upper))
            if not np.isfinite(alpha):
                raise RuntimeError(f"the first K-step's controller (on S_α P, α = {alpha0}) is not robustly "
                                   "stable on the grid; start from another alpha0")
        mb = dfun(_scale_perf_rows(Nf, bs, alpha), bs)
        mu_peak = float(np.max(mb.upper))
        orders, errs = _fit_summary(fits)
        new_fits = _fit_scalings(mb, bs, slots, ffun, om_fit, dt)
        secs = time.perf_counter() - t0
        history.append(DKStep(it, float(gamma), mu_peak, orders, errs, secs, alpha=float(alpha)))
        say(f"skewed dk {it:2d}: alpha {alpha:.5f}  gamma {gamma:.5f}  mu(S_a N) {mu_peak:.5f}  "
            f"orders {list(orders)}  {nev} K-steps  {secs:5.2f} s")
        prev = history[-2].alpha if len(history) > 1 else None
        # only K-steps with scalings certify their α over the continuum; the first is a fallback
        if best is None or best[1] == 1 or alpha < best[0]:
            best = (float(alpha), it, K, float(gamma), tuple(fits) if fits else (), mb, new_fits)
        why = _stop_rule(alpha, prev, tol, stop_on_increase, "alpha", it)
        if why:
            stop = why
            break
        fits = new_fits
        # the next K-step starts just below the current level (its D-step bound says by how much)
        alpha = alpha * min(1.0, max(mu_peak, 0.5))

    alpha_b, it_best, K, gamma, used_fits, mb_design, next_fits = best
    return _finish(P, K, bs, slots, tuple(f.W for f in used_fits), omega, om_fit, nmeas, ncon, gamma,
                   check_factor, check_method, history=history, it_best=it_best, next_fits=next_fits,
                   stop=stop, mb_design=mb_design, t_start=t_start, say=say, alpha=alpha_b)
