"""LTI plumbing and norms: each checked against an independent computation."""

import control
import numpy as np
import pytest

from synthesis.lti import (as_ss, bilinear_to_continuous, bilinear_to_discrete, common_dt, four_block,
                           four_block_plant, freqresp, h2norm, hinfnorm, lft_lower, lft_upper, partition,
                           stability_margin, validate_omega)


def _rss(rng, n, p, m, dt=0.0):
    """A random stable system from an explicit generator (python-control's rss uses global state)."""
    A = rng.standard_normal((n, n))
    if dt:
        A = 0.9 * A / max(1.0, np.max(np.abs(np.linalg.eigvals(A))))
    else:
        A = A - (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    return control.ss(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m)), dt)


def _tf_eval(sys, omega):
    """Reference frequency response through python-control's own evaluation."""
    pts = 1j * omega if not sys.dt else np.exp(1j * omega * sys.dt)
    return np.moveaxis(np.atleast_3d(sys(pts)), -1, 0)


@pytest.mark.parametrize("dt", [0.0, 0.05])
def test_freqresp_matches_control(dt):
    sys = _rss(np.random.default_rng(1), 6, 3, 2, dt)
    omega = np.logspace(-2, 1.5, 50)
    G = freqresp(sys, omega)
    assert G.shape == (50, 3, 2)
    # tol: the same rational function evaluated two ways: rounding × the response's condition (1e-9 ≫ ε·cond for these well-damped systems)
    np.testing.assert_allclose(G, _tf_eval(sys, omega), rtol=1e-9, atol=1e-12)


def test_lft_lower_matches_frequency_formula():
    rng = np.random.default_rng(2)
    P, K = _rss(rng, 4, 3, 3), _rss(rng, 2, 1, 1)
    w = np.array([0.3, 2.0, 7.0])
    Pf, Kf = freqresp(P, w), freqresp(K, w)
    T = freqresp(lft_lower(P, K, 1, 1), w)
    P11, P12, P21, P22 = Pf[:, :2, :2], Pf[:, :2, 2:], Pf[:, 2:, :2], Pf[:, 2:, 2:]
    ref = P11 + P12 @ Kf @ np.linalg.inv(np.eye(1) - P22 @ Kf) @ P21
    # tol: the same LFT evaluated two ways: rounding × condition (1e-9)
    np.testing.assert_allclose(T, ref, rtol=1e-9, atol=1e-12)


def test_lft_upper_static_delta():
    H = _rss(np.random.default_rng(3), 3, 3, 3)
    Delta = np.array([[0.4]])
    w = np.array([0.5, 3.0])
    Hf = freqresp(H, w)
    ref = Hf[:, 1:, 1:] + Hf[:, 1:, :1] @ Delta @ np.linalg.inv(np.eye(1) - Hf[:, :1, :1] @ Delta) @ Hf[:, :1, 1:]
    # tol: the same LFT evaluated two ways: rounding × condition (1e-9)
    np.testing.assert_allclose(freqresp(lft_upper(H, Delta), w), ref, rtol=1e-9, atol=1e-12)


def test_four_block_formula():
    P = control.ss(control.tf([1.0], [1, 2, 1]))
    C = control.ss(control.tf([2.0, 1], [1, 0.0]))
    s = 1j * 0.7
    p, c = 1 / (s * s + 2 * s + 1), (2 * s + 1) / s
    S = 1 / (1 + c * p)
    # tol: a closed form against the interconnection at one frequency: rounding of 2×2 products (1e-12 ≈ 5000 ε)
    np.testing.assert_allclose(freqresp(four_block(P, C), [0.7])[0], [[p * S * c, p * S], [S * c, S]], rtol=1e-12)


