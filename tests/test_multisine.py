"""Multisine design (identification.multisine)."""

import numpy as np
import pytest
import scipy.fft

from identification.multisine import crest_factor, multisine, schroeder_phases


def test_spectrum_only_on_lines_with_given_amplitudes():
    N, dt = 256, 1e-3
    lines = np.array([3, 5, 10, 40])
    amps = np.array([1.0, 0.5, 2.0, 0.25])
    ms = multisine(N, dt, lines=lines, amplitudes=amps, n_periods=3)
    x = ms.signals[0, :, 0]
    assert x.shape == (3 * N,)
    X = scipy.fft.rfft(x[:N]) * 2 / N
    assert np.allclose(np.abs(X[lines]), amps, rtol=1e-12)
    mask = np.ones(X.size, bool)
    mask[lines] = False
    assert np.abs(X[mask]).max() < 1e-12
    assert np.allclose(x[:N], x[N:2 * N]) and np.allclose(x[:N], x[2 * N:])   # periodic
    assert np.allclose(ms.omega, 2 * np.pi * lines / (N * dt))


def test_schroeder_crest_factor_lower_than_zero_phase():
    N = 2048
    ms = multisine(N, 1e-3, lines=np.arange(1, 401))
    zero = multisine(N, 1e-3, lines=np.arange(1, 401), phases=np.zeros(400))
    # Zero phases give the worst case sqrt(2·K) = 28.3; Schroeder phases stay near 1.7-2.
    assert np.isclose(zero.crest_factor, np.sqrt(2 * 400), rtol=1e-9)
    assert ms.crest_factor < 2.5
    assert np.allclose(schroeder_phases(3), [0.0, -2 * np.pi / 3, -2 * np.pi])


def test_random_phases_need_rng_and_are_reproducible():
    a = multisine(128, 0.01, lines=np.arange(1, 30), phases="random", rng=7)
    b = multisine(128, 0.01, lines=np.arange(1, 30), phases="random", rng=np.random.default_rng(7))
    assert np.array_equal(a.signals, b.signals)
    with pytest.raises(ValueError, match="rng"):
        multisine(128, 0.01, lines=np.arange(1, 30), phases="random")


def test_multi_input_sequential_and_orthogonal():
    seq = multisine(64, 0.01, lines=[1, 2, 3], n_inputs=2)
    assert seq.signals.shape == (2, 128, 2)
    assert np.all(seq.signals[0, :, 1] == 0) and np.all(seq.signals[1, :, 0] == 0)
    orth = multisine(64, 0.01, lines=[1, 2, 3], n_inputs=3, excitation="orthogonal")
    assert np.allclose(orth.Q @ orth.Q.T, np.eye(3), atol=1e-12)
    orth4 = multisine(64, 0.01, lines=[1, 2, 3], n_inputs=4, excitation="orthogonal")
    assert np.allclose(np.abs(orth4.Q), 0.5)                       # Hadamard: all inputs excited


def test_frequency_range_linear_and_log():
    lin = multisine(1000, 1e-3, f_range=(10, 100), n_lines=10)
    assert lin.lines[0] == 10 and lin.lines[-1] == 100 and lin.lines.size == 10
    log = multisine(1000, 1e-3, f_range=(1, 400), n_lines=30, spacing="log")
    assert np.all(np.diff(log.lines) > 0) and log.lines[0] == 1 and log.lines[-1] == 400
    assert np.all(np.diff(np.log(log.lines))[5:] < np.diff(np.log(log.lines))[0] + 1e-12)


def test_errors():
    with pytest.raises(ValueError, match="lines must lie"):
        multisine(64, 0.01, lines=[0, 3])
    with pytest.raises(ValueError, match="repeated"):
        multisine(64, 0.01, lines=[3, 3])
    with pytest.raises(ValueError, match="dt"):
        multisine(64, -1.0, lines=[3])
    with pytest.raises(ValueError, match="amplitudes"):
        multisine(64, 0.01, lines=[3, 4], amplitudes=[1.0])
    with pytest.raises(ValueError, match="no DFT line"):
        multisine(64, 0.01, f_range=(0.1, 0.2), n_lines=3)
    with pytest.raises(ValueError, match="excitation"):
        multisine(64, 0.01, lines=[3], excitation="zipper")
    assert crest_factor(np.ones(10)) == 1.0


