"""Frequency handling for the robustness analyses: the continuous image and the starting grid.

Every analysis runs on a continuous-time system: a discrete one is replaced by its bilinear image
(:func:`synthesis.lti.bilinear_to_continuous`, ``α = 2/dt``), whose response at
``ω_c = (2/dt) tan(ω dt/2)`` equals the discrete response at ``ω``; ``ω_c → ∞`` is the Nyquist
frequency.  Results are reported in the system's own frequency (rad/s).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from synthesis.lti import bilinear_to_continuous, freqresp, poles, validate_omega

__all__ = ["ContinuousImage", "continuous_image", "starting_grid", "around_peaks"]


@dataclass(frozen=True)
class ContinuousImage:
    """A system on the imaginary axis: ``sys`` continuous; ``dt`` of the original (0: itself)."""

    sys: control.StateSpace
    dt: float

    def to_own(self, wc):
        """Continuous-image frequencies → the original's rad/s (``inf`` → Nyquist)."""
        wc = np.asarray(wc, dtype=float)
        if not self.dt:
            return wc
        return 2.0 / self.dt * np.arctan(wc * self.dt / 2.0)

    def to_image(self, w):
        """The original's rad/s → continuous-image frequencies (Nyquist → ``inf``)."""
        w = np.asarray(w, dtype=float)
        if not self.dt:
            return w
        with np.errstate(over="ignore"):
            return np.where(w >= np.pi / self.dt * (1 - 1e-15), np.inf, 2.0 / self.dt * np.tan(w * self.dt / 2.0))

    def response(self, wc) -> np.ndarray:
        return freqresp(self.sys, np.asarray(wc, dtype=float))


def continuous_image(sys) -> ContinuousImage:
    dt = float(sys.dt or 0)
    return ContinuousImage(bilinear_to_continuous(sys) if dt else sys, dt)


def starting_grid(img: ContinuousImage, omega=None, per_decade: int = 8) -> np.ndarray:
    """Continuous-image frequencies to start from: 0, a log grid a decade beyond the poles'
    natural frequencies, the frequencies of the lightly damped poles (damping < 0.5, where the
    response peaks), and a user ``omega`` (own rad/s, validated by
    :func:`synthesis.lti.validate_omega`).  Soundness never rests on this grid: the frequency
    cover refines it wherever the bound could be exceeded between its points."""
    p = poles(img.sys)
    mags = np.abs(p[np.abs(p) > 1e-12])
    lo = float(mags.min()) / 10 if mags.size else 1e-2
    hi = float(mags.max()) * 10 if mags.size else 1e2
    n = int(max(16, per_decade * np.log10(hi / lo)))
    light = p[(np.abs(p) > 1e-12) & (np.abs(p.real) < 0.5 * np.abs(p))]
    pts = [np.zeros(1), np.logspace(np.log10(lo), np.log10(hi), n), np.abs(light), np.abs(light.imag)]
    if omega is not None:
        om = validate_omega(omega, img.dt, "omega", increasing=False)
        pts.append(img.to_image(om))
    out = np.unique(np.concatenate(pts))
    return out[np.isfinite(out)]


def around_peaks(wc: np.ndarray, values: np.ndarray, n_peaks: int = 3, width: int = 12) -> np.ndarray:
    """New frequencies between the neighbours of the ``n_peaks`` largest local maxima of
    ``values`` on the sorted grid ``wc`` (``width`` per peak, geometric spacing), not on ``wc``."""
    v = np.asarray(values, dtype=float)
    if v.size < 2:
        return np.zeros(0)
    inner = np.r_[v[0] >= v[1], (v[1:-1] >= v[:-2]) & (v[1:-1] >= v[2:]), v[-1] >= v[-2]]
    peaks = np.flatnonzero(inner)
    peaks = peaks[np.argsort(v[peaks])[::-1][:n_peaks]]
    new = []
    for k in peaks:
        a, b = wc[max(k - 1, 0)], wc[min(k + 1, wc.size - 1)]
        if a < b:
            new.append(np.geomspace(a, b, width + 2)[1:-1] if a > 0 else np.linspace(a, b, width + 2)[1:-1])
    new = np.unique(np.concatenate(new)) if new else np.zeros(0)
    return new[~np.isin(new, wc)]
