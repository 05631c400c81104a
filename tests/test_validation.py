"""Validation-based bounds γ(ω) (Oomen eq. (29)) on simulated data from a known true system."""

import control
import numpy as np
import pytest

from identification.frd import FRD
from synthesis.lti import four_block, freqresp
from uncertainty.sets import additive_set, dual_youla_set, rcr_set
from uncertainty.validation import validation_bound

OM_ID = np.logspace(-1, 1.5, 20)
OM_VAL = np.sqrt(OM_ID[:-1] * OM_ID[1:])          # interleaved validation grid


def _siso():
    P = control.ss(control.tf([1.0], [1.0, -1.0]))
    C = control.ss(control.tf([4.0, 2.0], [0.1, 1.0]))
    return P, C


def _mimo():
    P = control.ss([[-1.0, 0.5], [0.0, 0.3]], [[1.0, 0.0], [0.2, 1.0]], [[1.0, 0.0], [0.4, 1.0]], np.zeros((2, 2)))
    C = control.ss([[-5.0]], [[1.0, 0.5]], [[2.0], [1.0]], np.diag([3.0, 4.0]))
    return P, C


def _siso_true_member():
    """The SISO loop, its dual-Youla set and a "true" plant: the member of a known stable Δ."""
    P, C = _siso()
    ms = dual_youla_set(P, C)
    Dtrue = control.ss(control.tf([0.3, 0.6], [1.0, 5.0]))
    return P, C, ms, Dtrue, ms.member(Dtrue)


def test_noise_free_siso_equals_true_perturbation_and_contains():
    P, C, ms, Dtrue, Po = _siso_true_member()
    data = {"id": FRD(OM_ID, freqresp(four_block(Po, C), OM_ID)),
            "val": FRD(OM_VAL, freqresp(four_block(Po, C), OM_VAL)),
            "open": FRD(OM_ID, freqresp(Po, OM_ID))}
    vb = validation_bound(ms, data)
    assert vb.certificate.passed, str(vb.certificate)
    for s in vb.sets:
        np.testing.assert_allclose(s.gamma, np.abs(freqresp(Dtrue, s.omega)[:, 0, 0]), rtol=1e-8)
        np.testing.assert_allclose(s.Delta[:, 0, 0], freqresp(Dtrue, s.omega)[:, 0, 0], rtol=1e-8)
        assert s.residual.max() < 1e-8
    assert vb.omega.size == OM_ID.size + OM_VAL.size
    assert vb.static == pytest.approx(max(s.gamma.max() for s in vb.sets))
    assert vb.worst_omega == pytest.approx(OM_ID[-1]) or vb.worst_omega == pytest.approx(OM_VAL[-1])
    # the set with the validation bound contains the true system, on the data grids
    assert ms.with_bound(vb.static).contains(Po, vb.omega)
    assert not ms.with_bound(0.9 * vb.static).contains(Po, vb.omega)


def test_noise_free_mimo_rcr_bound_is_the_weighted_closed_loop_error():
    """For P_RCR, σ̄(Δ) = σ̄(W (T_o − T̂) V) (inner/co-inner factors, basis of eq. (28)); ≥ σ̄(Δ_true)."""
    P, C = _mimo()
    W, V = (np.diag([2.0, 1.0]), np.diag([0.5, 0.3])), (np.eye(2), np.diag([1.0, 2.0]))
    ms = rcr_set(P, C, W=W, V=V)
    Dtrue = control.ss([[-2.0]], [[0.2, -0.1]], [[1.0], [0.5]], 0.05 * np.ones((2, 2)))
    Po = ms.member(Dtrue)
    To = freqresp(four_block(Po, C), OM_ID)
    vb = validation_bound(ms, [FRD(OM_ID, To)])
    s_true = np.linalg.svd(freqresp(Dtrue, OM_ID), compute_uv=False)[:, 0]
    assert np.all(vb.gamma >= s_true * (1 - 1e-7))
    np.testing.assert_allclose(vb.gamma, s_true, rtol=1e-7)
    Wf = np.zeros((OM_ID.size, 4, 4))
    Wf[:, :2, :2], Wf[:, 2:, 2:] = W
    Vf = np.zeros((OM_ID.size, 4, 4))
    Vf[:, :2, :2], Vf[:, 2:, 2:] = V
    Tn = freqresp(four_block(P, C), OM_ID)
    np.testing.assert_allclose(vb.gamma, np.linalg.svd(Wf @ (To - Tn) @ Vf, compute_uv=False)[:, 0], rtol=1e-7)
    assert vb.worst_set == "data 0"


