"""The H∞ LMI path on the plants where bounds, not solvers, decide: a feedthrough no controller
changes, poles on the imaginary axis, an H2 problem without a finite norm, and the Riccati path's
controller at a requested level."""

import control
import numpy as np
import pytest

from synthesis import AssumptionError, h2syn, hinfsyn, poles
from synthesis.reference import mixed_sensitivity_sp


def _feedthrough_plant():
    """z = x1 + 0.8 w, y = x2, with u driving x2 only and w reaching no state: every controller
    leaves the feedthrough 0.8 at ω → ∞ and u = 0 attains it, so γ_opt = 0.8 (D12 = 0: singular)."""
    A = np.array([[-1.0, 1.0], [0.0, -2.0]])
    B = np.array([[0.0, 0.0], [0.0, 1.0]])
    C = np.array([[1.0, 0.0], [0.0, 1.0]])
    D = np.array([[0.8, 0.0], [0.0, 0.0]])
    return control.ss(A, B, C, D), 1, 1


def test_feedthrough_bound_proves_the_optimum():
    P, ny, nu = _feedthrough_plant()
    r = hinfsyn(P, ny, nu, method="lmi")
    assert r.status == "optimal"
    # tol: the bound is σ̄(D11) less its rounding allowance (1e3 ε ‖D‖), the achieved norm AB13DD's
    assert r.gamma_lower == pytest.approx(0.8, rel=1e-12)
    # tol: the controller search's first back-off level is 1e-6 above the LMI optimum; AB13DD re-evaluates it
    assert r.gamma == pytest.approx(0.8, rel=1e-6)
    assert r.lower_bound.method == "parrott" and "ω → ∞" in r.lower_bound.detail
    assert len(r.info["solves"]) <= 6


def test_double_integrator_with_exact_measurement_gets_an_answer():
    """Poles at s = 0 and a singular D21 (y = x, no noise): an ordinary plant for the LMI path."""
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B1, B2 = np.array([[0.0], [1.0]]), np.array([[0.0], [1.0]])
    C1, D12 = np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    P = control.ss(A, np.hstack([B1, B2]), np.vstack([C1, np.eye(2)]),
                   np.block([[np.zeros((2, 1)), D12], [np.zeros((2, 2))]]))
    r = hinfsyn(P, 2, 1, method="lmi")
    assert r.certificate.passed and np.isfinite(r.gamma)
    assert r.gamma_lower <= r.gamma


def test_h2_lmi_says_when_no_finite_norm_exists():
    """D11 ≠ 0 with D12 = 0: no controller cancels the feedthrough, the continuous H2 norm is ∞."""
    P = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.5, 0.0], [1.0, 0.0]])
    with pytest.raises(AssumptionError, match="no finite H2 norm"):
        h2syn(P, 1, 1, method="lmi")


def test_riccati_at_a_requested_level_returns_its_central_controller():
    """γ = 1.5 on the S&P problem (optimum 1.3659): the central controller at that level, not a
    near-optimal one with a pole escaping to infinity."""
    P, ny, nu = mixed_sensitivity_sp()
    r = hinfsyn(P, ny, nu, method="riccati", gamma=1.5)
    assert r.success and r.gamma <= 1.5
    # the near-optimal central controllers of this plant carry a pole beyond 1e6 rad/s; at γ = 1.5
    # every controller pole stays within a decade of the weight's and plant's (≤ 20 rad/s) spread
    # tol: a bandwidth bound, not rounding: the near-optimal central controllers of this plant have a pole beyond 1e6 rad/s
    assert np.max(np.abs(poles(r.K))) < 1e3


def test_every_solve_and_split_says_why():
    P, ny, nu = mixed_sensitivity_sp()
    r = hinfsyn(P, ny, nu, method="lmi")
    assert [s["reason"] for s in r.info["splits"]][0] == "first split"
    assert all(rec.purpose for rec in r.info["solves"])
    # tol: the seconds inside the solvers are part of the synthesis's own time
    assert 0 < r.info["solver_seconds"] <= r.seconds


def _weighted_sensitivity(dt: float = 0.0):
    """z = W e, y = e = w − P u.  Continuous: P = (1 − s)/(s + 1)², W = 1/(s + 0.1); discrete
    (dt = 1): P = (z − 2)/(z (z − 0.5)), W = 0.1/(z − 0.9).  The unstable zero ζ (s = 1, z = 2)
    fixes S(ζ) = 1, so ‖W S‖∞ ≥ |W(ζ)| for every stabilising controller, and |W(ζ)| is the
    optimum (the one-point Nevanlinna–Pick problem: a constant interpolant)."""
    if dt:
        E = control.ss(control.tf([[[1], [-1, 2]]], [[[1], [1, -0.5, 0]]], dt))
        W = control.tf([[[0.1]], [[1]]], [[[1, -0.9]], [[1]]], dt)
        return control.ss(W) * E, 0.1 / 1.1
    E = control.ss(control.tf([[[1], [1, -1]]], [[[1], [1, 2, 1]]]))
    W = control.tf([[[1]], [[1]]], [[[1, 0.1]], [[1]]])
    return control.ss(W) * E, 1 / 1.1


