"""Checks of the standard H∞/H2 synthesis assumptions, with errors that say which one fails and where.

(A1) (A, B2) stabilizable and (C2, A) detectable — needed by every method (no controller exists
     otherwise).
(A2) D12 full column rank, D21 full row rank — needed only by the Riccati (SB10AD/DD/HD) formulas.
(A3) [[A - λI, B2], [C1, D12]] has full column rank on the stability boundary, and
(A4) [[A - λI, B1], [C2, D21]] full row rank there — Riccati only.

The LMI methods need only (A1); :func:`check_riccati_assumptions` adds (A2)–(A4).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..core.numerics import EPS, SQRT_EPS, numerical_rank
from ..lti import GeneralizedPlant
from .normalize import DATA_SCALE, normalize_plant

__all__ = [
    "AssumptionError",
    "unstabilizable_modes",
    "check_stabilizable_detectable",
    "check_riccati_assumptions",
    "check_rank_conditions",
    "check_boundary_zeros",
    "boundary_zeros",
]


class AssumptionError(ValueError):
    """A synthesis assumption fails; the message names the assumption and the mode or frequency.

    Examples
    --------
    >>> from synthesis import AssumptionError, hinfsyn
    >>> from synthesis.reference import singular_d12
    >>> P, nmeas, ncon = singular_d12()                # D12 has no full column rank
    >>> try:
    ...     hinfsyn(P, nmeas, ncon, method="riccati")
    ... except AssumptionError as e:
    ...     print("AssumptionError:", "D12" in str(e))
    ...
    AssumptionError: True
    """


def _unstable(lam: np.ndarray, dt: float, tol: float = 1e-9) -> np.ndarray:
    if dt > 0:
        return np.abs(lam) >= 1 - tol
    return lam.real >= -tol


def unstabilizable_modes(A: np.ndarray, B: np.ndarray, dt: float) -> np.ndarray:
    """Eigenvalues λ of A on/outside the stability boundary with ``rank [A - λI, B] < n`` (PBH test).

    The rank is judged against the rounding error of the test itself: a computed eigenvalue is off
    by about ``ε ‖A‖ κ(λ)`` (``κ = 1/|wᴴv|`` for unit left and right eigenvectors), and that is the
    smallest singular value of ``[A − λI, B]`` at an uncontrollable mode; a mode counts as
    uncontrollable when that singular value is within ``n ‖[A, B]‖ max(10³ ε, min(10² ε κ, 10⁻⁸))``
    (a defective eigenvalue, κ → ∞, moves by ~√ε: the allowance stops at 10⁻⁸ n).  A weakly but
    truly controllable mode (COMPleib AC13: 7.5e-5 against ‖A‖ = 610) is not mistaken for one.
    """
    n = A.shape[0]
    if n == 0:
        return np.zeros(0, complex)
    lam, W, V = sla.eig(A, left=True, right=True)
    scale = max(1.0, np.linalg.norm(A, 1), np.linalg.norm(B, 1) if B.size else 0.0)
    bad = []
    for k in np.flatnonzero(_unstable(lam, dt)):
        l = lam[k]
        w, v = W[:, k] / np.linalg.norm(W[:, k]), V[:, k] / np.linalg.norm(V[:, k])
        kappa = 1.0 / max(abs(np.vdot(w, v)), EPS)
        # a defective eigenvalue (κ → ∞) moves by ~√ε, not ε κ: the allowance never exceeds 1e-8 n
        rtol = n * max(1e3 * EPS, min(1e2 * EPS * kappa, 1e-8))
        if numerical_rank(np.hstack([A - l * np.eye(n), B]), rtol=rtol, scale=scale) < n:
            if not any(abs(l - b) < 1e-8 * scale for b in bad):
                bad.append(l)
    return np.array(bad, complex)


def _fmt_modes(lams: np.ndarray) -> str:
    return ", ".join(f"{l.real:.6g}{l.imag:+.6g}j" if abs(l.imag) > 0 else f"{l.real:.6g}" for l in lams)


def check_stabilizable_detectable(g: GeneralizedPlant) -> None:
    """(A1): raise :class:`AssumptionError` naming the unstabilizable / undetectable modes (judged
    on the balanced plant, so that the PBH rank test does not depend on the state units).

    Examples
    --------
    >>> import control
    >>> import numpy as np
    >>> from synthesis import AssumptionError, check_stabilizable_detectable, partition
    >>> P = control.ss(np.diag([-1.0, 1.0]), [[1.0, 1.0], [0.0, 0.0]], [[1.0, 1.0], [1.0, 1.0]], [[0.0, 1.0], [1.0, 0.0]])
    >>> try:
    ...     check_stabilizable_detectable(partition(P, 1, 1))
    ... except AssumptionError as e:
    ...     print("AssumptionError")
    ...
    AssumptionError
    """
    if g.nx:
        # on the normalised plant: channel and state units do not change which modes are reachable
        g = normalize_plant(g, orthonormal=False, gamma_scale=DATA_SCALE).g
    bad = unstabilizable_modes(g.A, g.B2, g.dt)
    if bad.size:
        raise AssumptionError(
            f"(A, B2) is not stabilizable: mode(s) {_fmt_modes(bad)} cannot be moved by the control input u; "
            "no controller stabilizes this plant")
    bad = unstabilizable_modes(g.A.T, g.C2.T, g.dt)
    if bad.size:
        raise AssumptionError(
            f"(C2, A) is not detectable: mode(s) {_fmt_modes(bad)} are not seen by the measurement y; "
            "no controller stabilizes this plant")


def boundary_zeros(A, B, C, D, dt: float, tol: float = 1e-10) -> np.ndarray:
    """Invariant zeros of the pencil ``[[A - λI, B], [C, D]]`` on the imaginary axis (dt=0) or unit
    circle (dt>0), computed by SLICOT AB08ND through python-control.  Returns the zeros found there
    (for a non-square pencil: the points where it loses its generic rank).  ``tol`` is relative to
    ``max(1, ‖A‖₁)``: a zero at -1e-6 from a weight pole at -1e-6 (S&P's W_P) is regular, one at
    rounding distance from the axis is not."""
    import control

    sys = control.ss(A, B, C, D, dt if dt > 0 else 0)
    try:
        z = np.asarray(sys.zeros() if hasattr(sys, "zeros") else control.zeros(sys))
    except Exception:  # pragma: no cover - AB08ND failure is reported as "no information"
        return np.zeros(0, complex)
    z = z[np.isfinite(z)]
    scale = max(1.0, np.linalg.norm(A, 1)) if A.size else 1.0
    if dt > 0:
        on = np.abs(np.abs(z) - 1) < tol * scale
    else:
        on = np.abs(z.real) < tol * scale
    return z[on]


def _sides(side: str | None) -> tuple[bool, bool]:
    """Which of the control (``D12``, P12) and measurement (``D21``, P21) sides a check covers."""
    if side not in (None, "control", "measurement"):
        raise ValueError(f"side must be None, 'control' or 'measurement', got {side!r}")
    return side in (None, "control"), side in (None, "measurement")


def check_rank_conditions(g: GeneralizedPlant, bilinear: bool = False, side: str | None = None) -> None:
    """(A2): ``D12`` full column rank and ``D21`` full row rank, judged on normalised data (ranks
    relative to the largest singular value).  ``bilinear``: ``g`` is the bilinear image of a
    discrete plant, whose ``D12`` loses rank exactly when the plant's ``P12`` has a zero at ``z = −1``.
    ``side``: ``"control"`` checks ``D12`` only, ``"measurement"`` ``D21`` only (default both)."""
    where = " of the bilinear image (a zero of P12 at z = -1)" if bilinear else ""
    control_side, measurement_side = _sides(side)
    checks = [("D12", g.D12, g.nu, f"ncon={g.nu}")] if control_side else []
    checks += [("D21", g.D21, g.ny, f"nmeas={g.ny}")] if measurement_side else []
    for name, M, need, what in checks:
        r = numerical_rank(M, rtol=SQRT_EPS, scale=max(1.0, float(np.linalg.norm(M, 2)) if M.size else 0.0))
        if r < need:
            role = ("the control input is not fully penalized" if name == "D12"
                    else "the measurement is not fully corrupted by noise")
            shape = f"{g.nz}x{g.nu}" if name == "D12" else f"{g.ny}x{g.nw}"
            raise AssumptionError(
                f"(A2) {name}{where} ({shape}) has rank {r} < {what}: {role} (singular problem); "
                "the Riccati method cannot solve it — use method='lmi'")


def check_boundary_zeros(g: GeneralizedPlant, side: str | None = None) -> None:
    """(A3)/(A4): no zero of ``P12`` or ``P21`` on the stability boundary.  ``g`` should be
    balanced (:func:`synthesis.fullorder.normalize.normalize_plant`): the distance of a zero to the boundary
    is judged relative to ``‖A‖``, which a badly scaled realisation inflates.  ``side`` as in
    :func:`check_rank_conditions`: ``"control"`` checks (A3) only, ``"measurement"`` (A4) only."""
    control_side, measurement_side = _sides(side)
    pencils = [("(A3) P12 = (A, B2, C1, D12)", (g.A, g.B2, g.C1, g.D12))] if control_side else []
    pencils += [("(A4) P21 = (A, B1, C2, D21)", (g.A, g.B1, g.C2, g.D21))] if measurement_side else []
    for name, data in pencils:
        zs = boundary_zeros(*data, g.dt)
        if zs.size:
            w = np.angle(zs) / g.dt if g.dt > 0 else zs.imag
            raise AssumptionError(
                f"{name} has a zero on the stability boundary at ω = {_fmt_modes(np.abs(w).astype(complex))} rad/s; "
                "the Riccati method cannot solve it — use method='lmi'")


def check_riccati_assumptions(g: GeneralizedPlant, h2: bool = False) -> None:
    """(A1)–(A4) for the Riccati methods; ``h2`` adds D11 = 0 (continuous SB10HD).

    Ranks and boundary zeros are judged on the balanced plant (a state similarity or a change of
    control/measurement units changes no assumption).  Raises :class:`AssumptionError` naming the
    failing assumption, and for (A3)/(A4) the frequency (rad/s) of the boundary zero.

    Examples
    --------
    >>> from synthesis import AssumptionError, check_riccati_assumptions, partition
    >>> from synthesis.reference import mixed_sensitivity_sp, singular_d12
    >>> check_riccati_assumptions(partition(*mixed_sensitivity_sp()))     # passes: returns None
    >>> try:
    ...     check_riccati_assumptions(partition(*singular_d12()))
    ... except AssumptionError:
    ...     print("a Riccati assumption fails")
    ...
    a Riccati assumption fails
    """
    check_stabilizable_detectable(g)
    gn = normalize_plant(g, orthonormal=False).g
    check_rank_conditions(gn)
    check_boundary_zeros(gn)
    if h2 and g.dt == 0 and np.any(g.D11 != 0):
        raise AssumptionError("continuous H2 synthesis by Riccati (SB10HD) needs D11 = 0")
