"""Tests of robstab / wcgain / robgain on uncertain systems (uncertainty.analysis).

Independent checks: the hand-built μ analysis of S&P's distillation column (inverse-based
controller, S&P §8.12.4: RS μ 0.5242 on the 61-point grid), μ = σ̄ for one full complex block
(so the margin is 1/‖M‖∞ by AB13DD), the exact stability interval of the ACC spring by bisection on
the closed-loop poles, and random members (no sample beats an upper bound; the returned
perturbation attains the lower bound).
"""

from __future__ import annotations

import control
import numpy as np
import scipy.linalg
import pytest

from synthesis import h2syn, hinfsyn
from synthesis.core import rounding_tolerance
from synthesis.lti import freqresp, hinfnorm, lft_lower as lft_ss, poles, response_condition
from synthesis.mu import mu_bounds
from synthesis.reference import distillation_inverse_controller, distillation_plant
from uncertainty.analysis import Scaling, certified_interval, robgain, robstab, wcgain
from uncertainty.reference import acc_benchmark, distillation
from uncertainty.usys import feedback, lft_lower, ucomplex, ultidyn, ureal

# the module-scoped fixtures are computed once: under pytest-xdist these tests share one worker
pytestmark = pytest.mark.xdist_group("test_robust_analysis")

s = control.tf("s")


@pytest.fixture(scope="module")
def distillation_loop():
    P, nm, nc = distillation()
    return lft_lower(P, distillation_inverse_controller(), nm, nc)


def _acc_controller(rho, nu, kind):
    """A nominal LQG (h2) or H∞ design for the ACC benchmark: z = [x2; ρ u], y = x2 + ν n."""
    G = acc_benchmark()[0].nominal                       # [w, n, u] -> [x2, x2 + n]
    Pn = control.ss(G.A, G.B, np.vstack([G.C[:1], np.zeros((1, 4)), G.C[1:]]),
                    np.array([[0, 0, 0], [0, 0, rho], [0, nu, 0]]))
    return (h2syn if kind == "h2" else hinfsyn)(Pn, 1, 1, method="riccati").K


def _stable_k_interval(CL):
    """The interval of spring constants around the nominal 1.25 for which the closed loop is
    stable, independent of μ: A(k) = A0 + k A1 is affine in k, and a pole reaches the imaginary axis
    (λ_i + λ_j = 0 for a pair) exactly where the Kronecker sum A(k) ⊕ A(k) is singular — the real
    generalized eigenvalues of (A0 ⊕ A0, −A1 ⊕ A1); each is kept if the pair it zeroes is imaginary
    (a bisection on computed poles is only as accurate as the poles, ~1e-5 near a double root)."""
    A0 = CL.usubs(k=0.0).A
    A1 = CL.usubs(k=1.0).A - A0
    assert np.allclose(CL.usubs(k=2.0).A, A0 + 2 * A1, atol=1e-12 * np.abs(A0).max())
    n = A0.shape[0]
    I = np.eye(n)
    ks = scipy.linalg.eigvals(np.kron(A0, I) + np.kron(I, A0), -(np.kron(A1, I) + np.kron(I, A1)))
    ks = ks[np.isfinite(ks)]
    ks = np.unique(np.round(ks[np.abs(ks.imag) <= 1e-9 * np.maximum(1.0, np.abs(ks))].real, 12))
    crossing = []
    for k in ks:
        lam = np.linalg.eigvals(A0 + k * A1)
        i = int(np.argmin(np.abs(lam.real)))
        if abs(lam[i].imag) > 1e3 * abs(lam[i].real) or abs(lam[i]) <= 1e-9 * np.abs(A0).max():
            crossing.append(k)
    crossing = np.array(crossing)
    below, above = crossing[crossing < 1.25], crossing[crossing > 1.25]
    return (below.max() if below.size else 1e-3), (above.min() if above.size else 50.0)


# ---------------------------------------------------------------- the certified frequency interval


def test_certified_interval_matches_closed_form():
    """M = 1/(s+1), D = 1: |M(jω)| ≤ β exactly for ω ≥ sqrt(1/β² − 1)."""
    M = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
    resp = lambda w: freqresp(M, w)
    sc = Scaling(np.eye(1, dtype=complex), np.eye(1, dtype=complex))
    beta = 0.5
    lo, hi = certified_interval(M, sc, beta, 10.0, resp)
    assert lo == pytest.approx(np.sqrt(1 / beta ** 2 - 1), rel=1e-9) and hi == np.inf
    assert certified_interval(M, sc, beta, 1.0, resp) is None        # |M(j)| = 0.707 > 0.5


# ---------------------------------------------------------------- robstab


