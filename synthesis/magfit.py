"""Stable, minimum-phase rational fits of magnitude data (D-scales of μ-synthesis, uncertainty overbounds).

Given samples ``|d(ω_k)| > 0`` the fit finds a real-rational SISO ``W`` of McMillan degree ``n``,
stable and minimum phase, with ``|W(jω_k)| ≈ |d(ω_k)|`` in the log-Chebyshev sense

    minimise  max_k  w_k |log|W(jω_k)| − log|d_k||.

Method (the log-Chebyshev magnitude fit; Boyd & Vandenberghe, *Convex Optimization*, §6.5.4 and
Example 6.7; Wu, Boyd & Vandenberghe 1996 for the spectral-factor parametrisation):

1.  The frequency axis is mapped to the unit circle, ``θ = 2 arctan(ω/ω₀)`` for continuous time
    (``ω₀`` = geometric centre of the data), ``θ = ω dt`` for discrete time.  A squared magnitude
    ``|W|² = B(ω²)/A(ω²)`` of degree ``n`` in ``ω²`` is then a ratio of two *trigonometric*
    polynomials ``R(θ) = Σ_{k=0..n} r_k cos kθ = Σ r_k T_k(cos θ)`` — a Chebyshev basis in
    ``c = cos θ``, numerically sound where raw monomials in ``ω²`` are hopeless beyond order 3.
2.  ``1/t ≤ B(θ_k)/(d_k² A(θ_k)) ≤ t`` is linear in the coefficients of ``A`` and ``B`` for a fixed
    ``t``, so the problem is quasi-convex: bisection on ``t`` with one LP (SciPy HiGHS) per step.
    Each LP maximises a uniform slack, so "feasible" means a strictly positive margin, not a solver
    tolerance; every feasible point's true error tightens the upper bracket at once.  Rows are scaled
    by the current denominator estimate so that the LP's absolute tolerances act relatively.
3.  ``A > 0`` and ``B > 0`` on the whole circle: ``A, B ≥ 10⁻⁶ · mean`` imposed on a dense grid
    (256 points uniform in ``θ``, plus any added below), then checked *exactly* from the critical
    points of the Chebyshev polynomials; a point where a polynomial still dips below zero is added
    to the grid and the LP re-solved.  The relative floor keeps poles and zeros off the axis.
4.  Spectral factorisation: ``z^n R(z)`` is palindromic; its ``n`` roots inside the unit circle give
    the stable (for ``A``) and minimum-phase (for ``B``) factor.  The continuous ``W`` follows by
    the bilinear map ``z = (ω₀ + s)/(ω₀ − s)``, which maps the unit circle onto the jω axis exactly.

The *one-sided* mode (``lower_bound=True``, :func:`overbound_fit`) imposes ``|W(jω_k)| ≥ γ_k`` at
every data point and minimises ``max_k |W|/γ_k`` (Oomen et al. 2014, §V-C, the overbound ``W_γ``).

Automatic order selection (``order=None``): orders ``0..max_order`` are fitted; the chosen order is
the **lowest** ``n`` whose error is within ``order_tol`` (log units; 0.01 ≈ 1 %) of the best error
found, or the lowest order whose error is at most ``target`` when a target is given and reached.

Every result re-evaluates the fit from the final state-space ``W`` on the data (its certificate):
stable, minimum phase, the log-Chebyshev error, and for the one-sided mode ``min |W|/γ ≥ 1``.
:func:`sb10yd_fit` wraps SLICOT SB10YD on the same data and returns the same result type, for
comparison.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import control
import numpy as np
import scipy.optimize as sopt
from numpy.polynomial import chebyshev as npc

from .certificate import Certificate, Check
from .lti import bilinear_to_continuous, freqresp, poles, ss_data

__all__ = ["MagFit", "magfit", "overbound_fit", "sb10yd_fit", "fit_error"]

_N_GRID = 256  # positivity grid on the circle (uniform in θ)
_N_CAP = 8192  # grid of the optional upper cap (uniform in θ)
_FLOOR = 1e-6  # relative positivity floor of A and B on the grid, times the data's range (see _LP)


@dataclass(frozen=True)
class MagFit:
    """A rational magnitude fit.

    ``W``: the fitted SISO ``control.StateSpace`` (stable, minimum phase; ``dt`` of the data).
    ``order``: its McMillan degree ``n``.  ``error``: ``max_k |log|W(jω_k)| − log d_k|`` re-evaluated
    from ``W`` on the data (natural log; ``exp(error) − 1`` is the worst relative error).
    ``weighted_error``: the same with the fit weights.  ``max_ratio``/``min_ratio``/``mean_ratio``:
    statistics of ``|W(jω_k)|/d_k``.  ``errors_by_order``: the LP-level error of every order tried
    (automatic selection), ``lower_bound``: one-sided mode.  ``method``: ``"logcheb"`` or ``"sb10yd"``.
    """

    W: control.StateSpace
    order: int
    error: float
    weighted_error: float
    max_ratio: float
    min_ratio: float
    mean_ratio: float
    errors_by_order: tuple[float, ...]
    lower_bound: bool
    method: str
    certificate: Certificate
    seconds: float


# ----------------------------------------------------------------------------------------- inputs


def _check_data(omega, mag, dt: float, weights):
    omega = np.asarray(omega, dtype=float).ravel()
    mag = np.asarray(mag)
    if np.iscomplexobj(mag):
        mag = np.abs(mag)
    mag = np.asarray(mag, dtype=float).ravel()
    if omega.size != mag.size:
        raise ValueError(f"omega has {omega.size} points but the magnitude data has {mag.size}")
    if omega.size < 2:
        raise ValueError("need at least 2 frequency points for a magnitude fit")
    if not np.all(np.isfinite(omega)):
        raise ValueError("omega contains NaN or infinite entries")
    if not np.all(np.isfinite(mag)):
        raise ValueError("magnitude data contains NaN or infinite entries")
    if np.any(mag <= 0):
        k = int(np.argmin(mag))
        raise ValueError(f"magnitude data must be positive; got {mag[k]:.3g} at omega={omega[k]:.3g}")
    if np.any(omega < 0):
        raise ValueError("omega must be non-negative (rad/s)")
    if np.any(np.diff(omega) <= 0):
        raise ValueError("omega must be strictly increasing")
    if dt < 0 or not np.isfinite(dt):
        raise ValueError(f"sample time dt must be >= 0, got {dt}")
    if dt > 0 and omega[-1] * dt > np.pi * (1 + 1e-12):
        raise ValueError(f"omega exceeds the Nyquist frequency pi/dt = {np.pi / dt:.6g} rad/s")
    if weights is None:
        w = np.ones_like(mag)
    else:
        w = np.asarray(weights, dtype=float).ravel()
        if w.size != mag.size or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise ValueError("weights must be positive, finite and one per frequency point")
        w = w / w.max()
    return omega, mag, w


def _theta(omega: np.ndarray, dt: float, omega0: float | None) -> tuple[np.ndarray, float]:
    if dt > 0:
        return np.clip(omega * dt, 0.0, np.pi), 0.0
    if omega0 is None:
        pos = omega[omega > 0]
        omega0 = float(np.sqrt(pos[0] * pos[-1])) if pos.size else 1.0
    if not omega0 > 0:
        raise ValueError(f"omega0 must be positive, got {omega0}")
    return 2.0 * np.arctan(omega / omega0), float(omega0)


# --------------------------------------------------------------------------------------- the LP


def _cheb_matrix(c: np.ndarray, n: int) -> np.ndarray:
    """``T_k(c_j)`` for k = 0..n, shape (len(c), n+1)."""
    return np.cos(np.outer(np.arccos(np.clip(c, -1, 1)), np.arange(n + 1)))


def _poly_min(p: np.ndarray) -> tuple[float, float]:
    """Exact minimum of the Chebyshev series ``p`` on [-1, 1] and where it is attained."""
    cand = [-1.0, 1.0]
    if p.size > 2:
        r = npc.chebroots(npc.chebder(p))
        r = r[np.abs(r.imag) < 1e-9].real
        cand += list(r[(r >= -1) & (r <= 1)])
    cand = np.asarray(cand)
    vals = npc.chebval(cand, p)
    k = int(np.argmin(vals))
    return float(vals[k]), float(cand[k])


class _LP:
    """The feasibility LPs of one fixed-order fit (internal: holds the rows reused by every step)."""

    def __init__(self, c, logd, w, n, lower, upper=None):
        self.n, self.lower, self.w = n, lower, w
        self.V = _cheb_matrix(c, n)
        self.d2 = np.exp(2 * logd)
        self.logd = logd
        self.scale = np.ones(c.size)  # current estimate of A on the data (row scaling)
        # the floor shrinks with the data's dynamic range: data spanning 4 decades needs |W|² = B/A to
        # span 8, which a floor of 1e-6 of the mean forbids (order-4 fits then stall at errors ~0.6)
        self.floor = _FLOOR * min(1.0, float(self.d2.min() / self.d2.max()))
        self.grid = np.cos(np.linspace(0, np.pi, _N_GRID))
        self.floor_pts: list[float] = []
        # rows of the optional hard cap |W|² = B/A ≤ upper² on a dense circle grid and at the data
        # (dense: a cap that is tight at the data's peak must not bulge between grid points); built
        # once, used by every LP of the bisection
        self.cap_block = None
        if upper is not None:
            Gc = np.vstack([_cheb_matrix(np.cos(np.linspace(0, np.pi, _N_CAP)), n), self.V])
            self.cap_block = np.hstack([Gc / upper ** 2, -Gc, np.zeros((Gc.shape[0], 1))])   # B/upper² − A ≤ 0

    def solve(self, e: float):
        """Max-slack LP at error level ``e``; returns (slack, b, a) or None if it failed."""
        n, V = self.n, self.V
        m = V.shape[0]
        # band exponent capped: a ratio beyond e^±40 is no constraint worth the conditioning
        x = np.minimum(2 * e / self.w, 40.0)
        hi = np.exp(x)
        lo = np.ones(m) if self.lower else np.exp(-x)
        s = 1.0 / self.scale
        # B - d² lo A >= slack,  d² hi A - B >= slack; rows divided by d² A_est (and hi), so the
        # slack and the solver's tolerances are relative to the size of each side
        Rlo = np.hstack([V * (s / self.d2)[:, None], -V * (lo * s)[:, None]])
        Rhi = np.hstack([-V * (s / (self.d2 * hi))[:, None], V * s[:, None]])
        G = _cheb_matrix(np.r_[self.grid, self.floor_pts], n)
        # A and B at least `floor` times their mean over the circle at every grid point: a relative
        # floor keeps poles and zeros off the axis (a near-axis pole makes a useless scaling)
        Gf = G - self.floor * G.mean(axis=0)[None]
        Z = np.zeros_like(G)
        rows = np.vstack([Rlo, Rhi])
        nv = 2 * (n + 1)
        blocks = [np.hstack([-rows, np.ones((2 * m, 1))]),
                  np.hstack([-np.vstack([np.hstack([Gf, Z]), np.hstack([Z, Gf])]),
                             np.zeros((2 * G.shape[0], 1))])]
        if self.cap_block is not None:
            blocks.append(self.cap_block)
        A_ub = np.vstack(blocks)
        b_ub = np.zeros(A_ub.shape[0])
        # normalisation: the mean of A over the circle is 1
        A_eq = np.r_[np.zeros(n + 1), G[:_N_GRID].mean(axis=0), 0.0][None]
        cost = np.zeros(nv + 1)
        cost[-1] = -1.0
        bounds = [(None, None)] * nv + [(None, 1.0)]
        res = sopt.linprog(cost, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=[1.0], bounds=bounds,
                           method="highs", options={"primal_feasibility_tolerance": 1e-10,
                                                    "dual_feasibility_tolerance": 1e-10})
        if res.status != 0 or res.x is None:
            return None
        x = res.x
        return float(x[-1]), x[:n + 1], x[n + 1:nv]

    def error_of(self, b, a) -> float:
        """Weighted log-Chebyshev error of the coefficient pair (inf if not positive on the data)."""
        B, A = self.V @ b, self.V @ a
        if np.any(B <= 0) or np.any(A <= 0):
            return np.inf
        r = 0.5 * (np.log(B) - np.log(A)) - self.logd
        if self.lower:
            if np.min(r) < 0:
                return np.inf
            return float(np.max(r * self.w))
        return float(np.max(np.abs(r) * self.w))


def _fit_order(c, logd, w, n, lower, tol, upper=None):
    """Bisection on the error level for one order; returns (error, b, a)."""
    if n == 0:
        if lower:
            e = float(np.max((logd.max() - logd) * w))
            return e, np.array([np.exp(2 * logd.max())]), np.array([1.0])
        # weighted minimax constant: minimise max w_k |g - logd_k| (a 1-D convex problem)
        g = _weighted_center(logd, w)
        return float(np.max(np.abs(g - logd) * w)), np.array([np.exp(2 * g)]), np.array([1.0])
    lp = _LP(c, logd, w, n, lower, upper)
    e0, b0, a0 = _fit_order(c, logd, w, 0, lower, tol)
    for _ in range(10):  # positivity repair rounds
        # the order-0 fit is always feasible at its own error: the initial upper bracket
        lo, hi = 0.0, e0
        b_best, a_best = np.r_[b0, np.zeros(n)], np.r_[a0, np.zeros(n)]
        while hi - lo > tol * max(1.0, hi) and hi > tol:
            mid = 0.5 * (lo + hi)
            out = lp.solve(mid)
            if out is None or out[0] <= 0:
                lo = mid
                continue
            # a strictly positive slack means every data ratio is strictly inside the band,
            # so the point's own error (< mid) tightens the bracket beyond the midpoint
            _, b, a = out
            hi, b_best, a_best = min(lp.error_of(b, a), mid), b, a
            lp.scale = np.maximum(lp.V @ a, 1e-6)
        # exact positivity on the whole circle
        bad = []
        for p in (b_best, a_best):
            m_, x = _poly_min(p)
            if m_ <= 0.0:
                bad.append(x)
        if not bad:
            return hi, b_best, a_best
        lp.floor_pts.extend(bad)
        lp.scale = np.ones(c.size)
    raise RuntimeError(f"magfit: could not make the order-{n} fit positive on the whole frequency axis")


def _weighted_center(y: np.ndarray, w: np.ndarray) -> float:
    """argmin_g max_k w_k |g − y_k| (exact: the best pair of upper/lower envelopes meets)."""
    if np.allclose(w, w[0]):
        return 0.5 * (y.max() + y.min())
    res = sopt.minimize_scalar(lambda g: np.max(w * np.abs(g - y)), bounds=(y.min(), y.max()),
                               method="bounded", options={"xatol": 1e-12})
    return float(res.x)


# ------------------------------------------------------------------------ spectral factorisation


def _spectral_factor(p: np.ndarray) -> tuple[np.ndarray, float]:
    """Monic ``q(z)`` (roots in |z| ≤ 1) and gain ``K`` with ``Σ p_k cos kθ = K |q(e^{jθ})|²``."""
    n = p.size - 1
    if n == 0:
        return np.array([1.0]), float(p[0])
    # z^n R(z), R(z) = p0 + Σ p_k (z^k + z^-k)/2: palindromic, highest power first
    coef = np.r_[p[:0:-1] / 2, p[0], p[1:] / 2]
    roots = np.roots(coef)
    roots = roots[np.argsort(np.abs(roots))][:n]
    q = np.real(np.poly(roots))
    th = np.linspace(0, np.pi, 64)
    R = npc.chebval(np.cos(th), p)
    Q = np.abs(np.polyval(q, np.exp(1j * th))) ** 2
    K = float(np.exp(np.mean(np.log(R / Q))))
    return q, K


def _build_W(b, a, dt, omega0) -> control.StateSpace:
    qb, Kb = _spectral_factor(b)
    qa, Ka = _spectral_factor(a)
    g = np.sqrt(Kb / Ka)
    sys_d = control.ss(control.tf(g * qb, qa, dt if dt > 0 else 1.0))
    if dt > 0:
        return sys_d
    return bilinear_to_continuous(sys_d, alpha=omega0)


# ----------------------------------------------------------------------------------- evaluation


def fit_error(W, omega, mag, weights=None) -> tuple[float, float, np.ndarray]:
    """``(error, weighted_error, ratio)`` of ``W`` against data, with ``ratio = |W(jω_k)|/d_k``."""
    omega, mag, w = _check_data(omega, mag, float(W.dt or 0), weights)
    ratio = np.abs(freqresp(W, omega)[:, 0, 0]) / mag
    lr = np.abs(np.log(ratio))
    return float(lr.max()), float((lr * w).max()), ratio


def _certify(W, omega, mag, w, lower, claimed) -> tuple[Certificate, tuple]:
    A, B, C, D = ss_data(W)
    disc = bool(W.dt) and W.dt > 0
    p = poles(W)
    if D.size and abs(D[0, 0]) > 1e-300 and A.shape[0]:
        z = np.linalg.eigvals(A - B @ C / D[0, 0])
    else:
        z = np.zeros(0) if A.shape[0] == 0 else np.array([np.inf])
    marg = lambda r: (1 - np.max(np.abs(r))) if disc else -np.max(r.real)
    pm = marg(p) if p.size else np.inf
    zm = marg(z) if z.size and np.all(np.isfinite(z)) else (np.inf if z.size == 0 else -np.inf)
    e, ew, ratio = fit_error(W, omega, mag, w)
    checks = [
        Check("stable", bool(pm > 0), float(pm), 0.0, "stability margin of the poles"),
        Check("minimum phase", bool(zm > 0), float(zm), 0.0, "stability margin of the zeros"),
        Check("fit error", bool(ew <= claimed + 1e-6 + 1e-6 * claimed), ew, claimed + 1e-6,
              "weighted log error re-evaluated from the state space ≤ the LP's error"),
    ]
    if lower:
        checks.append(Check("overbound", bool(ratio.min() >= 1.0), float(ratio.min()), 1.0,
                            "min |W|/gamma over the data"))
    return Certificate(tuple(checks)), (e, ew, ratio)


# -------------------------------------------------------------------------------------- public


def magfit(omega, mag, order: int | None = None, *, dt: float = 0.0, max_order: int = 6,
           lower_bound: bool = False, weights=None, order_tol: float = 0.01,
           target: float | None = None, omega0: float | None = None,
           tol: float = 1e-7, max_root: float | None = None, min_root: float | None = None,
           min_damping: float = 0.0, upper: float | None = None) -> MagFit:
    """Stable, minimum-phase log-Chebyshev fit of magnitude data (see the module docstring).

    ``omega``: strictly increasing frequencies (rad/s), shape (m,); ``mag``: magnitudes ``> 0``
    (complex data is reduced to its modulus), shape (m,); ``dt``: sample time (0 = continuous;
    discrete data need ``ω dt ≤ π``).  ``order``: McMillan degree, or ``None`` for automatic
    selection over ``0..max_order`` (rule in the module docstring, ``order_tol`` and ``target`` in
    natural-log units).  ``lower_bound``: one-sided fit ``|W| ≥ mag`` as tight as possible.
    ``weights``: positive per-point weights ``w_k`` of the error ``w_k |log|W| − log d|``
    (normalised to max 1).  ``omega0``: centre of the bilinear frequency map (default: geometric
    centre of the data).  ``tol``: relative bisection tolerance on the error.  ``max_root``
    (continuous only, rad/s): poles and zeros of modulus beyond it are moved onto that circle (same
    angle) — the fit does not see beyond the data, and a root at 100× the last frequency or more only
    makes ``W``, ``W⁻¹`` stiff (a D-scale's inverse then puts a pole at 7e4 rad/s into a K-step);
    its factor changes ``|W|`` on the data by ``≲ (ω_max/max_root)²``.  ``min_root`` (continuous
    only, rad/s): likewise, roots of modulus below it are moved onto that circle — a root far below
    the data (a D-scale zero at 1e-5 rad/s for data from 1e-2) is invisible in the fit but is a
    near-integrator in every controller designed with ``W``; its factor changes ``|W|`` on the data
    by ``≲ (min_root/ω_min)²``.  ``min_damping`` (continuous only): complex roots with a damping
    ratio below it get that damping at the same modulus — a resonance narrower than the grid's
    spacing is as invisible to the fit as a root beyond the data.  The reported error is the
    final ``W``'s.  ``upper``: a hard cap ``|W| ≤ upper`` imposed at the data and on a uniform
    grid of the whole frequency axis (8192 points in the mapped angle), e.g. to keep an overbound
    below the static bound ``sup γ``; between grid points ``|W|`` may exceed it by rounding-level
    amounts (re-check with an H∞ norm).  With ``lower_bound`` it must exceed ``max(mag)``.

    Returns :class:`MagFit`.  Raises ``ValueError`` on non-positive, NaN or infinite magnitudes,
    NaN / negative / unsorted ``omega``, frequencies beyond Nyquist, or a bad order; raises
    ``RuntimeError`` if the positivity repair fails.
    """
    t0 = time.perf_counter()
    omega, mag, w = _check_data(omega, mag, float(dt), weights)
    if order is not None and (int(order) != order or order < 0):
        raise ValueError(f"order must be a non-negative integer, got {order}")
    if order is None and (int(max_order) != max_order or max_order < 0):
        raise ValueError(f"max_order must be a non-negative integer, got {max_order}")
    if upper is not None:
        upper = float(upper)
        if not (np.isfinite(upper) and upper > 0):
            raise ValueError(f"upper must be a positive number, got {upper}")
        if upper <= float(mag.max()) * (1 if not lower_bound else 1 + 1e-9):
            raise ValueError(f"upper = {upper:.6g} must exceed the largest magnitude {mag.max():.6g}")
    theta, om0 = _theta(omega, float(dt), omega0)
    c, logd = np.cos(theta), np.log(mag)
    orders = [int(order)] if order is not None else list(range(int(max_order) + 1))
    fits = []
    for n in orders:
        fits.append((n,) + _fit_order(c, logd, w, n, lower_bound, tol, upper))
        if order is None and target is not None and fits[-1][1] <= target:
            break
    errs = tuple(f[1] for f in fits)
    if order is None:
        if target is not None and errs[-1] <= target:
            pick = len(fits) - 1
        else:
            best = min(errs)
            pick = next(i for i, e in enumerate(errs) if e <= best + order_tol)
    else:
        pick = 0
    n, e_lp, b, a = fits[pick]
    W = _build_W(b, a, float(dt), om0)
    if (max_root is not None or min_root is not None or min_damping) and dt == 0:
        W = _clip_roots(W, np.inf if max_root is None else float(max_root),
                        0.0 if min_root is None else float(min_root), float(min_damping))
    W = _recentre(W, omega, mag, w, lower_bound)
    cert, (e, ew, ratio) = _certify(W, omega, mag, w, lower_bound, e_lp)
    return MagFit(W=W, order=n, error=e, weighted_error=ew, max_ratio=float(ratio.max()),
                  min_ratio=float(ratio.min()), mean_ratio=float(ratio.mean()),
                  errors_by_order=errs, lower_bound=lower_bound, method="logcheb",
                  certificate=cert, seconds=time.perf_counter() - t0)


def _clip_roots(W, r_max: float, r_min: float = 0.0, zeta_min: float = 0.0) -> control.StateSpace:
    """``W`` with every pole and zero of modulus ``> r_max`` moved to modulus ``r_max`` and every one
    of modulus ``< r_min`` to ``r_min`` (same angle), then every root of damping ratio
    ``−Re r/|r| < zeta_min`` to that damping (same modulus); the gain is fixed afterwards by
    :func:`_recentre`.  Stability and minimum phase are preserved."""
    if not 0 <= zeta_min < 1:
        raise ValueError(f"min_damping must be in [0, 1), got {zeta_min}")
    if not r_max > 0:
        raise ValueError(f"max_root must be positive, got {r_max}")
    if not 0 <= r_min < r_max:
        raise ValueError(f"min_root must be non-negative and below max_root, got {r_min}")
    A, B, C, D = ss_data(W)
    if A.shape[0] == 0:
        return W
    p = np.linalg.eigvals(A)
    z = np.linalg.eigvals(A - B @ C / D[0, 0])
    roots = np.r_[p, z]
    mods = np.abs(roots)
    if np.all((mods <= r_max) & (mods >= r_min) & (-roots.real >= zeta_min * mods)):
        return W

    def clip(r):
        m = np.maximum(np.abs(r), 1e-300)
        r = r * (np.clip(m, r_min, r_max) / m)
        m = np.abs(r)
        light = -r.real < zeta_min * m
        damped = m * (-zeta_min + 1j * np.sign(r.imag) * np.sqrt(1 - zeta_min**2))
        return np.where(light, damped, r)

    tf = control.tf(np.real(np.poly(clip(z))), np.real(np.poly(clip(p))))
    return control.ss(tf)


def _recentre(W, omega, mag, w, lower):
    """Best constant gain correction (exact in the log-Chebyshev sense; makes overbounds exact)."""
    ratio = np.abs(freqresp(W, omega)[:, 0, 0]) / mag
    lr = np.log(ratio)
    # the overbound gets a 1e-10 relative margin so that rounding never puts it below the data
    g = -lr.min() + 1e-10 if lower else -_weighted_center(lr, w)
    A, B, C, D = ss_data(W)
    return control.ss(A, B, C * np.exp(g), D * np.exp(g), W.dt)


def overbound_fit(omega, gamma, order: int | None = None, **kwargs) -> MagFit:
    """One-sided fit: stable, minimum-phase ``W`` with ``|W(jω_k)| ≥ γ_k`` at every data point and
    ``max_k |W(jω_k)|/γ_k`` minimal (the dynamic overbound ``W_γ`` of Oomen et al. 2014, §V-C).

    Same arguments as :func:`magfit` (``lower_bound`` is forced to True); the result's
    ``max_ratio``/``mean_ratio`` say how tight it is, ``min_ratio ≥ 1`` is certified.
    """
    kwargs["lower_bound"] = True
    return magfit(omega, gamma, order, **kwargs)


def sb10yd_fit(omega, mag, order: int, *, dt: float = 0.0) -> MagFit:
    """SLICOT SB10YD (the μ-Tools ``fitmag``-style baseline) on magnitude data fed as real data.

    Same result type and certificate as :func:`magfit` (``method="sb10yd"``), so the two errors can be
    compared at the same order.  For discrete data SB10YD works on ``θ = ω dt ∈ [0, π]``.
    Raises ``ValueError`` on bad data or order.
    """
    import slycot

    t0 = time.perf_counter()
    omega, mag, w = _check_data(omega, mag, float(dt), None)
    if int(order) != order or order < 0 or order > omega.size - 1:
        raise ValueError(f"order must be an integer in [0, {omega.size - 1}], got {order}")
    om = omega * dt if dt > 0 else omega
    n, A, B, C, D = slycot.sb10yd(1 if dt > 0 else 0, 1, omega.size, mag.copy(),
                                  np.zeros_like(mag), om.copy(), int(order), 0.0)
    n = int(n)
    W = control.ss(np.asarray(A)[:n, :n], np.asarray(B)[:n, :1], np.asarray(C)[:1, :n],
                   np.asarray(D).reshape(1, 1), dt if dt > 0 else 0)
    e, ew, ratio = fit_error(W, omega, mag)
    cert, _ = _certify(W, omega, mag, w, False, ew)
    return MagFit(W=W, order=n, error=e, weighted_error=ew, max_ratio=float(ratio.max()),
                  min_ratio=float(ratio.min()), mean_ratio=float(ratio.mean()), errors_by_order=(e,),
                  lower_bound=False, method="sb10yd", certificate=cert,
                  seconds=time.perf_counter() - t0)