def test_bilinear_roundtrip_preserves_hinf_norm():
    sd = _rss(np.random.default_rng(4), 5, 2, 2, 0.01)
    sc = bilinear_to_continuous(sd)
    w = np.logspace(-1, 2.4, 9)
    # tol: the bilinear map is exact with frequency prewarping: rounding × condition (1e-9)
    np.testing.assert_allclose(freqresp(sd, w), freqresp(sc, (2 / 0.01) * np.tan(w * 0.01 / 2)), rtol=1e-9, atol=1e-12)
    # tol: the bilinear map and its inverse: rounding × condition (1e-9)
    np.testing.assert_allclose(freqresp(bilinear_to_discrete(sc, 0.01), w), freqresp(sd, w), rtol=1e-9, atol=1e-12)
    # tol: the bilinear map preserves the H∞ norm exactly; AB13DD's accuracy (1e-10) on each side, ×50
    assert hinfnorm(sc)[0] == pytest.approx(hinfnorm(sd)[0], rel=1e-8)


def test_norms_analytic():
    zeta = 0.1
    G = control.ss(control.tf([1.0], [1, 2 * zeta, 1]))
    # peak of a second-order resonance: 1/(2ζ√(1−ζ²)) at ω = √(1−2ζ²)
    g, w = hinfnorm(G)
    # tol: the analytic peak against AB13DD (hinfnorm tol 1e-10) ×10
    assert g == pytest.approx(1 / (2 * zeta * np.sqrt(1 - zeta**2)), rel=1e-9)
    # tol: a maximum's location is determined to √(δ/c) for a norm accurate to δ = 1e-10 (AB13DD) and curvature c ≈ 1/ζ² = 100 of |G| at the peak: 1e-6
    assert w == pytest.approx(np.sqrt(1 - 2 * zeta**2), rel=1e-6)
    # H2 of 1/(s²+2ζs+1): √(1/(4ζ))
    # tol: the closed-form H2 norm against a Lyapunov solve: rounding × cond (~1e2), 1e-10
    assert h2norm(G) == pytest.approx(np.sqrt(1 / (4 * zeta)), rel=1e-10)
    assert hinfnorm(control.ss(control.tf([1.0], [1, -1])))[0] == np.inf
    assert h2norm(control.ss(control.tf([1.0, 0], [1, 1]))) == np.inf  # D != 0 in continuous time


@pytest.mark.parametrize("dt", [0.0, 1e-3])
def test_hinfnorm_narrow_resonance(dt):
    # ζ = 1e-5: the resonance is 2e-5 wide in relative frequency, far narrower than any sweep; the
    # level-set polish must land on the analytic peak 1/(2ζ√(1−ζ²)) (continuous) / the
    # bilinear-image peak (discrete, same norm)
    zeta, wn = 1e-5, 30.0
    G = control.ss(control.tf([wn**2], [1, 2 * zeta * wn, wn**2]) + control.tf([1.0], [1, 1]))
    if dt:
        G = control.c2d(G, dt, "tustin")
    g, w = hinfnorm(G)
    w_fine = np.linspace(w * (1 - 1e-5), w * (1 + 1e-5), 20001)
    fine = np.abs(freqresp(G, w_fine)[:, 0, 0]).max()
    # tol: a sampled peak never exceeds the true one; AB13DD's accuracy (1e-10) ×10
    assert g >= fine * (1 - 1e-9)
    # tol: the 20001-point grid over ±1e-5 relative samples the peak to (grid step / width)² ≈ 1e-8 of it; 1e-7 with AB13DD's 1e-10
    assert g == pytest.approx(fine, rel=1e-7)
    assert g > 0.9 / (2 * zeta)


def test_hinfnorm_global_peak_among_equal_ripples():
    """Five resonances two decades apart whose peaks agree to 1e-3: the norm is the largest of
    them, found by dense sampling around each (the sweep refines its ten largest local maxima and
    the level-set polish settles the digits)."""
    zeta, wns = 0.01, [1.0, 100.0, 1e4, 1e6, 1e8]
    G = control.ss(control.tf([0.0], [1.0]))
    for k, wn in enumerate(wns):
        G = G + control.ss(control.tf([(1 + 1e-4 * k) * wn**2], [1, 2 * zeta * wn, wn**2]))
    g, w = hinfnorm(G)
    fine = max(np.abs(freqresp(G, np.geomspace(wn * 0.99, wn * 1.01, 20001))[:, 0, 0]).max() for wn in wns)
    # tol: a sampled peak never exceeds the true one; AB13DD's accuracy (1e-10) ×10
    assert g >= fine * (1 - 1e-9)
    # tol: the grid samples each ±1 % window at relative steps of 1e-6, i.e. (1e-6 / ζ)² = 1e-8 of
    # the peak; 1e-7 with AB13DD's 1e-10
    assert g == pytest.approx(fine, rel=1e-7)


