"""The H∞ existence test at a given γ: two Riccati equations and a coupling condition.

For a continuous plant with ``D22 = 0``, ``D12ᵀD12 = I``, ``D21D21ᵀ = I`` (see
:func:`synthesis.fullorder.normalize.normalize_plant`) and the regularity assumptions (A1)–(A4), a
stabilising controller with ‖F_l(P, K)‖∞ < γ exists if and only if (Zhou, Doyle & Glover 1996,
Theorem 17.1 — the general case of Glover & Doyle 1988):

(i)   γ > max(σ̄((I − D12 D12ᵀ) D11), σ̄(D11 (I − D21ᵀ D21)))            (Parrott bound);
(ii)  H∞ ∈ dom(Ric) and X∞ = Ric(H∞) ⪰ 0, with
      ``H∞ = [[A, 0], [−C1ᵀC1, −Aᵀ]] − [[B], [−C1ᵀD1•]] R⁻¹ [D1•ᵀC1, Bᵀ]``,
      ``B = [B1, B2]``, ``D1• = [D11, D12]``, ``R = D1•ᵀD1• − diag(γ²I, 0)``;
(iii) J∞ ∈ dom(Ric) and Y∞ = Ric(J∞) ⪰ 0, the dual equation with ``C = [C1; C2]``,
      ``D•1 = [D11; D21]``, ``R̃ = D•1D•1ᵀ − diag(γ²I, 0)``;
(iv)  ρ(X∞ Y∞) < γ².

The Riccati equations are solved by extended-pencil methods (SciPy's balanced solver and SLICOT
SB02OD, both of which take the indefinite ``R``), and each solution's residual is kept as its
accuracy.  A condition judged
with an error above 10⁻⁶ is undecided and counts as a failure that proves nothing.  A failed
test records which condition failed, by how much, and the lower bound on the optimum it proves
(``bound``):

* (i), and (ii)/(iii) failing because the Hamiltonian has an eigenvalue ``jω₀`` on the imaginary
  axis, are proven by a frequency evaluation: at any ω, every stabilising controller gives
  ``T(jω) = P11 + P12 Q P21`` for some matrix ``Q``, so by Parrott's theorem
  ``‖T‖∞ ≥ max(σ̄(U⊥ᴴ P11(jω)), σ̄(P11(jω) V⊥))`` with ``U⊥``, ``V⊥`` the orthogonal complements of
  the ranges of ``P12(jω)`` and ``P21(jω)ᴴ`` (:func:`synthesis.hinf.pointwise_parrott`); H∞ has an eigenvalue
  ``jω`` exactly where this value reaches γ, so it is evaluated at the eigenvalues' frequencies;
* (ii)/(iii) failing because ``X∞`` is indefinite, and (iv), are proven when the margin exceeds the
  rounding error of the Riccati solutions a hundredfold; then ``bound = γ``.

:func:`full_information_test` is condition (ii) alone with the control side of (i): the existence
test of the plant whose state and disturbance are measured, which bounds a singular plant's
optimum whatever ``D21`` is (:mod:`synthesis.hinf.relaxation_bound`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import slycot

from ..core.numerics import EPS
from ..lti import GeneralizedPlant
from .pointwise_bound import pointwise_parrott

__all__ = ["RiccatiTest", "riccati_test", "full_information_test", "parrott_bound"]

# a condition judged with a larger error is undecided: neither a pass nor a proven failure
_MAX_ERROR = 1e-6


@dataclass(frozen=True)
class RiccatiTest:
    """Outcome of the existence test at ``gamma`` (in the units of the plant it ran on).

    ``condition`` names the first condition that failed (``""`` if all hold): ``"parrott"``,
    ``"X exists"``, ``"X >= 0"``, ``"Y exists"``, ``"Y >= 0"`` or ``"rho(XY) < gamma^2"``.
    ``value`` is the quantity judged (the Parrott value; ``λmin(X)/max(‖X‖, 1)``; ``ρ(XY)/γ²``) and
    ``error`` an estimate of its rounding error.  ``bound`` is the lower bound on the optimum this
    outcome proves (0 when it proves none); ``proven`` says whether it proves the failure at
    ``gamma`` itself (``bound >= gamma``).  ``X``, ``Y`` are the Riccati solutions when computed.
    """

    gamma: float
    passed: bool
    condition: str = ""
    value: float = float("nan")
    error: float = float("nan")
    bound: float = 0.0
    detail: str = ""
    X: np.ndarray | None = None
    Y: np.ndarray | None = None

    @property
    def proven(self) -> bool:
        return (not self.passed) and self.bound >= self.gamma

    def __str__(self) -> str:
        if self.passed:
            return f"γ = {self.gamma:.10g}: all existence conditions hold ({self.detail})"
        tag = "proven" if self.proven else (f"proves only γ_opt ≥ {self.bound:.10g}" if self.bound > 0
                                             else "within rounding")
        return f"γ = {self.gamma:.10g}: {self.condition} fails ({self.detail}; {tag})"


def parrott_bound(g: GeneralizedPlant) -> float:
    """``max(σ̄((I − D12 D12⁺) D11), σ̄(D11 (I − D21⁺ D21)))``: no controller makes the closed-loop
    feedthrough ``D11 + D12 Dk D21`` smaller (Parrott's theorem), so no norm below it is reachable."""
    return max(_control_parrott(g), _control_parrott(g.transposed()))


def _control_parrott(g: GeneralizedPlant) -> float:
    """``σ̄((I − D12 D12⁺) D11)``: the part of the feedthrough no control input reaches."""
    if g.D11.size == 0:
        return 0.0
    Pz = np.eye(g.nz) - g.D12 @ np.linalg.pinv(g.D12)
    return float(np.linalg.norm(Pz @ g.D11, 2))


def _axis_evidence(g: GeneralizedPlant, A, B, Q, R, S) -> tuple[float, str]:
    """The pointwise Parrott value at the frequencies of the Hamiltonian's (near-)imaginary
    eigenvalues and between them: ``(largest value found, detail)``."""
    Ri = np.linalg.inv(R)
    F = A - B @ Ri @ S.T
    H = np.block([[F, -B @ Ri @ B.T], [-(Q - S @ Ri @ S.T), -F.T]])
    lam = np.linalg.eigvals(H)
    scale = max(float(np.max(np.abs(lam))), 1e-300)
    near = lam[np.abs(lam.real) <= 1e-6 * np.maximum(np.abs(lam), scale * 1e-8)]
    w = np.unique(np.abs(near.imag))
    if w.size == 0:
        return 0.0, "no Hamiltonian eigenvalue near the imaginary axis"
    cand = np.unique(np.r_[w, np.sqrt(w[:-1] * w[1:]) if w[0] > 0 else 0.5 * (w[:-1] + w[1:])])
    vals = pointwise_parrott(g, cand)
    k = int(np.argmax(vals))
    # the pair of crossings brackets a peak of the pointwise value: refine it by a small zoom
    lo, hi = cand[max(k - 1, 0)], cand[min(k + 1, cand.size - 1)]
    if hi > lo:
        zoom = np.linspace(lo, hi, 41)
        zv = pointwise_parrott(g, zoom)
        if zv.max() > vals[k]:
            return float(zv.max()), f"pointwise Parrott value {zv.max():.12g} at ω = {zoom[np.argmax(zv)]:.6g} rad/s"
    return float(vals[k]), f"pointwise Parrott value {vals[k]:.12g} at ω = {cand[k]:.6g} rad/s"


def _relative_residual(A, B, Q, R, S, X) -> float:
    """``‖AᵀX + XA − (XB + S)R⁻¹(BᵀX + Sᵀ) + Q‖ / (sum of the terms' norms)``: how exactly the
    computed ``X`` solves its equation."""
    K = np.linalg.solve(R, B.T @ X + S.T)
    T1, T2 = A.T @ X, (X @ B + S) @ K
    res = T1 + T1.T - T2 + Q
    den = 2 * np.linalg.norm(T1, 1) + np.linalg.norm(T2, 1) + np.linalg.norm(Q, 1)
    return float(np.linalg.norm(res, 1) / max(den, 1e-300))


def _riccati(A, B, Q, R, S):
    """Stabilising solution of ``AᵀX + XA − (XB + S) R⁻¹ (BᵀX + Sᵀ) + Q = 0``: ``(X, residual, "")``
    or ``(None, nan, reason)`` when none exists (an eigenvalue of the Hamiltonian on the axis).

    Two extended-pencil solvers, the more exact one kept: SciPy's, with symplectic balancing (where
    the solution blows up near γ_opt it keeps the relative residual at 10⁻⁵ where SLICOT SB02OD,
    which does not balance, ends at 10⁻¹), and SB02OD (which accepts spectra spread over six decades
    that SciPy's symmetry check rejects as "too close to the axis").  A solution counts only if its
    closed loop is stable."""
    n, m = B.shape
    sols, reasons = [], []
    try:
        sols.append(sla.solve_continuous_are(A, B, Q, R, s=S))
    except (np.linalg.LinAlgError, ValueError) as exc:
        reasons.append(f"SciPy: {exc}")
    try:
        sols.append(slycot.sb02od(n, m, A, B, Q, R, "C", L=S)[0])
    except slycot.exceptions.SlycotArithmeticError as exc:
        reasons.append(f"SB02OD info {getattr(exc, 'info', '?')}")
    best = None
    for X in sols:
        X = (X + X.T) / 2
        F = np.linalg.solve(R, B.T @ X + S.T)
        w = np.linalg.eigvals(A - B @ F)
        if np.max(w.real) >= -1e3 * n * EPS * max(float(np.max(np.abs(w))), 1.0):
            reasons.append("closed loop not stable")
            continue
        res = _relative_residual(A, B, Q, R, S, X)
        if best is None or res < best[1]:
            best = (X, res)
    if best is None:
        return None, np.nan, "no stabilising solution (" + "; ".join(reasons) + ")"
    return best[0], best[1], ""


def _x_equation(g: GeneralizedPlant, gam: float) -> tuple:
    """``(A, B, Q, R, S)`` of the X∞ equation of condition (ii), in ``w̃ = γ w``: in these
    coordinates the indefinite ``R`` is −I ⊕ I up to ``D11/γ`` terms, so the pencil stays well scaled
    for large γ, and the Riccati solution is unchanged."""
    B = np.hstack([g.B1 / gam, g.B2])
    D1 = np.hstack([g.D11 / gam, g.D12])
    R = D1.T @ D1 - np.diag(np.r_[np.ones(g.nw), np.zeros(g.nu)])
    return g.A, B, g.C1.T @ g.C1, R, g.C1.T @ D1


def _semidefinite_failure(name: str, M: np.ndarray, residual: float, gam: float, X, Y) -> RiccatiTest | None:
    """The failed test if the Riccati solution ``M`` (``name`` = ``"X >= 0"`` or ``"Y >= 0"``) is
    provably indefinite or too inaccurate to judge, else ``None``.

    X∞(γ) grows monotonically as γ decreases and turns indefinite only by passing through
    infinity: a genuine failure has λmin of the order of ‖X‖, a PSD-singular X shows rounding.
    The data are normalised to unit scale, so ‖X‖ is judged against 1 when X is ~ 0; the
    error of X is taken as a hundred times its relative residual."""
    nrm = max(float(np.linalg.norm(M, 2)), 1.0)
    lmin = float(np.linalg.eigvalsh(M)[0]) / nrm
    err = max(np.sqrt(EPS), 100 * (10 * M.shape[0] * EPS + residual))
    # a negative eigenvalue within a hundred errors is what a singular PSD X (modes w or z do
    # not reach) shows: judged PSD, as a failure there would prove nothing and, taken as one,
    # sends the bisection far above the optimum (seen on D-K scaled plants: Y's λmin ≈ −2e-8
    # with error 1.5e-8 between passes); the final controller is certified independently
    if lmin < -100 * err:
        return RiccatiTest(gam, False, name, lmin, err, gam, f"λmin = {lmin:.3e}·‖{name[0]}‖ (error {err:.1e})", X, Y)
    if err > _MAX_ERROR:
        return RiccatiTest(gam, False, name, lmin, err, 0.0, f"{name[0]} too inaccurate to decide (error {err:.1e})", X, Y)
    return None


def full_information_test(g: GeneralizedPlant, gamma: float, *, solution: str = "X") -> RiccatiTest:
    """The existence test of the full-information problem (measurement ``[x; w]``) at ``gamma``:
    ``γ > σ̄((I − D12 D12⁺) D11)`` and condition (ii) alone — the full-information problem of Doyle,
    Glover, Khargonekar & Francis 1989 and Stoorvogel 1992, ch. 3, in the X∞ half of ZDG96 Theorem
    17.1, which carries ``D11 ≠ 0`` (``condition`` is ``"parrott"``, ``"X exists"`` or ``"X >= 0"``).

    Every output-feedback controller is a full-information one (``u = K(C2 x + D21 w)``), so a
    proven failure bounds the output-feedback optimum below whatever ``D21`` is — the bound a
    singular measurement leaves (:mod:`synthesis.hinf.relaxation_bound`).  ``g`` as for
    :func:`riccati_test` on the control side: ``D12`` orthonormal columns, (A3) holds (the theorem's
    assumptions; ``D21`` may have any rank).  Applied to :meth:`GeneralizedPlant.transposed` it is
    the full-control test (condition (iii) alone): ``solution="Y"`` then names the Riccati solution
    as the original plant knows it in ``condition`` and ``detail``.

    Examples
    --------
    >>> from synthesis import partition
    >>> from synthesis.hinf import full_information_test
    >>> from synthesis.fullorder.normalize import normalize_plant
    >>> from synthesis.reference import mixed_sensitivity_sp
    >>> g = normalize_plant(partition(*mixed_sensitivity_sp())).g
    >>> c = normalize_plant(partition(*mixed_sensitivity_sp())).gamma_scale
    >>> [full_information_test(g, gam / c).passed for gam in (1.36, 1.37)]   # full optimum 1.3659
    [False, True]
    """
    gam = float(gamma)
    par = _control_parrott(g)
    if gam <= par:
        return RiccatiTest(gam, False, "parrott", par, par * 1e3 * EPS, par,
                           f"γ ≤ σ̄((I − D12 D12⁺) D11) = {par:.10g}, the feedthrough no control reaches")
    if solution not in ("X", "Y"):
        raise ValueError(f"solution must be 'X' or 'Y', got {solution!r}")
    x_eq = _x_equation(g, gam)
    X, rx, why = _riccati(*x_eq)
    if X is None:
        v, detail = _axis_evidence(g, *x_eq)
        return RiccatiTest(gam, False, f"{solution} exists", v, 0.0, v, f"{why}; {detail}")
    failed = _semidefinite_failure(f"{solution} >= 0", X, rx, gam, X, None)
    if failed is not None:
        return failed
    return RiccatiTest(gam, True, "", float(np.linalg.eigvalsh(X)[0]), rx, 0.0,
                       f"{solution}∞ exists and is positive semidefinite (residual {rx:.1e})", X=X)


def riccati_test(g: GeneralizedPlant, gamma: float, *, parrott: float | None = None) -> RiccatiTest:
    """Conditions (i)–(iv) of the module docstring for the normalised continuous plant ``g``.

    ``g`` must have ``D22 = 0``, ``dt = 0`` and orthonormal ``D12`` columns / ``D21`` rows (the
    output of :func:`synthesis.fullorder.normalize.normalize_plant`); ``parrott`` may pass a precomputed
    :func:`parrott_bound`.
    """
    gam = float(gamma)
    par = parrott_bound(g) if parrott is None else parrott
    if gam <= par:
        return RiccatiTest(gam, False, "parrott", par, par * 1e3 * EPS, par, f"γ ≤ Parrott bound {par:.10g} of D11")
    n = g.nx
    x_eq = _x_equation(g, gam)
    X, rx, why = _riccati(*x_eq)
    if X is None:
        v, detail = _axis_evidence(g, *x_eq)
        return RiccatiTest(gam, False, "X exists", v, 0.0, v, f"{why}; {detail}")
    # condition (iii): Y∞ is the X∞ of the transposed plant (its equation in z̃ = z/γ)
    y_eq = _x_equation(g.transposed(), gam)
    Y, ry, why = _riccati(*y_eq)
    if Y is None:
        v, detail = _axis_evidence(g, *y_eq)
        return RiccatiTest(gam, False, "Y exists", v, 0.0, v, f"{why}; {detail}", X=X)
    for name, M, res in (("X >= 0", X, rx), ("Y >= 0", Y, ry)):
        failed = _semidefinite_failure(name, M, res, gam, X, Y)
        if failed is not None:
            return failed
    rho = float(np.max(np.abs(np.linalg.eigvals(X @ Y)))) / gam**2
    err = 100 * (20 * n * EPS + rx + ry)
    if rho >= 1 - min(err, _MAX_ERROR) or err > _MAX_ERROR:
        return RiccatiTest(gam, False, "rho(XY) < gamma^2", rho, err, gam if rho - 1 > 100 * err else 0.0,
                           f"ρ(XY)/γ² = {rho:.12g} (error {err:.1e})", X, Y)
    return RiccatiTest(gam, True, "", rho, err, 0.0, f"ρ(XY)/γ² = {rho:.6g} (error {err:.1e})", X, Y)
