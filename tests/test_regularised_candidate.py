"""The ε-regularised plant and its central controller as the incumbent of a singular plant's LMI
synthesis: the plant's closed loop is a sub-block of the regularised one, the incumbent's certified
norm is its closed loop's and never below a proven lower bound, the LMI answer is never worse than
it, and the answer does not depend on the units the plant is measured in."""

import control
import numpy as np
import pytest

from cases.compleib.plants import load_plant
from synthesis import hinfnorm, hinfsyn, partition
from synthesis.fullorder import regularised_plant
from synthesis.hinf import regularised_incumbent
from synthesis.lti import lft_lower

from tolerances import gap_bound, rounding


@pytest.mark.numerics
def test_regularised_loop_contains_the_plants_loop():
    """COMPleib AC3: with any controller, the plant's closed loop is the (z, w) block of the
    regularised plant's, so its norm is no larger."""
    P, ny, nu = load_plant("AC3")
    g = partition(P, ny, nu)
    Pe = regularised_plant(g, 1e-2).ss()
    K = regularised_incumbent(g, P).controller.K
    T, Te = lft_lower(P, K, ny, nu), lft_lower(Pe, K, ny, nu)
    w = np.array([0.0, 0.1, 1.0, 10.0, 1e3])
    Tw = np.stack([T(1j * x) for x in w])
    Tew = np.stack([Te(1j * x) for x in w])[:, :g.nz, :g.nw]
    Acl = np.asarray(T.A)
    cond = max(np.linalg.cond(1j * x * np.eye(Acl.shape[0]) - Acl) for x in w)
    # tol: the same closed loop formed from the same data with zero blocks appended: rounding of
    # one resolvent solve per point, conditioned by cond(jωI − A_cl)
    np.testing.assert_allclose(Tew, Tw, atol=rounding(np.abs(Tw).max(), cond, Acl.shape[0]))
    # tol: AB13DD's relative accuracy (hinfnorm tol 1e-10) ×10
    assert hinfnorm(T)[0] <= hinfnorm(Te)[0] * (1 + 1e-9)


@pytest.mark.numerics
def test_incumbent_is_certified_above_the_proven_bound_and_kept_when_better():
    """COMPleib AC3 (rank-deficient D21): the incumbent's certified norm is the norm of its closed
    loop, no lower than the proven bound; the LMI synthesis keeps the better of its own
    reconstruction and this incumbent."""
    P, ny, nu = load_plant("AC3")
    inc = regularised_incumbent(partition(P, ny, nu), P)
    assert inc.controller.passed
    achieved = hinfnorm(lft_lower(P, inc.controller.K, ny, nu))[0]
    # tol: AB13DD's relative accuracy (hinfnorm tol 1e-10) ×10: the certificate's norm recomputed
    assert achieved == pytest.approx(inc.controller.achieved, rel=1e-9)
    kept = [t for t in inc.tries if not t.detail]
    assert [t.eps for t in kept] == sorted((t.eps for t in kept), reverse=True)
    assert all(a.achieved > b.achieved for a, b in zip(kept, kept[1:]))   # ε goes down while it helps
    r = hinfsyn(P, ny, nu, method="lmi")
    used = min(t.achieved for t in r.info["regularised"] if not t.detail)   # the synthesis's own incumbent
    assert r.certificate.passed and r.gamma <= used
    # tol: AB13DD's relative accuracy ×10: nothing beats a proven lower bound
    assert inc.controller.achieved >= r.gamma_lower * (1 - 1e-9)
    assert any(a.get("reason") == "incumbent" for a in r.info["controller_attempts"])


def test_incumbent_that_meets_the_target_saves_the_reconstruction():
    """COMPleib AC9 (rank D12 1 of 4): the incumbent is within a tenth of gap_tol of the proven
    bound, so only the elimination LMIs are solved, and the answer is proven optimal."""
    P, ny, nu = load_plant("AC9")
    r = hinfsyn(P, ny, nu, method="lmi")
    assert r.status == "optimal" and r.gap <= r.gap_tol
    assert "regularised" in r.info["controller_attempts"][-1]["point"]
    assert all(rec.purpose.startswith("γ minimisation") for rec in r.info["solves"])


@pytest.mark.numerics
def test_singular_answer_does_not_depend_on_units():
    """AC9 with w and z in units 10³ larger, u and y rescaled and the states scaled over 10^±3:
    the norm scales by 10⁶ exactly, and both answers are proven within their gaps of the optimum."""
    P, ny, nu = load_plant("AC9")
    A, B, C, D = (np.asarray(M, float) for M in (P.A, P.B, P.C, P.D))
    nw, nz = B.shape[1] - nu, C.shape[0] - ny
    T = np.diag(np.logspace(-3, 3, A.shape[0]))
    Su = np.diag(np.r_[np.full(nw, 1e3), np.full(nu, 1e-2)])
    Sy = np.diag(np.r_[np.full(nz, 1e3), np.full(ny, 1e4)])
    Ti = np.diag(1.0 / np.diag(T))
    Ps = control.ss(Ti @ A @ T, Ti @ B @ Su, Sy @ C @ T, Sy @ D @ Su)
    r1 = hinfsyn(P, ny, nu, method="lmi")
    r2 = hinfsyn(Ps, ny, nu, method="lmi")
    assert r1.status == r2.status == "optimal"
    # tol: both certified within their stated gaps of the same optimum
    assert r2.gamma / 1e6 == pytest.approx(r1.gamma, rel=gap_bound(r1, r2))


def test_no_incumbent_where_the_regularised_plant_cannot_be_bracketed():
    """COMPleib AC1 (optimum 0, D12 and D21 rank deficient): the regularised problem is refused by
    the Riccati iteration, which the record says; the LMI synthesis goes on without an incumbent."""
    P, ny, nu = load_plant("AC1")
    inc = regularised_incumbent(partition(P, ny, nu), P)
    assert inc.controller is None and np.isnan(inc.level)
    assert "not bracketed" in inc.tries[-1].detail


@pytest.mark.parametrize("eps", [0.0, -1e-3, np.nan, np.inf, "1e-3"])
def test_regularisation_needs_a_positive_finite_eps(eps):
    P, ny, nu = load_plant("AC3")
    with pytest.raises(ValueError, match="eps must be a positive finite number"):
        regularised_plant(partition(P, ny, nu), eps)
