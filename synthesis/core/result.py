"""The result of ``hinfsyn`` and ``h2syn``: a controller, its certificate, and a proven optimality bracket.

Every result states how good it is with evidence computed apart from the solver:

* ``gamma`` — the closed-loop norm of the returned controller, re-evaluated by SLICOT (AB13DD for
  H∞, AB13BD for H2) on ``F_l(P, K)``; an upper bound on the optimum;
* ``gamma_lower`` — a lower bound on the optimum over all stabilising controllers, with the
  evidence that proves it (:class:`LowerBound`: a failed Riccati existence test, a dual-feasible
  point of the LMI evaluated in floating point, the analytic H2 optimum, or Parrott's bound);
* ``gap = gamma / gamma_lower − 1``, the proven relative distance to the optimum.

``status`` is one word of :mod:`synthesis.core.status`; ``success`` is derived, never stored: the
controller's certificate passes and the gap is within ``gap_tol`` (for a requested ``gamma``:
the request is met).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterator

import control
import numpy as np

from ..lti import GeneralizedPlant, balance, is_discrete, lft_lower, stability_margin
from ..lti.norms import h2norm, hinfnorm, hinfnorm_grid
from .certificate import Certificate, Check
from .numerics import ABS_SLACK, AGREE_RTOL, REMEASURE_RTOL
from .status import INFEASIBLE, NO_SOLUTION, SOLVED, result_status

__all__ = ["SynthesisResult", "LowerBound", "Certified", "synthesis_certificate", "best_certified", "better_result",
           "certified_better", "make_result", "NO_LOWER_BOUND"]

# A re-evaluated norm may exceed the bound the method claims by this relative amount only.
_BOUND_RTOL = REMEASURE_RTOL
# The certificate's own sweep, independent of AB13DD (which hinfnorm already cross-checks densely).
_SWEEP_POINTS = 600


@dataclass(frozen=True)
class LowerBound:
    """A proven lower bound on an optimal closed-loop norm, and its evidence.

    ``method``: ``"riccati test"`` (the existence conditions fail at ``value``), ``"lmi dual"``
    (a dual-feasible point of the γ-minimisation, weak duality), ``"h2 riccati"`` (the analytic
    H2 optimum from the two Riccati solutions), ``"full information test"`` / ``"full control test"``
    (the existence test of that relaxation fails at ``value``: a singular plant's Riccati-type
    bound, :mod:`synthesis.hinf.relaxation_bound`), ``"parrott"`` (Parrott's theorem at a point of the
    frequency axis, at infinity, inside the unstable region or at an unstable zero: the part of the
    closed loop there that no controller changes), or ``"none"``.  ``bounds`` says what is bounded (the optimum over all
    stabilising controllers, or the constrained LMI as posed).  ``evidence`` is the record the
    method produced (e.g. :class:`synthesis.hinf.RiccatiTest`).

    Examples
    --------
    >>> from synthesis import hinfsyn
    >>> from synthesis.reference import scherer_example7
    >>> res = hinfsyn(*scherer_example7("hinf"), method="riccati")   # Scherer et al. 1997, Ex. 7: 9.5081
    >>> lb = res.lower_bound
    >>> lb.method, round(lb.value, 3), lb.value <= res.gamma
    ('riccati test', 9.508, True)
    """

    value: float
    method: str
    bounds: str = "the optimum over all stabilising controllers"
    detail: str = ""
    evidence: Any = field(default=None, repr=False, compare=False)

    def __str__(self) -> str:
        return f"{self.value:.10g} by {self.method} ({self.bounds}){': ' + self.detail if self.detail else ''}"


NO_LOWER_BOUND = LowerBound(0.0, "none", detail="no lower bound was proven")


@dataclass(frozen=True)
class SynthesisResult:
    """An H∞ or H2 controller with its evidence.

    Attributes
    ----------
    K : control.StateSpace or None
        Controller (``ncon × nmeas``, the plant's ``dt``), positive feedback ``u = K y``
        (:func:`synthesis.lti.lft_lower`); ``None`` when none was certified.
    gamma : float
        Achieved closed-loop norm ‖F_l(P, K)‖ (H∞ or H2 per ``norm``) re-evaluated by SLICOT on
        the returned controller (``inf`` without a controller).
    gamma_lower : float
        Proven lower bound on the optimum (see ``lower_bound`` for the evidence).
    closed_loop : control.StateSpace or None
        ``F_l(P, K)`` from ``w`` to ``z``.
    certificate : Certificate
        The controller's evidence: closed-loop stability, the re-evaluated norm within the
        method's bound, a frequency sweep cross-check, and any user pole region.
    status : str
        ``"optimal"``, ``"suboptimal"``, ``"infeasible"`` or ``"solver_failed"``.
    seconds : float
        Wall time.
    method, norm : str
        ``"lmi"`` / ``"riccati"``; ``"hinf"`` / ``"h2"``.
    lower_bound : LowerBound
        ``gamma_lower`` with its evidence.
    gap_tol : float
        The tolerance ``success`` applies to ``gap``.
    gamma_target : float or None
        A requested γ (suboptimal design): then success means ``gamma <= gamma_target``.
    gamma_solver : float
        The bound the method itself claims for ``K`` (the LMI's γ, the Riccati bisection's γ).
    problem, variables :
        For LMI results: the cvxpy problem and its variables (see :meth:`resolve`).
    info : dict
        Method diagnostics (solver statuses and times, normalisation, attempts).
    setup : object
        What :meth:`resolve` needs to re-solve with user constraints (LMI results only).

    Unpacks as python-control's ``hinfsyn`` does: ``K, CL, gam, info = hinfsyn(P, nmeas, ncon)``.

    Examples
    --------
    >>> from synthesis import hinfsyn
    >>> from synthesis.reference import additive_unstable
    >>> res = hinfsyn(*additive_unstable(), method="lmi")   # gamma_opt = 2
    >>> res.status, res.success, round(res.gamma, 4), res.gamma_lower <= 2.0 <= res.gamma
    ('optimal', True, 2.0, True)
    >>> res.gap <= res.gap_tol, res.certificate.passed
    (True, True)
    >>> K, CL, gamma, info = res                               # unpacks like python-control's hinfsyn
    >>> K.shape, info is res.info          # info: the method's diagnostics (a dict)
    ((1, 1), True)
    """

    K: control.StateSpace | None
    gamma: float
    gamma_lower: float
    closed_loop: control.StateSpace | None
    certificate: Certificate
    status: str
    seconds: float
    method: str
    norm: str
    lower_bound: LowerBound = NO_LOWER_BOUND
    gap_tol: float = 1e-4
    gamma_target: float | None = None
    gamma_solver: float = float("nan")
    problem: Any = None
    variables: Any = None
    info: dict = field(default_factory=dict)
    setup: Any = field(default=None, repr=False, compare=False)

    @property
    def gap(self) -> float:
        """``gamma / gamma_lower − 1`` (``inf`` without a positive lower bound or a controller;
        0 when both are 0)."""
        if not np.isfinite(self.gamma):
            return np.inf
        if self.gamma_lower > 0:
            return max(self.gamma / self.gamma_lower - 1.0, 0.0)
        return 0.0 if self.gamma <= 0 else np.inf

    @property
    def success(self) -> bool:
        """A certified controller that is within ``gap_tol`` of the optimum (or meets the requested
        ``gamma_target``)."""
        if self.K is None or not self.certificate.passed:
            return False
        if self.gamma_target is not None:
            return self.gamma <= self.gamma_target * (1 + _BOUND_RTOL)
        return self.gap <= self.gap_tol

    def __iter__(self) -> Iterator:
        return iter((self.K, self.closed_loop, self.gamma, self.info))

    def resolve(self, constraints=(), *, gamma: float | None = None, backoff: float | None = None) -> "SynthesisResult":
        """Re-solve the LMI with extra cvxpy ``constraints`` on :attr:`variables` (e.g.
        :func:`synthesis.fullorder.sgc.pole_region`), and/or at a requested ``gamma``; the controller is
        reconstructed and re-certified, with a bracket for the constrained problem."""
        if self.setup is None:
            raise ValueError(f"resolve() needs an LMI result; this one came from method={self.method!r}")
        # one pole region (it iterates over its constraints, but must stay whole for the certificate)
        if hasattr(constraints, "contains") or not hasattr(constraints, "__iter__"):
            constraints = (constraints,)
        return self.setup.resolve(tuple(constraints), gamma=gamma, backoff=backoff)

    def __str__(self) -> str:
        return (f"{self.norm} synthesis by {self.method}: status {self.status}, gamma = {self.gamma:.10g}, "
                f"gamma_lower = {self.gamma_lower:.10g}, gap = {self.gap:.3g} (tol {self.gap_tol:g}), "
                f"{self.seconds:.3f} s\n  lower bound: {self.lower_bound}\n{self.certificate}")


def make_result(*, K, gamma: float, closed_loop, certificate: Certificate, lower_bound: LowerBound,
                seconds: float, method: str, norm: str, gap_tol: float, gamma_target: float | None = None,
                gamma_solver: float = float("nan"), failure: str = "", **extra) -> SynthesisResult:
    """Build a result and give it its status (the one place the status rule lives).

    ``infeasible`` when a requested ``gamma_target`` lies below the proven lower bound (or
    ``failure == "infeasible"``); ``solver_failed`` without a certified controller;
    otherwise ``optimal`` or ``suboptimal`` by the gap (or by whether the target is met).
    """
    certified = K is not None and certificate.passed
    if certified and lower_bound.value > gamma * (1 + AGREE_RTOL):
        # a certified controller refutes the bound: the evidence was wrong, so no bound is claimed
        lower_bound = LowerBound(0.0, "none", detail=f"contradicted: {lower_bound} exceeds the certified "
                                                     f"norm {gamma:.10g}", evidence=lower_bound)
    target_below = gamma_target is not None and gamma_target < lower_bound.value
    # the method's evidence as a solve outcome: proven infeasible, or solved
    infeasible = failure == INFEASIBLE or (target_below and not certified)
    if gamma_target is not None:
        proven = gamma <= gamma_target * (1 + _BOUND_RTOL)
    else:
        lb = lower_bound.value
        gap = max(gamma / lb - 1.0, 0.0) if lb > 0 else (0.0 if gamma <= 0 else np.inf)
        proven = gap <= gap_tol
    status = result_status(certified and not infeasible, NO_SOLUTION if infeasible else SOLVED, proven)
    return SynthesisResult(K=None if status == INFEASIBLE else K, gamma=float(gamma),
                           gamma_lower=float(lower_bound.value), closed_loop=closed_loop, certificate=certificate,
                           status=status, seconds=seconds, method=method, norm=norm, lower_bound=lower_bound,
                           gap_tol=gap_tol, gamma_target=gamma_target, gamma_solver=float(gamma_solver), **extra)


def certified_better(passed: bool, value: float, incumbent_passed: bool, incumbent_value: float) -> bool:
    """Whether a candidate (its certificate ``passed``, its achieved ``value``) replaces an
    incumbent: it is certified, and the incumbent is not or achieves more.  The one comparison
    of every search that keeps the best certified answer.

    >>> certified_better(True, 2.0, False, 1.0), certified_better(True, 2.0, True, 1.0), certified_better(False, 0.5, False, 1.0)
    (True, False, False)
    """
    return bool(passed) and (not incumbent_passed or value < incumbent_value)


def better_result(a: SynthesisResult | None, b: SynthesisResult) -> SynthesisResult:
    """Of two attempts at the same problem, the certified one with the smaller achieved norm (its
    lower bound raised to the better of the two; ``a`` may be ``None``)."""
    if a is None:
        return b
    win, other = (b, a) if certified_better(b.certificate.passed, b.gamma, a.certificate.passed, a.gamma) else (a, b)
    if other.lower_bound.value > win.lower_bound.value and other.lower_bound.bounds == win.lower_bound.bounds:
        return make_result(K=win.K, gamma=win.gamma, closed_loop=win.closed_loop, certificate=win.certificate,
                           lower_bound=other.lower_bound, seconds=max(a.seconds, b.seconds), method=win.method,
                           norm=win.norm, gap_tol=win.gap_tol, gamma_target=win.gamma_target,
                           gamma_solver=win.gamma_solver, problem=win.problem, variables=win.variables,
                           info=win.info, setup=win.setup)
    return win


@dataclass(frozen=True)
class Certified:
    """A controller with its certificate, achieved norm and closed loop (see :func:`synthesis_certificate`)."""

    K: control.StateSpace
    certificate: Certificate
    achieved: float
    closed_loop: control.StateSpace | None
    label: str = ""

    @property
    def passed(self) -> bool:
        return self.certificate.passed


def best_certified(cands) -> Certified | None:
    """The certified candidate with the smallest achieved norm; else the first one (``None`` if
    there are none), so that a failing certificate can still be reported."""
    cands = [c for c in cands if c is not None]
    ok = [c for c in cands if c.passed]
    if ok:
        return min(ok, key=lambda c: c.achieved)
    return cands[0] if cands else None


def synthesis_certificate(P_ss, g: GeneralizedPlant, K, norm: str, bound: float | None = None,
                          rtol: float = _BOUND_RTOL, regions=(), label: str = "") -> Certified:
    """Certify a controller ``K`` for plant ``P_ss``.

    Checks: closed loop stable (pole margin > 0); the achieved norm (AB13DD / AB13BD) finite and,
    when the method claims a ``bound``, ≤ ``bound (1 + rtol)``; for H∞, a 600-point frequency sweep
    never exceeds AB13DD's value; each pole region in ``regions`` (objects with
    ``contains(poles) -> (bool, detail)`` and a ``name``) holds for the closed-loop poles.
    """
    checks = []
    try:
        cl = lft_lower(P_ss, K, g.ny, g.nu)
    except ValueError as exc:
        return Certified(K, Certificate((Check("well-posed interconnection", False, detail=str(exc)),)), np.inf,
                         None, label)
    margin = stability_margin(cl)
    checks.append(Check("closed loop stable", margin > 0, value=margin, bound=0.0,
                        detail="pole margin " + ("1 - max|p|" if is_discrete(cl) else "-max Re p")))
    if norm == "hinf":
        achieved, wpk = hinfnorm(cl)
    else:
        achieved, wpk = h2norm(cl), np.nan
    detail = f"peak at {wpk:.4g} rad/s" if norm == "hinf" else ""
    if bound is None:
        checks.append(Check(f"{norm} norm (SLICOT) finite", bool(np.isfinite(achieved)), value=achieved,
                            detail=detail))
    else:
        ok = bool(np.isfinite(achieved) and achieved <= bound * (1 + rtol) + ABS_SLACK)
        checks.append(Check(f"{norm} norm (SLICOT) within the method's bound", ok, value=achieved,
                            bound=bound * (1 + rtol), detail=detail))
    if norm == "hinf" and np.isfinite(achieved):
        wmax = np.pi / cl.dt if is_discrete(cl) else None
        poles_abs = np.abs(np.linalg.eigvals(cl.A)) if cl.nstates else np.ones(1)
        if is_discrete(cl):
            omega = np.linspace(0, wmax, _SWEEP_POINTS)
        else:
            lo, hi = max(poles_abs.min(initial=1.0) * 1e-3, 1e-8), max(poles_abs.max(initial=1.0) * 1e3, 1.0)
            omega = np.r_[0.0, np.logspace(np.log10(lo), np.log10(hi), _SWEEP_POINTS - 1)]
        if np.isfinite(wpk):
            omega = np.r_[omega, wpk]
        # evaluated on the balanced realisation, as AB13DD is: the raw closed loop of a controller with
        # a pole at 10⁵ rad/s next to a weight pole at 10⁻³ loses six digits at low frequency
        grid_peak, _ = hinfnorm_grid(balance(cl)[0], omega)
        checks.append(Check("grid sweep <= AB13DD norm", grid_peak <= achieved * (1 + REMEASURE_RTOL) + ABS_SLACK,
                            value=grid_peak, bound=achieved, detail=f"{_SWEEP_POINTS}-point σ̄ sweep"))
    if regions:
        p = np.linalg.eigvals(cl.A) if cl.nstates else np.zeros(0, complex)
        for reg in regions:
            held, det = reg.contains(p)
            checks.append(Check(f"closed-loop poles in {reg.name}", held, detail=det))
    return Certified(K, Certificate(tuple(checks)), float(achieved), cl, label)