def test_unstable_zero_gives_the_interpolation_bound():
    P, wz = _weighted_sensitivity()
    r = hinfsyn(P, 1, 1, method="lmi")
    assert r.lower_bound.method == "parrott" and "transmission zero" in r.lower_bound.detail
    # tol: the bound is |W(ζ)| less its rounding allowance (1e3 ε times the data's norms)
    assert r.gamma_lower == pytest.approx(wz, rel=1e-9)
    # the controller's norm is AB13DD's evaluation: no stabilising controller beats the bound
    assert r.certificate.passed and r.gamma >= r.gamma_lower


def test_discrete_unstable_zero_bound_is_below_the_riccati_optimum():
    """Discrete, the strictly proper P also fixes S(∞) = 1 (the point z = ∞ is in the unstable
    region), so the optimum 0.2395 of the Riccati bracket lies above |W(2)| = 0.1/1.1."""
    from synthesis import partition
    from synthesis.hinf.pointwise_bound import unstable_region_bound

    P, wz = _weighted_sensitivity(dt=1.0)
    value, z, kind = unstable_region_bound(partition(P, 1, 1))
    # tol: |W(2)| less the bound's rounding allowance; the zero itself to rounding (it is simple)
    assert kind == "zero" and value == pytest.approx(wz, rel=1e-9) and z == pytest.approx(2.0, rel=1e-9)
    r = hinfsyn(P, 1, 1, method="riccati")
    assert r.gamma_lower >= value and r.gamma >= r.gamma_lower


def test_unstable_region_bound_exceeds_the_axis_bound_and_holds():
    """COMPleib AC5 (D21 = 0, four unstable poles near s = 1): Parrott's bound at a point of the
    right half-plane beside the poles is ~20× its supremum on the axis, and stays below the norm
    AB13DD evaluates for the LMI's controller."""
    from cases.compleib.plants import load_plant
    from synthesis import partition
    from synthesis.hinf.pointwise_bound import pointwise_parrott_bound, unstable_region_bound

    P, ny, nu = load_plant("AC5")
    g = partition(P, ny, nu)
    value, point, kind = unstable_region_bound(g)
    assert kind == "region" and point.real > 0
    assert value > 10 * pointwise_parrott_bound(g)[0]
    r = hinfsyn(P, ny, nu, method="lmi")
    # tol: the same bound evaluated again inside hinfsyn, on the normalised plant (rounding ≪ 1e-9)
    assert r.certificate.passed and r.gamma_lower >= value * (1 - 1e-9) and r.gamma >= r.gamma_lower


@pytest.mark.numerics
def test_pointwise_bound_is_parrotts_value_and_bounds_every_constant_controller():
    """At each frequency the bound is max(σ̄(U⊥ᴴ P11), σ̄(P11 V⊥)) with the complements computed
    independently (SciPy's null_space), and no constant Q does better: σ̄(P11 + P12 Q P21) stays
    above it for 300 random complex Q over six decades (Parrott 1978).  P12 (3×1) and P21 (1×3)
    leave two-dimensional complements; with P21 = 0 the bound is σ̄(P11)."""
    import scipy.linalg as sla

    from synthesis import partition
    from synthesis.hinf.pointwise_bound import pointwise_parrott
    from tolerances import rounding

    rng = np.random.default_rng(7)
    n, nw, nu, nz, ny = 4, 3, 1, 3, 1
    A = -np.diag([0.5, 1.0, 2.0, 4.0]) + 0.3 * rng.standard_normal((n, n))
    D = np.block([[rng.standard_normal((nz, nw)), np.zeros((nz, nu))],
                  [rng.standard_normal((ny, nw)), np.zeros((ny, nu))]])
    g = partition(control.ss(A, rng.standard_normal((n, nw + nu)), rng.standard_normal((nz + ny, n)), D), ny, nu)
    g0 = g.replace(C2=np.zeros_like(g.C2), D21=np.zeros_like(g.D21))
    omega = np.array([0.0, 0.4, 1.3, 7.0])
    for plant in (g, g0):
        for w, value in zip(omega, pointwise_parrott(plant, omega)):
            G = np.array(plant.ss()(1j * w))
            P11, P12, P21 = G[:nz, :nw], G[:nz, nw:], G[nz:, :nw]
            Uc, Vc = sla.null_space(P12.conj().T), sla.null_space(P21)
            a = np.linalg.norm(Uc.conj().T @ P11, 2) if Uc.size else 0.0
            b = np.linalg.norm(P11 @ Vc, 2) if Vc.size else 0.0
            allowance = 1e3 * np.finfo(float).eps * np.linalg.norm(G, 2)
            # tol: the bound subtracts its rounding allowance 1e3 ε ‖G‖; the two evaluations of the
            # same projections differ by rounding of a few products of ‖G‖-sized matrices
            assert value == pytest.approx(max(a, b) - allowance, abs=rounding(np.linalg.norm(G, 2), 1.0, nz + nw))
            Q = (rng.standard_normal((300, nu, ny)) + 1j * rng.standard_normal((300, nu, ny))) \
                * np.logspace(-3, 3, 300)[:, None, None]
            closed = np.linalg.norm(P11[None] + P12[None] @ Q @ P21[None], 2, axis=(1, 2))
            # tol: none beyond the bound's allowance 1e3 ε ‖G‖, which exceeds the rounding of σ̄ near
            # the minimum (far from it σ̄ is much larger than the bound)
            assert closed.min() >= value
