"""A frequency-wise lower bound on the H∞ optimum: Parrott's theorem at each frequency.

For every stabilising controller the closed loop at a frequency ω (``s = jω`` or ``z = e^{jωT}``)
is ``T = P11 + P12 Q P21`` with the matrix ``Q = K (I − P22 K)⁻¹`` evaluated there, so by
Parrott's theorem

    ‖T‖∞ ≥ σ̄(T(ω)) ≥ max(σ̄(U⊥ᴴ P11(ω)), σ̄(P11(ω) V⊥))

with ``U⊥``, ``V⊥`` orthonormal bases of the orthogonal complements of the ranges of ``P12(ω)`` and
``P21(ω)ᴴ``.  The bound needs no regularity assumption and is evaluated by frequency responses
only, so it holds for singular problems too; it is tight when the optimum is set by a frequency
where the controller's freedom is exhausted (an imaginary-axis eigenvalue of a Riccati
Hamiltonian, see :mod:`synthesis.hinf.existence`).

The limits are exact: at ``ω → ∞`` of a continuous plant, and at the point ``z = ∞`` of a discrete
plant's unstable region (maximum modulus, below), every proper controller gives the closed loop
``D11 + D12 Q D21`` with a constant ``Q``, so the bound there is Parrott's on ``(D11, D12, D21)`` —
the part of ``D11`` that no controller changes, all of it when ``D12 = 0`` or ``D21 = 0``; ``ω = 0``
and, for discrete plants, the Nyquist frequency are grid points.  A grid point at a pole of the plant
(an integrator, a resonance on the axis) is skipped, never an error.

Off the axis (:func:`unstable_region_bound`): a stabilised closed loop ``T`` is analytic in the
closed unstable region (``Re s ≥ 0``, or ``|z| ≥ 1``), so by the maximum modulus principle
``‖T‖∞ ≥ σ̄(T(s))`` at every point ``s`` of it, and the same argument bounds ``σ̄(T(s))`` from
below by Parrott's value at ``s`` wherever the plant is finite.  Inside the region the bound can
exceed its supremum on the axis (an unstable pole nearby), and at an unstable transmission zero
of ``P12`` or ``P21`` it is the classical interpolation constraint: for a left zero direction
``[xᴴ uᴴ] [[A − zI, B2], [C1, D12]] = 0``, ``uᴴ T(z) = xᴴ B1 + uᴴ D11`` whatever the controller
(and the dual statement for a right zero of ``P21``), so ``‖T‖∞ ≥ ‖xᴴ B1 + uᴴ D11‖ / ‖u‖``.
"""

from __future__ import annotations

import control
import numpy as np
import scipy.linalg as sla
from scipy.optimize import minimize

from ..lti import GeneralizedPlant, balance, frequency_points, partition, pole_band, response_at

__all__ = ["pointwise_parrott", "pointwise_parrott_bound", "parrott_at_infinity", "unstable_region_bound"]

_EPS = np.finfo(float).eps


