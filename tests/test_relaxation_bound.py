"""The full-information and full-control lower bounds of singular plants: each equals its
relaxation's optimum computed independently (the state-feedback LMI), stays below the plant's
optimum (a regularised plant's certified controller, sampled random plants), and is skipped where
its theorem does not apply."""

import control
import cvxpy as cp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cases.compleib.plants import load_plant, regularized_plant
from synthesis import hinfsyn, partition
from synthesis.core.solve import solve_sdp
from synthesis.fullorder.normalize import normalize_plant
from synthesis.hinf import full_information_test, relaxation_bound
from synthesis.hinf.elimination import elimination_lmi
from synthesis.lti import lft_lower
from synthesis.reference import mixed_sensitivity_sp, random_plant

from tolerances import printed, rounding


def _normalised(P, nmeas, ncon):
    return normalize_plant(partition(P, nmeas, ncon), orthonormal=True)


def _full_information_lmi(g) -> float:
    """inf γ subject to LMI1 of the elimination LMIs and R ⪰ 0 (Gahinet & Apkarian 1994 with the
    measurement [x; w]: LMI2 is void and LMI3 reduces to R ⪰ 0), by Clarabel."""
    lmi = elimination_lmi(g)
    R, gam = cp.Variable((g.nx, g.nx), symmetric=True), cp.Variable()
    prob = cp.Problem(cp.Minimize(gam), [lmi.lmi(0, R, gam) >> 0, R >> 0])
    rec = solve_sdp(prob)
    assert rec.status == "optimal", rec
    return float(gam.value)


@pytest.mark.numerics
def test_full_information_bound_is_the_relaxations_lmi_optimum():
    """COMPleib HE2 (D21 = 0): only the full-information side applies."""
    nrm = _normalised(*load_plant("HE2"))
    b = relaxation_bound(nrm.g)
    assert b.relaxation == "full information"
    # tol: the bisection's relative width (1e-7) plus Clarabel's relative gap (1e-9, status optimal), ×10
    assert b.value == pytest.approx(_full_information_lmi(nrm.g), rel=1e-6)


@pytest.mark.numerics
def test_full_control_is_full_information_of_the_transposed_plant():
    """COMPleib AC9 (rank D12 1/4, D21 full): only the full-control side applies."""
    nrm = _normalised(*load_plant("AC9"))
    b = relaxation_bound(nrm.g)
    assert b.relaxation == "full control" and "Y >= 0" in str(b)
    # tol: the bisection's relative width (1e-7) plus Clarabel's relative gap (1e-9, status optimal), ×10
    assert b.value == pytest.approx(_full_information_lmi(nrm.g.transposed()), rel=1e-6)
    assert not full_information_test(nrm.g.transposed(), b.value).passed


def test_regular_plant_full_information_bound_below_the_optimum():
    """S&P mixed sensitivity: measuring the state does not help here, the bound is the optimum 1.3659."""
    P, ny, nu = mixed_sensitivity_sp()
    nrm = _normalised(P, ny, nu)
    b = relaxation_bound(nrm.g)
    r = hinfsyn(P, ny, nu, method="riccati")
    # tol: AB13DD's relative accuracy (hinfnorm tol 1e-10) ×10: nothing beats a proven lower bound
    assert b.value * nrm.gamma_scale <= r.gamma * (1 + 1e-9)
    # tol: printed digits of S&P's 1.3659 (±5e-5)
    assert b.value * nrm.gamma_scale == pytest.approx(1.3659, abs=printed("1.3659"))


@pytest.mark.numerics
def test_singular_plant_bound_below_the_regularised_optimum_and_close_to_the_lmi():
    """HE2 (D21 = 0): the ε-regularised plant's certified controller bounds the optimum above, the
    full-information test below; the LMI synthesis states that bound and its gap (target 1e-3)."""
    P, ny, nu = load_plant("HE2")
    Pe, ny_e, nu_e = regularized_plant(P, ny, nu, 1e-5)
    upper = hinfsyn(Pe, ny_e, nu_e, method="riccati")
    r = hinfsyn(P, ny, nu, method="lmi")
    assert r.certificate.passed and r.lower_bound.method == "full information test"
    # tol: AB13DD's relative accuracy (hinfnorm tol 1e-10) ×10: the regularised loop's norm bounds the plant's optimum
    assert r.gamma_lower <= upper.gamma * (1 + 1e-9)
    # tol: the target gap for singular plants whose optimum is approached (1e-3)
    assert r.gap <= 1e-3


@pytest.mark.parametrize("name, why", [("AC1", "D12 and D21 both rank deficient"),
                                       ("AC2", "D12 full rank but P12 has a zero at ω = 0")])
def test_no_bound_where_no_side_meets_the_theorem(name, why):
    assert relaxation_bound(_normalised(*load_plant(name)).g) is None, why


def test_transposed_plant_gives_the_transposed_closed_loop():
    rng = np.random.default_rng(3)
    P, ny, nu = random_plant(3, rng)
    g = partition(P, ny, nu)
    K = control.ss([[-2.0]], [[1.0]], [[0.5]], [[0.1]])
    d = g.transposed()
    w = np.array([0.0, 0.3, 2.0, 40.0])
    T = np.stack([lft_lower(g.ss(), K, ny, nu)(1j * x) for x in w])
    Td = np.stack([lft_lower(d.ss(), K, nu, ny)(1j * x) for x in w])
    # tol: the same closed loop formed from transposed data: rounding of the LFT and one resolvent per point
    np.testing.assert_allclose(Td, np.swapaxes(T, 1, 2), atol=rounding(np.abs(T).max(), 1e3, 8))
    assert all(np.array_equal(getattr(d.transposed(), f), getattr(g, f))
               for f in ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22"))


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), n=st.integers(2, 4))
def test_property_relaxation_bound_below_every_controller(seed, n):
    """Noise-free measurements (D21 = 0): the full-information bound never exceeds the norm of the
    LMI's certified controller."""
    rng = np.random.default_rng(seed)
    P, ny, nu = random_plant(n, rng)
    D = np.array(P.D)
    D[P.noutputs - ny:, :P.ninputs - nu] = 0.0
    P = control.ss(P.A, P.B, P.C, D)
    nrm = _normalised(P, ny, nu)
    b = relaxation_bound(nrm.g)
    if b is None:
        return
    r = hinfsyn(P, ny, nu, method="lmi")
    assert r.certificate.passed
    # tol: AB13DD's relative accuracy (hinfnorm tol 1e-10) ×10: nothing beats a proven lower bound
    assert b.value * nrm.gamma_scale <= r.gamma * (1 + 1e-9)


def test_full_information_test_names_only_x_or_y():
    g = _normalised(*mixed_sensitivity_sp()).g
    with pytest.raises(ValueError, match="solution must be 'X' or 'Y'"):
        full_information_test(g, 2.0, solution="Z")