def test_robstab_distillation_agrees_with_hand_built_mu(distillation_loop):
    r = robstab(distillation_loop)
    assert r.certificate.passed, str(r.certificate)
    assert r.robustly_stable is True and r.names == ("d1", "d2")
    # hand-built μ of the RS channel N11 on a dense grid lies between our bounds
    P, nm, nc, bs = distillation_plant()
    N = lft_ss(P, distillation_inverse_controller(), nm, nc)
    om = np.logspace(-3, 3, 601)
    grid = mu_bounds(freqresp(N, om)[:, :2, :2], [[1, 1], [1, 1]], lower=False).upper.max()
    assert 0.5242 <= grid <= r.mu.upper * (1 + 1e-9)               # S&P's 61-point value, then ours
    assert r.mu.upper <= grid * 1.002 and r.mu.lower >= grid * 0.995
    assert r.lower == pytest.approx(1 / r.mu.upper) and r.upper == pytest.approx(1 / r.mu.lower)
    # the destabilising Δ(s) are stable, of size 1/μ_lower, and put a pole at jω_c
    for d in r.destabilizing.values():
        assert control.ss(d).nstates <= 1 and hinfnorm(d)[0] == pytest.approx(r.upper, rel=1e-6)
    p = poles(r.destabilized)
    assert np.min(np.abs(p - 1j * r.critical_frequency)) < 1e-6 * max(1, r.critical_frequency)
    # every member of a ball slightly smaller than the margin is stable
    systems, _ = (distillation_loop).sample(8, 3)
    assert all(np.max(poles(S).real) < 0 for S in systems)


@pytest.mark.parametrize("bound", [0.3, 1.0])
def test_robstab_full_block_is_inverse_hinf_norm(bound):
    """One full complex block: μ = σ̄, so the margin is 1/‖M‖∞ (AB13DD), continuous and discrete."""
    G = control.ss(3 * (s + 0.5) / ((s + 1) * (s ** 2 + 0.4 * s + 4)))
    D = ultidyn("D", (1, 1), bound)
    for sysu in (feedback(G, D), feedback(control.c2d(G, 0.05), D)):
        r = robstab(sysu)
        M = control.ss(G.A, G.B, G.C, G.D, 0) if not sysu.dt else control.c2d(G, 0.05)
        target = 1.0 / (bound * hinfnorm(M)[0])
        assert r.certificate.passed, str(r.certificate)
        assert r.lower <= target <= r.upper and r.upper <= target * 1.002


@pytest.mark.parametrize("dt", [0.0, 0.05])
def test_wcgain_open_loop_multiplicative_is_closed_form(dt):
    """G (1 + b Δ) with no feedback through Δ: the worst case aligns Δ(jω) with G's phase, so the
    worst-case gain is (1 + b) ‖G‖∞ exactly; the returned Δ(s) is a stable all-pass times b."""
    G = control.ss(3 * (s + 0.5) / ((s + 1) * (s ** 2 + 0.4 * s + 4)))
    G = control.c2d(G, dt) if dt else G
    b = 0.4
    g = wcgain(G * (1 + ultidyn("D", (1, 1), b)))
    target = (1 + b) * hinfnorm(G)[0]
    assert g.certificate.passed, str(g.certificate)
    assert g.lower <= target * (1 + 1e-9) and target <= g.upper * (1 + 1e-9) and g.upper <= target * 1.002
    # tol: the attained member is built from the witness of the skewed-μ lower bisection, which
    # wcgain runs to rtol/100 = 1e-5 relative (default rtol 1e-3)
    assert g.lower >= target * (1 - 1e-5)
    nD = hinfnorm(g.worst["D"])[0]                 # on the boundary of the set, to the bisection's 1e-5
    assert b * (1 - 1e-4) <= nD <= b * (1 + 1e-9)
    assert g.worst["D"].nstates == 0 or (g.worst["D"].dt or 0) == dt


@pytest.mark.numerics
def test_robstab_acc_matches_exact_spring_interval():
    """The margin brackets the exact spring interval, and the destabilising spring is its end, to
    the accuracy of the crossing: the critical member has a pole on the axis, where H11(jω) is
    accurate only to its condition number (response_condition, ~1e9 here) times eps — the
    tolerance the crossing's polish is accepted with (a bisection on computed poles is off by
    ~1e-4 relative at this double root, on some machines in the wrong direction)."""
    P, nm, nc = acc_benchmark()
    for K, robust in [(_acc_controller(10.0, 1.0, "h2"), True), (_acc_controller(0.1, 0.1, "hinf"), False)]:
        CL = lft_lower(P, K, nm, nc)
        r = robstab(CL)
        assert r.certificate.passed, str(r.certificate)
        k_lo, k_hi = _stable_k_interval(CL)
        exact = min((1.25 - k_lo) / 0.75, (k_hi - 1.25) / 0.75)
        H, bs, _ = CL.lft()
        A, B, C, D = (np.asarray(X) for X in (H.A, H.B, H.C, H.D))
        H11 = control.ss(A, B[:, :1], C[:1], D[:1, :1])
        kappa = response_condition(H11, [r.critical_frequency])[0]
        tol = float(rounding_tolerance(exact, kappa, A.shape[0], safety=100.0))
        assert r.lower <= exact + tol and exact <= r.upper + tol
        assert r.upper <= r.lower * 1.002 and r.robustly_stable is robust
        # the destabilising spring is the end of the stable interval (k = 1.25 ∓ 0.75 t)
        k_end = k_lo if 1.25 - k_lo < k_hi - 1.25 else k_hi
        assert abs(r.destabilizing["k"] - k_end) <= 0.75 * tol


