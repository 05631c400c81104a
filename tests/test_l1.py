"""ℓ1-optimal design by LP: the 29/11 reference, bounds, both solvers, MIMO, bad input."""

import control
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from synthesis.l1 import impulse_samples, l1_norm, l1syn
from synthesis.lti import lft_lower
from synthesis.reference import weighted_sensitivity


def _sensitivity_plant(num_p, den_p, num_w, den_w, dt=1.0):
    """Generalized plant z = W (w - P u), y = w - P u (so min ‖z‖ over stable Q is min ‖W(1 - PQ)‖)."""
    return weighted_sensitivity(control.tf(num_p, den_p, dt), control.tf(num_w, den_w, dt))[0]


# P(λ) = λ(1 - 2λ)/(1 - 0.5λ) = (z - 2)/(z (z - 0.5)),  W = 1/(1 - 0.9λ) = z/(z - 0.9)   (λ = z^-1)
REF = dict(num_p=[1.0, -2.0], den_p=[1.0, -0.5, 0.0], num_w=[1.0, 0.0], den_w=[1.0, -0.9])


@pytest.mark.parametrize("solver", ["highs", "clarabel"])
def test_reference_value_29_over_11(solver):
    P = _sensitivity_plant(**REF)
    r = l1syn(P, 1, 1, taps=[1, 2, 4, 8], solver=solver)
    assert r.success, str(r.certificate)
    assert abs(r.objective - 29 / 11) < 1e-6
    assert abs(r.achieved - 29 / 11) < 1e-6
    assert abs(r.lower - 29 / 11) < 1e-9
    assert r.lower <= 29 / 11 + 1e-12 <= r.objective + 1e-6
    objs = [h[1] for h in r.history]
    assert all(b <= a + 1e-7 for a, b in zip(objs, objs[1:]))   # more taps never hurt
    assert objs[0] > 29 / 11 + 0.5                               # one tap is far from optimal
    # certificate: the ℓ1 norm of the actual loop re-evaluated by simulation
    assert abs(l1_norm(lft_lower(P, r.K, 1, 1)) - r.achieved) < 1e-9


def test_one_tap_value_independent_line_search():
    # With Q = q0 (one tap) the optimum is a 1-D convex problem: solve it by a line search on the
    # simulated closed loop ‖W(1 - q0 P)‖1 (no LP), and compare.
    P = _sensitivity_plant(**REF)
    Pp = control.ss(control.tf(REF["num_p"], REF["den_p"], 1.0))
    W = control.ss(control.tf(REF["num_w"], REF["den_w"], 1.0))
    hP, hW = impulse_samples(Pp, 400)[:, 0, 0], impulse_samples(W, 400)[:, 0, 0]
    WP = np.convolve(hW, hP)[:400]
    f = lambda q: np.sum(np.abs(hW - q * WP))
    q = minimize_scalar(f, bounds=(-5, 5), method="bounded", options={"xatol": 1e-12})
    r = l1syn(P, 1, 1, taps=1, solver="highs")
    assert abs(r.objective - q.fun) < 1e-7


def test_complex_nonminimum_phase_zeros_bounds_meet():
    # P(λ) = λ(1 - 1.2λ + 1.44λ²)/(1 - 0.3λ): complex zeros at |λ| = 1/1.2 (|z| = 1.2), W = 1/(1 - 0.8λ).
    P = _sensitivity_plant([1.0, -1.2, 1.44], [1.0, -0.3, 0.0, 0.0], [1.0, 0.0], [1.0, -0.8])
    r = l1syn(P, 1, 1, taps=[2, 4, 8], solver="highs")
    assert r.success, str(r.certificate)
    assert "2 unstable zero(s)" in r.lower_info   # the conjugate pair z = 0.6 ± 1.039j
    assert r.lower <= r.achieved + 1e-9
    assert r.objective - r.lower < 1e-6          # strong duality: the FIR optimum is exact


def test_mimo_decoupled_copies():
    # Two decoupled copies of the reference problem: ℓ1 (max row sum) is still 29/11.
    g = _sensitivity_plant(**REF)
    A, B, C, D = (np.asarray(M) for M in (g.A, g.B, g.C, g.D))
    import scipy.linalg as sla
    n = A.shape[0]
    Ab = sla.block_diag(A, A)
    Bb = np.zeros((2 * n, 4)); Cb = np.zeros((4, 2 * n)); Db = np.zeros((4, 4))
    # inputs [w1, w2, u1, u2], outputs [z1, z2, y1, y2]
    Bb[:n, [0, 2]] = B; Bb[n:, [1, 3]] = B
    Cb[[0, 2], :n] = C; Cb[[1, 3], n:] = C
    Db[np.ix_([0, 2], [0, 2])] = D; Db[np.ix_([1, 3], [1, 3])] = D
    P = control.ss(Ab, Bb, Cb, Db, 1.0)
    r = l1syn(P, 2, 2, taps=4, solver="highs")
    assert r.success and abs(r.objective - 29 / 11) < 1e-6 and abs(r.achieved - 29 / 11) < 1e-6
    assert np.isnan(r.lower)


def test_bad_inputs():
    P = _sensitivity_plant(**REF)
    with pytest.raises(ValueError, match="discrete-time"):
        l1syn(control.ss(control.tf([[[1.0], [1.0]], [[1.0], [1.0]]], [[[1.0, 1.0], [1.0, 2.0]], [[1.0, 3.0], [1.0, 1.0]]])), 1, 1)
    with pytest.raises(ValueError, match="increasing"):
        l1syn(P, 1, 1, taps=[4, 2])
    with pytest.raises(ValueError, match="solver"):
        l1syn(P, 1, 1, taps=2, solver="mosek-lp")
    with pytest.raises(ValueError, match="does not stabilise"):
        Pu = _sensitivity_plant([1.0, -2.0], [1.0, -1.5, 0.0], [1.0, 0.0], [1.0, -0.9])
        l1syn(Pu, 1, 1, taps=2, K0=control.ss([], [], [], [[0.0]], 1.0))


def test_short_horizon_keeps_a_valid_upper_bound():
    # With the truncation right after the taps, the tail of W (0.9^t) is bounded, not dropped:
    # the LP value must still dominate the simulated ℓ1 norm of the loop it returns.
    P = _sensitivity_plant(**REF)
    r = l1syn(P, 1, 1, taps=4, horizon=6, solver="highs")
    assert r.success, str(r.certificate)
    assert r.achieved <= r.objective + 1e-9
    assert r.lower <= r.achieved + 1e-12


@pytest.mark.parametrize("kw, match", [
    (dict(taps=7.5), r"taps must be an integer, got 7\.5"),
    (dict(taps=[2, 3.5]), r"taps must be an integer, got 3\.5"),
    (dict(taps="8"), "taps must be an integer, got '8'"),
    (dict(taps=0), "taps must be an integer ≥ 1"),
    (dict(taps=4, horizon=20.5), r"horizon must be an integer, got 20\.5"),
])
def test_taps_and_horizon_are_never_truncated(kw, match):
    with pytest.raises(ValueError, match=match):
        l1syn(_sensitivity_plant(**REF), 1, 1, **kw)


def test_certificate_tolerance_must_be_positive():
    with pytest.raises(ValueError, match="tol must be a positive finite number, got -1"):
        l1syn(_sensitivity_plant(**REF), 1, 1, taps=2, tol=-1)