def _noisy(To, Cf, sigma, periods, rng):
    """Per-period closed-loop estimates T_p = T_o + E_p [C, I] (the structure frf_closed_loop has)."""
    nf, n, _ = To.shape
    nu = Cf.shape[1]
    CI = np.concatenate([Cf, np.broadcast_to(np.eye(nu), (nf, nu, nu))], axis=2)
    E = sigma * (rng.standard_normal((periods, nf, n, nu)) + 1j * rng.standard_normal((periods, nf, n, nu))) / np.sqrt(2)
    Tp = To[None] + E @ CI[None]
    mean = Tp.mean(0)
    var = np.sum(np.abs(Tp - mean) ** 2, axis=0) / (periods - 1) / periods
    return mean, var


def test_noisy_containment_at_stated_confidence_over_100_seeds():
    P, C, ms, Dtrue, Po = _siso_true_member()
    om = OM_ID[::2]
    To = freqresp(four_block(Po, C), om)
    Cf = freqresp(C, om)
    s_true = np.abs(freqresp(Dtrue, om)[:, 0, 0])
    conf, periods = 0.95, 4
    miss_raw = miss_infl = 0
    for seed in range(100):
        mean, var = _noisy(To, Cf, 0.02, periods, np.random.default_rng(seed))
        vb = validation_bound(ms, FRD(om, mean, variance=var), confidence=conf, n_periods=periods)
        s = vb.sets[0]
        miss_infl += bool(np.any(s.gamma < s_true))
        miss_raw += bool(np.any(s.gamma_data < s_true))
    # at 95 % joint confidence at most 5 misses are expected; the Bonferroni bound is conservative
    assert miss_infl <= 5
    # without inflation the data bound misses the true perturbation often: the inflation matters
    assert miss_raw >= 50


def test_bad_input():
    P, C = _siso()
    ms = dual_youla_set(P, C)
    To = freqresp(four_block(P, C), OM_ID)
    with pytest.raises(ValueError, match="expected closed-loop 2x2 or open-loop 1x1"):
        validation_bound(ms, FRD(OM_ID, np.zeros((OM_ID.size, 3, 3))))
    with pytest.raises(ValueError, match="sample time"):
        validation_bound(ms, FRD(OM_ID / 100, To, dt=0.01))
    with pytest.raises(ValueError, match="NaN"):
        FRD(OM_ID, np.full_like(To, np.nan))
    with pytest.raises(ValueError, match="no variance"):
        validation_bound(ms, FRD(OM_ID, To), confidence=0.9)
    with pytest.raises(ValueError, match="confidence"):
        validation_bound(ms, FRD(OM_ID, To), confidence=1.5)
    with pytest.raises(ValueError, match="dual-Youla"):
        validation_bound(additive_set(P, 1.0), FRD(OM_ID, To))
    with pytest.raises(TypeError):
        validation_bound(ms, To)
    # a model with an integrator cannot be evaluated at ω = 0
    Pi = control.ss(control.tf([1.0], [1.0, 0.0]))
    Ci = np.array([[1.0]])
    msi = dual_youla_set(Pi, Ci)
    om0 = np.r_[0.0, OM_ID]
    with pytest.raises(ValueError, match=r"ω = 0 rad/s"):
        validation_bound(msi, FRD(om0, np.ones((om0.size, 1, 1))))


def test_discrete_time_and_closed_loop_frf_input():
    """Discrete-time set (z = e^{jωdt}) and a ClosedLoopFRF container give the same γ as the FRD."""
    from identification.frf import ClosedLoopFRF
    dt = 0.05
    P, C = _siso()
    Pd, Cd = control.c2d(P, dt, "zoh"), control.c2d(C, dt, "tustin")
    ms = dual_youla_set(Pd, Cd)
    Dtrue = control.c2d(control.ss(control.tf([0.3, 0.6], [1.0, 5.0])), dt, "tustin")
    Po = ms.member(Dtrue)
    om = np.linspace(0.1, 0.9 * np.pi / dt, 15)
    To = freqresp(four_block(Po, Cd), om)
    var = np.full(To.shape, 1e-6)
    frd = FRD(om, To, dt, var)
    vb = validation_bound(ms, frd)
    np.testing.assert_allclose(vb.gamma, np.abs(freqresp(Dtrue, om)[:, 0, 0]), rtol=1e-8)
    cl = ClosedLoopFRF(T=frd, P=FRD(om, freqresp(Po, om), dt), lines=np.arange(om.size), n_periods=5)
    a = validation_bound(ms, cl, confidence=0.9)
    b = validation_bound(ms, frd, confidence=0.9, n_periods=5)
    np.testing.assert_allclose(a.gamma, b.gamma, rtol=1e-12)
    assert np.all(a.gamma > vb.gamma)
    with pytest.raises(ValueError, match="sample time"):
        validation_bound(ms, FRD(om, To, 0.0))