def test_robstab_without_feedback_through_the_uncertainty_is_unbounded():
    """An open-loop multiplicative uncertainty on a stable plant never destabilises: μ ≡ 0."""
    r = robstab(control.ss(1 / (s + 1)) * (1 + ultidyn("d") * control.ss(2 * s / (s + 5))))
    assert r.certificate.passed and r.lower == r.upper == np.inf and r.robustly_stable is True


def test_robstab_nominal_instability_and_hidden_modes():
    k = ureal("k", 1.0, range=(0.5, 1.5))
    r = robstab(feedback(control.ss(1 / (s - 2)), k))             # 1/(s − 2 + k): unstable for all k
    assert r.lower == r.upper == 0 and r.robustly_stable is False and not r.certificate.passed
    hidden = feedback(k * control.ss(1 / (s - 1)) * control.ss((s - 1) / (s + 3)), 1)
    assert hidden.hidden_modes
    assert robstab(hidden).robustly_stable is False
    with pytest.raises(TypeError, match="UncertainSystem"):
        robstab(control.ss(1 / (s + 1)))


def test_robstab_ucomplex_destabilizing_value_is_complex():
    """A resonance makes the critical value complex: 1 + c G(jω) = 0 needs c = −1/G(jω), closest to
    the nominal 1 near ω ≈ 2.2 where G(jω) ≈ −1 − 0.11j (radius 0.5: margin ≈ 0.22)."""
    c = ucomplex("c", 1.0, 0.5)
    G = control.ss(4 / (s ** 2 + 0.2 * s + 1))
    r = robstab(feedback(G * c, 1))
    assert r.certificate.passed, str(r.certificate)
    v = r.destabilizing["c"]
    assert isinstance(v, complex) and abs(v.imag) > 0.05 and r.destabilized is None
    Gw = freqresp(G, [r.critical_frequency])[0, 0, 0]
    assert abs(1 + v * Gw) < 1e-8
    assert abs(v - 1.0) / 0.5 == pytest.approx(r.upper, rel=1e-9)
    # the exact margin: min over ω of |−1/G(jω) − 1| / 0.5
    w = np.linspace(0.0, 10.0, 400001)
    exact = np.min(np.abs(-1 / freqresp(G, w)[:, 0, 0] - 1)) / 0.5
    assert r.lower <= exact * (1 + 1e-8) and exact <= r.upper * (1 + 1e-8)


# ---------------------------------------------------------------- wcgain and robgain


def test_wcgain_distillation_against_sampling(distillation_loop):
    g = wcgain(distillation_loop)
    assert g.certificate.passed, str(g.certificate)
    assert 44.93 <= g.lower <= g.upper <= g.lower * 1.002             # S&P's worst case on their grid is 44.93
    assert hinfnorm(g.worst_system)[0] == pytest.approx(g.lower, rel=1e-9)
    systems, _ = distillation_loop.sample(10, 5, order=2)
    assert max(hinfnorm(S)[0] for S in systems) <= g.upper


def test_wcgain_and_robgain_acc_against_parameter_sweep():
    P, nm, nc = acc_benchmark()
    CL = lft_lower(P, _acc_controller(10.0, 1.0, "h2"), nm, nc)[:, 0]      # w -> z
    g = wcgain(CL)
    assert g.certificate.passed, str(g.certificate)
    sweep = max(hinfnorm(CL.usubs(k=k))[0] for k in np.linspace(0.5, 2.0, 61))
    assert sweep <= g.upper and g.lower >= sweep * (1 - 1e-6)           # attained, ≥ every sample
    assert g.upper <= g.lower * 1.02
    assert hinfnorm(g.worst_system)[0] == pytest.approx(g.lower, rel=1e-9)
    assert 0.5 <= g.worst["k"] <= 2.0
    # robgain just below the worst-case gain: a perturbation inside the set reaches it
    below = robgain(CL, 0.98 * g.lower)
    assert below.certificate.passed, str(below.certificate)
    assert below.lower <= below.upper < 1 and below.worst_gain >= 0.98 * g.lower * (1 - 1e-6)


def test_robgain_distillation_consistent_with_wcgain(distillation_loop):
    g = wcgain(distillation_loop)
    r = robgain(distillation_loop, 1.2 * g.upper)
    assert r.certificate.passed and r.lower > 1 and r.lower <= r.upper <= r.lower * 1.002
    r = robgain(distillation_loop, 10.0)
    assert r.upper < 1 and r.worst_gain >= 10.0 * (1 - 1e-6)
    with pytest.raises(ValueError, match="positive"):
        robgain(distillation_loop, -1.0)
    assert robgain(distillation_loop, 0.1).upper == 0.0              # the nominal gain is 0.714