def _complement_norm(M: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``σ̄(U⊥ᴴ X)`` for each pair of the stacks ``M`` (n, r, k) and ``X`` (n, r, c): ``U⊥`` an
    orthonormal basis of the orthogonal complement of the range of ``M``, its rank counted above
    ``max(r, k) ε σ̄(M)``.  ``U⊥ᴴ X`` is the rows of ``Uᴴ X`` beyond the rank (``M = U Σ Vᴴ``), so
    the others are zeroed instead of cut: one stacked SVD for all points whatever their ranks."""
    n, r = M.shape[0], M.shape[1]
    if not (r and X.shape[2]):
        return np.zeros(n)
    if not M.shape[2]:          # no columns: the complement is the whole space
        return np.linalg.svd(X, compute_uv=False)[:, 0]
    U, sv, _ = np.linalg.svd(M, full_matrices=True)
    rank = np.sum(sv > max(M.shape[1:]) * _EPS * sv[:, :1], axis=1)
    Y = np.conj(np.swapaxes(U, 1, 2)) @ X
    Y = np.where(np.arange(r)[None, :, None] >= rank[:, None, None], Y, 0.0)
    return np.linalg.svd(Y, compute_uv=False)[:, 0]


def _bounded_parrott(G: np.ndarray, nz: int, nw: int) -> np.ndarray:
    """Parrott's value ``max(σ̄(U⊥ᴴ P11), σ̄(P11 V⊥))`` of each response of the stack
    ``G = [[P11, P12], [P21, P22]]`` (n, nz + ny, nw + nu), less its rounding error ``10³ ε ‖G‖``;
    0 for a response that is not finite (a pole in floating point)."""
    out = np.zeros(G.shape[0])
    ok = np.all(np.isfinite(G), axis=(1, 2))
    if not (ok.any() and nz and nw):
        return out
    Gk = G[ok]
    P11, P12, P21 = Gk[:, :nz, :nw], Gk[:, :nz, nw:], Gk[:, nz:, :nw]
    a = _complement_norm(P12, P11)
    b = _complement_norm(np.conj(np.swapaxes(P21, 1, 2)), np.conj(np.swapaxes(P11, 1, 2)))  # σ̄(P11 V⊥)
    err = 1e3 * _EPS * np.linalg.svd(Gk, compute_uv=False)[:, 0]
    out[ok] = np.maximum(np.maximum(a, b) - err, 0.0)
    return out


def parrott_at_infinity(g: GeneralizedPlant) -> float:
    """Parrott's bound on the feedthrough ``(D11, D12, D21)``, less its rounding error: the limit
    ``ω → ∞`` of the pointwise bound of a continuous plant, the bound at ``z = ∞`` of a discrete
    one."""
    if not g.nz or not g.nw:
        return 0.0
    G = np.block([[g.D11, g.D12], [g.D21, np.zeros((g.ny, g.nu))]])
    return float(_bounded_parrott(G[None], g.nz, g.nw)[0])


def _parrott_values(g: GeneralizedPlant, points: np.ndarray, sys=None) -> np.ndarray:
    """:func:`_bounded_parrott` at the complex ``points`` (``s`` or ``z``); 0 at a pole of the plant.
    ``sys``: ``g.ss()`` when the caller evaluates many times (building it costs more than a point)."""
    shape = (g.nz + g.ny, g.nw + g.nu)
    sys = g.ss() if sys is None else sys
    G = np.stack([np.full(shape, np.nan, complex) if R is None else R for R in _responses(sys, points)]) \
        if len(points) else np.zeros((0,) + shape, complex)
    return _bounded_parrott(G, g.nz, g.nw)


def _responses(sys, points: np.ndarray) -> list:
    """The responses at all ``points`` in one evaluation; point by point (``None`` at a pole) only
    when the points touch a pole of the plant."""
    try:
        return list(response_at(sys, points))
    except ValueError:
        out = []
        for lam in points:
            try:
                out.append(response_at(sys, [lam])[0])
            except ValueError:
                out.append(None)
        return out


def pointwise_parrott(g: GeneralizedPlant, omega) -> np.ndarray:
    """``max(σ̄(U⊥ᴴ P11), σ̄(P11 V⊥))`` at each frequency of ``omega`` (rad/s, the plant's domain),
    less its rounding error: the projection cancels the parts of ``P11`` that ``P12``, ``P21`` can
    reach, which near a pole of the plant are large — the error ``10³ ε ‖P(ω)‖`` is subtracted, so
    a value is a bound also where it is computed from large numbers.  Never negative."""
    om = np.atleast_1d(np.asarray(omega, float))
    return _parrott_values(g, frequency_points(om, g.dt))


def pointwise_parrott_bound(g: GeneralizedPlant, n_grid: int = 200) -> tuple[float, float]:
    """``(sup_ω bound, ω at the sup)`` over a grid spanning the plant's poles (two decades beyond
    each side, up to Nyquist for discrete plants), refined around the largest value."""
    lam = np.linalg.eigvals(g.A) if g.nx else np.zeros(0)
    _, lo, hi = pole_band(lam, g.dt, empty=(1e-2, 1e2))
    omega = np.unique(np.r_[0.0, np.geomspace(lo, hi, n_grid)])
    # poles on the stability boundary make P infinite there: keep the grid off them
    pts = frequency_points(omega, g.dt)
    if lam.size:
        dist = np.min(np.abs(pts[:, None] - lam[None, :]), axis=1)
        omega = omega[dist > 1e-9 * np.maximum(np.abs(pts), 1.0)]
    if g.dt > 0:  # the Nyquist frequency exactly
        omega = np.unique(np.r_[omega[omega < np.pi / g.dt], np.pi / g.dt])
    vals = np.nan_to_num(pointwise_parrott(g, omega), nan=0.0, posinf=0.0)
    inf_val = parrott_at_infinity(g)
    k = int(np.argmax(vals))
    if inf_val >= vals[k]:
        return inf_val, float(np.inf)
    a, b = omega[max(k - 1, 0)], omega[min(k + 1, omega.size - 1)]
    if b > a:
        zoom = np.linspace(a, b, 41)
        zv = np.nan_to_num(pointwise_parrott(g, zoom), nan=0.0, posinf=0.0)
        if zv.max() > vals[k]:
            return float(zv.max()), float(zoom[np.argmax(zv)])
    return float(vals[k]), float(omega[k])


def _region_point(x: np.ndarray, dt: float) -> complex:
    """The point of the closed unstable region at ``x = (log10 σ, ω)``: ``s = σ + jω``, or
    ``z = exp(s dt)`` for a discrete plant (``ω`` folded into ``[0, π/dt]``)."""
    s = 10.0 ** x[0] + 1j * abs(x[1])
    if dt > 0:
        s = s.real + 1j * min(s.imag, np.pi / dt)
        return complex(np.exp(s * dt))
    return complex(s)


def _interpolation_bounds(g: GeneralizedPlant) -> list[tuple[float, complex]]:
    """``(bound, z)`` at each unstable transmission zero of ``P12`` (left directions) and ``P21``
    (right directions) that is not a pole of the plant: the largest ``‖xᴴ B1 + uᴴ D11‖ / ‖u‖``
    over the zero's null space (a generalised eigenvalue problem), less its rounding error."""
    out = []
    n = g.nx
    sides = ((g.A, g.B2, g.C1, g.D12, g.B1, g.D11), (g.A.T, g.C2.T, g.B1.T, g.D21.T, g.C1.T, g.D11.T))
    lam_A = np.linalg.eigvals(g.A) if n else np.zeros(0)
    for A, B, C, D, E, F in sides:
        if not (B.size and C.size):
            continue
        zs = np.atleast_1d(control.ss(A, B, C, D).zeros())
        zs = zs[np.isfinite(zs)]
        unstable = np.abs(zs) > 1 if g.dt > 0 else zs.real > 0
        M = np.block([[A, B], [C, D]])
        scale = float(np.linalg.norm(M, 2))
        for z in zs[unstable]:
            if lam_A.size and np.min(np.abs(lam_A - z)) <= 1e-8 * max(abs(z), 1.0):
                continue  # a zero on a pole: an unstable mode the controller cannot reach
            Mz = M.astype(complex)
            Mz[:n, :n] -= z * np.eye(n)
            U, sv, _ = np.linalg.svd(Mz, full_matrices=True)
            rank = int(np.sum(sv > 1e3 * _EPS * max(Mz.shape) * scale))
            N = U[:, rank:]                 # left null space: Nᴴ [[A − zI, B], [C, D]] ≈ 0
            if not N.shape[1]:
                continue
            Nx, Nu = N[:n], N[n:]
            rhs = Nx.conj().T @ E + Nu.conj().T @ F
            gram_u = Nu.conj().T @ Nu
            w_u = np.linalg.eigvalsh(gram_u)
            if w_u[0] <= 1e3 * _EPS * max(w_u[-1], 1e-300):
                continue  # a direction without a u part: an uncontrollable mode, no constraint
            val = float(np.sqrt(max(sla.eigh(rhs @ rhs.conj().T, gram_u, eigvals_only=True)[-1], 0.0)))
            err = 1e3 * _EPS * (scale * float(np.linalg.norm(np.vstack([E, F]), 2)) / np.sqrt(w_u[0]) + val)
            if val - err > 0:
                out.append((float(val - err), complex(z)))
    return out


def unstable_region_bound(g: GeneralizedPlant, n_grid: int = 30) -> tuple[float, complex | None, str]:
    """``(bound, point, kind)``: the largest Parrott value found inside the closed unstable region
    (``kind = "region"``; a grid over ``σ`` and ``ω`` spanning the plant's poles, refined by a
    Nelder–Mead search from the three best points) or at an unstable transmission zero of ``P12``
    or ``P21`` (``kind = "zero"``); ``(0, None, "none")`` when neither gives a positive bound.

    Every evaluated point is a bound on its own (module docstring), so the search only has to find
    a good one, not the best.

    Examples
    --------
    >>> import control
    >>> from synthesis import partition
    >>> from synthesis.hinf.pointwise_bound import unstable_region_bound
    >>> # weighted sensitivity: z = W e, y = e = w − P u with P = (1 − s)/(s + 1)², W = 1/(s + 0.1);
    >>> # the zero at s = 1 fixes S(1) = 1, so ‖W S‖∞ ≥ |W(1)| = 1/1.1 for every controller
    >>> E = control.ss(control.tf([[[1], [1, -1]]], [[[1], [1, 2, 1]]]))          # [1, −P]
    >>> G = control.ss(control.tf([[[1]], [[1]]], [[[1, 0.1]], [[1]]])) * E         # [W; 1] e
    >>> value, z, kind = unstable_region_bound(partition(G, 1, 1))
    >>> kind, round(value, 6), round(z.real, 6)
    ('zero', 0.909091, 1.0)
    """
    best: tuple[float, complex | None, str] = (0.0, None, "none")
    # the interpolation bound is invariant under a state similarity, its rounding allowance is not
    # (it grows with ‖[A B; C D]‖·‖B1‖): evaluate it where the realisation is balanced (TB01ID)
    gb = partition(balance(g.ss())[0], g.ny, g.nu) if g.nx else g
    for val, z in _interpolation_bounds(gb):
        if val > best[0]:
            best = (val, z, "zero")
    lam = np.linalg.eigvals(g.A) if g.nx else np.zeros(0)
    _, lo, hi = pole_band(lam, g.dt, empty=(1e-2, 1e2))
    sig = np.log10(np.geomspace(lo, hi, n_grid))
    om = np.r_[0.0, np.geomspace(lo, hi, n_grid)]
    grid = np.array([(a, b) for a in sig for b in om])
    pts = np.array([_region_point(x, g.dt) for x in grid])
    sys = g.ss()
    vals = _parrott_values(g, pts, sys)
    for k in np.argsort(vals)[::-1][:3]:
        if vals[k] <= 0:
            break
        res = minimize(lambda x: -_parrott_values(g, np.array([_region_point(x, g.dt)]), sys)[0], grid[k],
                       method="Nelder-Mead", options={"xatol": 1e-4, "fatol": 1e-10 * vals[k], "maxfev": 200})
        x = res.x if -res.fun >= vals[k] else grid[k]
        val = float(_parrott_values(g, np.array([_region_point(x, g.dt)]), sys)[0])  # the bound is this evaluation
        if val > best[0]:
            best = (val, _region_point(x, g.dt), "region")
    return best