def test_no_lines_or_fractional_count_is_refused_not_silent():
    # n_lines = 0 used to give all-zero signals
    for n in (0, -3, 2.5, True, "5"):
        with pytest.raises(ValueError, match="n_lines must be an integer >= 1"):
            multisine(1000, 1e-3, f_range=(10, 100), n_lines=n)
    with pytest.raises(ValueError, match="needs n_lines"):
        multisine(1000, 1e-3, omega_range=(10, 100))
    with pytest.raises(ValueError, match="period must be an integer"):
        multisine(64.5, 0.01, lines=[3])
    with pytest.raises(ValueError, match="integer DFT bins"):
        multisine(64, 0.01, lines=[3, 4.5])
    with pytest.raises(ValueError, match="lines: must be real numbers"):
        multisine(64, 0.01, lines=["3", "4"])


def test_range_beyond_nyquist_is_refused_not_clipped():
    # dt = 1 ms: Nyquist 500 Hz = 1000π rad/s
    with pytest.raises(ValueError, match=r"beyond the Nyquist frequency 500 Hz"):
        multisine(1000, 1e-3, f_range=(10, 800), n_lines=10)
    with pytest.raises(ValueError, match=r"beyond the Nyquist frequency 3141.59 rad/s"):
        multisine(1000, 1e-3, omega_range=(10, 4000), n_lines=10)
    # up to Nyquist itself is allowed: the last excitable bin is (period-1)//2
    top = multisine(1000, 1e-3, f_range=(10, 500), n_lines=5)
    assert top.lines[-1] == 499
    with pytest.raises(ValueError, match="need 0 <= low <= high"):
        multisine(1000, 1e-3, f_range=(100, 10), n_lines=5)
    with pytest.raises(ValueError, match="holds only 11 DFT lines"):
        multisine(1000, 1e-3, f_range=(10, 20), n_lines=12)


def test_omega_range_in_rad_per_s_equals_f_range_in_hz():
    f = multisine(1000, 1e-3, f_range=(10, 100), n_lines=10)
    w = multisine(1000, 1e-3, omega_range=(2 * np.pi * 10, 2 * np.pi * 100), n_lines=10)
    assert np.array_equal(f.lines, w.lines) and np.allclose(w.omega, 2 * np.pi * w.lines)  # 1 Hz bins
    assert w.omega[0] >= 2 * np.pi * 10 - 1e-9 and w.omega[-1] <= 2 * np.pi * 100 + 1e-9
    for kw in (dict(lines=[3], f_range=(1, 2)), dict(omega_range=(1, 2), f_range=(1, 2)), dict()):
        with pytest.raises(ValueError, match="exactly one of lines, omega_range"):
            multisine(1000, 1e-3, n_lines=3, **kw)
    with pytest.raises(ValueError, match="n_lines goes with"):
        multisine(1000, 1e-3, lines=[3, 4], n_lines=2)


def test_log_spacing_gives_exactly_the_lines_asked_for():
    # a 30-point log grid over bins 1..400 is finer than the bins at its low end; rounding alone
    # would merge lines there
    ms = multisine(1000, 1e-3, f_range=(1, 400), n_lines=30, spacing="log")
    assert ms.lines.size == 30 and np.unique(ms.lines).size == 30
    assert ms.lines[0] == 1 and ms.lines[-1] == 400 and np.all(np.diff(ms.lines) >= 1)
    every = multisine(1000, 1e-3, f_range=(1, 10), n_lines=10, spacing="log")
    assert np.array_equal(every.lines, np.arange(1, 11))


def test_complex_amplitudes_or_phases_are_refused():
    with pytest.raises(ValueError, match="amplitudes: must be real"):
        multisine(64, 0.01, lines=[3, 4], amplitudes=[1.0, 1j])
    with pytest.raises(ValueError, match="phases: must be real"):
        multisine(64, 0.01, lines=[3, 4], phases=np.array([0.0, 1 + 1j]))
    with pytest.raises(ValueError, match=r"dt \(sample time, s\) must be a finite positive number"):
        multisine(64, "0.01", lines=[3])
