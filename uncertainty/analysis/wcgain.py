"""Worst-case gain of an uncertain system (MATLAB ``wcgain``), certified over all frequencies.

``sup { ‖F_u(H, Δ̄)‖∞ : Δ̄ structured, σ̄(Δ̄) ≤ 1 }`` (the modelled uncertainty).  Appending a full
complex performance block ``Δ_p`` (``nu × ny``) to the structure, the main-loop theorem gives:
the worst-case gain is below ``α`` iff ``μ(S_α H(jω)) < 1`` for every ω, where ``S_α`` divides
``H``'s output rows ``y`` by ``α`` (robust stability of the unit ball included).  So

* the upper bound is the smallest ``α`` for which this is proven: per frequency the skewed μ
  (:func:`synthesis.mu.skewed_mu`), then ``α* = (1 + rtol) × max`` proven on all of ``[0, ∞)``
  by constant scalings on intervals (:mod:`uncertainty.analysis.cover`), raising ``α*`` where a
  frequency between the grid points needs it;
* the lower bound is attained: the skewed-μ perturbation at the critical frequency becomes element
  values (:mod:`.perturbation`; a stable all-pass ``Δ̄(s)`` for an ultidyn), the member is formed
  and its H∞ norm (SLICOT AB13DD) is the lower bound.  For purely real uncertainty the parameter
  values are then improved by a direct search over the vertices, random points and a local
  refinement, each candidate scored by its member's H∞ norm.

If a member of the unit ball is unstable (skewed μ infinite at some frequency) the gain is
``inf`` and the destabilising values are returned.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import control
import numpy as np

from synthesis.core import Certificate, Check
from synthesis.core.numerics import ABS_SLACK, AGREE_RTOL
from synthesis.lti import hinfnorm, ss_data, stability_margin
from synthesis.mu import Block, BlockStructure, skewed_mu

from ..usys.elements import ULTIDyn, UReal
from ..usys.system import UncertainSystem
from .frequency import around_peaks, continuous_image, starting_grid
from .perturbation import named_values
from .pointwise import mu_method
from .proof import prove_below_one

__all__ = ["WorstCaseGain", "wcgain", "performance_structure"]


def performance_structure(blocks: BlockStructure, ny: int, nu: int) -> BlockStructure:
    """``blocks`` with a full complex ``nu × ny`` performance block appended (marked ``performance``):
    the structure of robust performance / worst-case gain for an ``ny × nu`` system.

    Examples
    --------
    >>> from synthesis import BlockStructure
    >>> from uncertainty import performance_structure
    >>> rp = performance_structure(BlockStructure.from_list([[1, 0], [1, 0]]), 2, 2)   # + a 2×2 performance block
    >>> rp.to_list(), rp.performance_index
    ([[1, 0], [1, 0], [2, 2]], 2)
    """
    return BlockStructure(tuple(blocks.blocks) + (Block("complex", nu, ny, performance=True),))


@dataclass(frozen=True)
class WorstCaseGain:
    """Result of :func:`wcgain` (MATLAB's ``wcg`` and ``wcu``).

    ``lower`` (attained: the H∞ norm of ``worst_system``) ≤ worst-case gain ≤ ``upper`` (proven on
    ``[0, ∞)``; ``inf`` if robust stability of the unit ball is not proven);
    ``critical_frequency`` (rad/s) where the worst perturbation was built; ``worst``:
    ``{name: value}`` in the elements' units; ``worst_system``: the member (``None`` if a ucomplex
    value is complex); ``nominal``: ``‖nominal‖∞``; ``omega``/``upper_points``/``lower_points``:
    per-frequency skewed μ (own rad/s); ``intervals``: the certified frequency intervals.

    Examples
    --------
    >>> import control
    >>> from uncertainty import ureal, wcgain
    >>> wc = wcgain(ureal("g", 1.0, plusminus=0.5) * control.tf([1.0], [1.0, 1.0]))
    >>> type(wc).__name__, round(float(wc.worst["g"]), 4), round(wc.critical_frequency, 3)
    ('WorstCaseGain', 1.5, 0.0)
    """

    lower: float
    upper: float
    critical_frequency: float
    worst: dict
    worst_system: control.StateSpace | None
    nominal: float
    robustly_stable: bool | None
    omega: np.ndarray
    upper_points: np.ndarray
    lower_points: np.ndarray
    intervals: np.ndarray
    names: tuple
    certificate: Certificate
    seconds: float
    info: dict = field(default_factory=dict)

    def __str__(self) -> str:
        return (f"worst-case gain in [{self.lower:.6g}, {self.upper:.6g}] (nominal {self.nominal:.6g}); "
                f"critical frequency {self.critical_frequency:.6g} rad/s\n{self.certificate}")


def _scaled(sys, ny: int, alpha: float) -> control.StateSpace:
    A, B, C, D = ss_data(sys)
    C, D = C.copy(), D.copy()
    C[-ny:] /= alpha
    D[-ny:] /= alpha
    return control.ss(A, B, C, D)


def _real_search(usys, names, start: dict, best: float, rng, n_random: int = 8) -> tuple[dict, float]:
    """Improve real parameter values by their members' H∞ norms: vertices (≤ 64), random points
    and a shrinking random local search around the best, all inside the ranges."""
    els = usys.elements
    N = len(names)
    norm = lambda vals: hinfnorm(usys.usubs(vals))[0]
    to_vals = lambda x: {n: els[n].denormalize(float(v)) for n, v in zip(names, x)}
    x_best = np.array([els[n].normalize(start[n]) for n in names])
    cands = [np.array(v, float) for v in np.array(np.meshgrid(*[[-1.0, 1.0]] * N)).reshape(N, -1).T][:64]
    cands += list(rng.uniform(-1, 1, size=(n_random, N)))
    for x in cands:
        g = norm(to_vals(x))
        if g > best:
            best, x_best = g, x
    step = 0.25
    for _ in range(16):
        x = np.clip(x_best + step * rng.standard_normal(N), -1, 1)
        g = norm(to_vals(x))
        if g > best:
            best, x_best = g, x
        else:
            step *= 0.8
    return to_vals(x_best), best


def _inside(elements, values) -> bool:
    """Every value within its element's range / disc / norm bound (normalised size ≤ 1)."""
    for n, v in values.items():
        e = elements[n]
        if isinstance(e, ULTIDyn):
            g = hinfnorm(v)[0] if isinstance(v, control.StateSpace) else float(np.linalg.norm(v, 2))
            if g > e.bound * (1 + 1e-9):
                return False
        elif abs(e.normalize(v)) > 1 + 1e-9:
            return False
    return True