def test_discrete_h2_includes_feedthrough():
    G = control.ss([[0.5]], [[1.0]], [[1.0]], [[2.0]], 1.0)
    # impulse response 2, 1, 0.5, 0.25, ... -> squared sum 4 + 1/(1 - 0.25)
    # tol: the closed-form sum of a geometric series against a Lyapunov solve: rounding (1e-12 ≈ 5000 ε)
    assert h2norm(G) == pytest.approx(np.sqrt(4 + 4 / 3), rel=1e-12)


def test_bad_input_messages():
    rng = np.random.default_rng(5)
    P = _rss(rng, 3, 3, 3)
    with pytest.raises(ValueError, match="nmeas=3 leaves no performance output"):
        partition(P, 3, 1)
    with pytest.raises(ValueError, match="controller K is 1x2"):
        lft_lower(P, _rss(rng, 1, 1, 2), 1, 1)
    with pytest.raises(ValueError, match="cannot mix"):
        common_dt(_rss(rng, 2, 1, 1), _rss(rng, 2, 1, 1, 0.1))
    bad = control.ss([[np.nan]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(ValueError, match="NaN"):
        as_ss(bad, "plant P")
    with pytest.raises(TypeError):
        as_ss("not a system")
    with pytest.raises(ValueError, match="unspecified sample time"):
        as_ss(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], True))
    # tol: the closed form 2.0 (one real pole): pytest.approx default rel 1e-6 ≫ rounding
    assert stability_margin(control.ss([[-2.0]], [[1.0]], [[1.0]], [[0.0]])) == pytest.approx(2.0)


@pytest.mark.parametrize("dt", [0.0, 0.01])
def test_hinfnorm_agrees_with_ab13dd(dt):
    # on ordinary systems the sweep and level-set polish must not move AB13DD's value
    import slycot

    from synthesis.lti import ss_data

    rng = np.random.default_rng(7)
    for _ in range(5):
        G = _rss(rng, 6, 2, 3, dt)
        A, B, C, D = ss_data(G)
        ref, _ = slycot.ab13dd("D" if dt else "C", "I", "N", "D", 6, 3, 2, A, np.eye(6), B, C, D, 1e-12)
        # tol: hinfnorm against AB13DD called directly with tol 1e-12: hinfnorm's own tol 1e-10, ×10
        assert hinfnorm(G)[0] == pytest.approx(float(ref), rel=1e-9)


def test_four_block_plant_rejects_channels_beyond_the_plant():
    P = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [2.0]], np.zeros((2, 2)))
    assert four_block_plant(P, 1, 1).ninputs == 1 + 1 + 1 + 1
    with pytest.raises(ValueError, match="leave no plant channel"):
        four_block_plant(P, 2, 1)


@pytest.mark.parametrize("omega, dt, match", [
    ([1j, 2.0], 0.0, "complex"),
    (["a", "b"], 0.0, "non-numeric"),
    ([2.0, 1.0], 0.0, "strictly increasing"),
    ([-1.0, 1.0], 0.0, "negative"),
    ([0.0, np.nan], 0.0, "NaN or infinite"),
    ([1.0, 100.0], 0.1, "Nyquist"),
])
def test_validate_omega_names_the_problem(omega, dt, match):
    with pytest.raises(ValueError, match=match):
        validate_omega(omega, dt, "grid")


def test_validate_omega_returns_float_grid():
    out = validate_omega([0, 1, 2])
    assert out.dtype == float and out.tolist() == [0.0, 1.0, 2.0]