def wcgain(usys: UncertainSystem, *, rtol: float = 1e-3, omega=None, rng=None, max_points: int = 400,
           max_trials: int = 2, max_seconds: float | None = None) -> WorstCaseGain:
    """Worst-case H∞ gain of ``usys`` over its modelled uncertainty, with a proven upper bound and
    an attained lower bound (module docstring).

    ``rtol``: relative slack of the certified level (the reported gap is at least this);
    ``max_trials``: proofs attempted between the attained gain and the first proven level (each
    halves the gap in log scale, down to ``10·rtol``);
    ``omega``: extra frequencies (rad/s), never needed for soundness; ``rng``: seed or Generator
    for the μ lower bounds and the real-parameter search; ``max_points``, ``max_seconds``: the
    budget (frequencies per proof, wall-clock seconds after which no new proof or frequency is
    started); when it runs out the smallest level proven so far is returned (``inf`` if none,
    with the attained lower bound) and ``info["budget"]["hit"]`` says so.
    Returns :class:`WorstCaseGain`.
    Raises ``TypeError`` for a non-uncertain input, ``ValueError`` (from ``lft``) for a system
    without uncertain elements.

    Examples
    --------
    >>> import control
    >>> from uncertainty import ureal, wcgain
    >>> g = ureal("g", 1.0, plusminus=0.5)
    >>> wc = wcgain(g * control.tf([1.0], [1.0, 1.0]))              # max over g of ||g/(s + 1)||∞ = 1.5
    >>> round(wc.lower, 4), bool(1.5 <= wc.upper <= 1.5 * 1.01), round(wc.nominal, 4), wc.certificate.passed
    (1.5, True, 1.0, True)
    """
    t0 = time.perf_counter()
    if not isinstance(usys, UncertainSystem):
        raise TypeError(f"wcgain needs an UncertainSystem, got {type(usys).__name__}")
    P, bs, names = usys.lft()
    elements = usys.elements
    ny, nu = usys.shape
    bsp = performance_structure(bs, ny, nu)
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(0 if rng is None else rng)
    nom_margin = stability_margin(P) if P.nstates else np.inf
    nominal_gain = hinfnorm(usys.nominal)[0]
    if not nom_margin > 0 or usys.hidden_modes:
        cert = Certificate((Check("nominal system stable", False, nom_margin, 0.0),))
        return WorstCaseGain(np.inf, np.inf, np.nan, {}, None, nominal_gain, False, np.zeros(0), np.zeros(0),
                             np.zeros(0), np.zeros((0, 2)), names, cert, time.perf_counter() - t0)
    img = continuous_image(P)
    method = mu_method(bsp)
    store: dict = {}
    sk_ok = [True]
    # AB13MD screens mixed structures only roughly (the proofs below settle the digits)
    screen_tol = rtol if method == "fast" else 1e-2

    def skew(wc, lower: bool):
        wc = np.asarray(wc, float)
        # the screening is coarse; a lower bound's witness is only as good as its bisection
        sk = skewed_mu(img.response(wc), bsp, method=method, lower=lower, rng=gen,
                       rtol=rtol / 100 if lower else screen_tol)
        sk_ok[0] = sk_ok[0] and sk.certificate.passed
        for i, w in enumerate(wc):
            prev = store.get(float(w))
            low, D = (float(sk.lower[i]), sk.Delta[i]) if lower else ((prev[1], prev[2]) if prev else (0.0, None))
            store[float(w)] = (float(sk.upper[i]), low, D)

    skew(starting_grid(img, omega, per_decade=4), lower=False)
    for _ in range(2):
        wc = np.array(sorted(store))
        new = around_peaks(wc, np.array([min(store[w][0], 1e300) for w in wc]), n_peaks=2, width=8)
        if new.size:
            skew(new, lower=False)
    # lower bounds where the upper bound peaks
    wc = np.array(sorted(store))
    up = np.array([store[w][0] for w in wc])
    top = wc[np.argsort(np.where(np.isfinite(up), up, 1e300))[::-1][:6]]
    skew(top, lower=True)
    for _ in range(2):   # then sharpen the frequency of the best one
        wl = np.array([w for w in sorted(store) if store[w][2] is not None])
        new = around_peaks(wl, np.array([store[w][1] for w in wl]), n_peaks=1, width=8)
        if new.size and np.all(np.isfinite([store[w][1] for w in wl])):
            skew(new, lower=True)
    checks = [Check("nominal system stable", True, nom_margin, 0.0)]

    # --- the attained lower bound
    best_w = max(store, key=lambda w: store[w][1])
    low_mu, D = store[best_w][1], store[best_w][2]
    nr, nc = bs.n_rows, bs.n_cols
    w_own = float(img.to_own(best_w))
    worst, member, lower = {}, None, low_mu
    if np.isinf(low_mu):
        # a member of the unit ball is unstable: the destabilising part alone
        worst, _ = named_values(elements, names, bs, D[:nr, :nc], w_own, usys.dt)
        cert = Certificate(tuple(checks) + (Check("a member of the modelled set is unstable", True,
                                                   detail="skewed μ lower bound infinite"),))
        wc = np.array(sorted(store))
        return WorstCaseGain(np.inf, np.inf, w_own, worst, None, float(nominal_gain), False, img.to_own(wc),
                             np.array([store[w][0] for w in wc]), np.array([store[w][1] for w in wc]),
                             np.zeros((0, 2)), names, cert, time.perf_counter() - t0)
    if D is not None and low_mu > 0:
        worst, realisable = named_values(elements, names, bs, D[:nr, :nc], w_own, usys.dt)
        if realisable and not any(isinstance(v, complex) for v in worst.values()):
            member = usys.usubs(worst)
            lower = hinfnorm(member)[0]
    if all(isinstance(elements[n], UReal) for n in names):
        start = worst or {n: elements[n].nominal for n in names}
        worst, lower = _real_search(usys, names, start, lower if member is not None else -1.0, gen)
        member = usys.usubs(worst)

    # --- the certified upper bound: the smallest α proven, starting from the attained gain
    deadline = None if max_seconds is None else t0 + float(max_seconds)
    out_of_time = lambda: deadline is not None and time.perf_counter() > deadline
    attempt = lambda alpha: prove_below_one(_scaled(img.sys, ny, alpha), bsp, np.array(sorted(store)), rng=gen,
                                            max_points=max_points, deadline=deadline)

    # first the attained gain plus a margin for the D-G gap, then the screening's level (cheap to
    # prove: its scalings exist), then bisection in log between the last failure and success
    a_lo = max(lower, nominal_gain, 1e-300)
    a_hi = (1 + rtol) * max(store[w][0] for w in store)
    covered, intervals = False, np.zeros((0, 2))
    first = (1 + 10 * rtol) * a_lo
    if first < a_hi:
        ok, iv, _ = attempt(first)
        if ok:
            covered, intervals, a_hi = True, iv, first
        else:
            a_lo = first
    for _ in range(8):
        if covered or not np.isfinite(a_hi) or out_of_time():
            break
        ok, iv, exceeded = attempt(a_hi)
        if ok:
            covered, intervals = True, iv
            break
        if exceeded.size:
            skew(exceeded, lower=False)
        a_hi = max(a_hi * (1 + 10 * rtol), (1 + rtol) * max(store[w][0] for w in store))
    for _ in range(max_trials):
        if not covered or a_hi / a_lo <= 1 + 10 * rtol or out_of_time():
            break
        trial = float(np.sqrt(a_lo * a_hi))
        ok, iv, _ = attempt(trial)
        if ok:
            a_hi, intervals = trial, iv
        else:
            a_lo = trial
    upper = float(a_hi) if covered else np.inf
    checks.append(Check("μ(S_α H) < 1 proven on [0, ∞) at α = upper", covered, upper, np.nan,
                        f"{len(intervals)} certified interval(s)"))
    checks.append(Check("per-frequency skewed-μ certificates", bool(sk_ok[0])))
    checks.append(Check("worst member attains the lower bound (AB13DD)",
                        member is None or abs(hinfnorm(member)[0] - lower) <= AGREE_RTOL * max(1.0, lower),
                        lower, low_mu, "the lower bound is the norm of the returned member"))
    checks.append(Check("worst perturbation inside the modelled set", _inside(elements, worst)))
    checks.append(Check("nominal ≤ lower ≤ upper", nominal_gain <= lower * (1 + AGREE_RTOL) + ABS_SLACK
                        and lower <= upper * (1 + AGREE_RTOL), lower, upper))
    robust = True if covered else None
    wc = np.array(sorted(store))
    return WorstCaseGain(
        lower=float(lower), upper=upper, critical_frequency=w_own, worst=worst, worst_system=member,
        nominal=float(nominal_gain), robustly_stable=robust, omega=img.to_own(wc),
        upper_points=np.array([store[w][0] for w in wc]), lower_points=np.array([store[w][1] for w in wc]),
        intervals=img.to_own(intervals) if intervals.size else intervals, names=names,
        certificate=Certificate(tuple(checks)), seconds=time.perf_counter() - t0,
        info={"budget": {"max_points": int(max_points), "max_seconds": max_seconds, "hit": bool(out_of_time())}})
