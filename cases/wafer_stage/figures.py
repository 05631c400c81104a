"""Figures of the wafer-stage case (analogues of Oomen et al. 2014, Figs. 12–19); each returns the file name."""

from __future__ import annotations

import numpy as np

from cases._report import save_figure
from synthesis.lti import freqresp

from .controllers import sensitivity
from .plant import FS

COLORS = {"C_exp": "tab:blue", "C_NP": "tab:green", "C_RP": "tab:red"}


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def fig_frf_model(path, frf, P_hat, P_true_um, env=None, P_other=None, labels=("P̂", "other model")):
    """Fig. 12/14 analogue: |P̂_o| (dots), |P̂| (line), the true |P_o| (grey), optional envelopes of
    ``P̂``'s sets, and optionally a second model (dashed) for comparison; ``labels`` name the two."""
    plt = _plt()
    if env is not None:
        from uncertainty.envelopes import plot_envelopes
        fig = plot_envelopes(env, frf.P, mode="elementwise", labels=["P_sta", "P_dyn"])
        axes = np.array(fig.axes).reshape(2, 2)
    else:
        fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    om = frf.P.omega
    f = om / 2 / np.pi
    dense = 2 * np.pi * np.geomspace(f[0], FS / 2 * 0.999, 1500)
    Pm, Pt = np.abs(freqresp(P_hat, dense)), np.abs(freqresp(P_true_um, dense))
    Po = np.abs(freqresp(P_other, dense)) if P_other is not None else None
    for i in range(2):
        for j in range(2):
            ax = axes[i, j]
            ax.loglog(f, np.abs(frf.P.data[:, i, j]), ".", ms=3, color="k", label="FRF estimate")
            ax.loglog(dense / 2 / np.pi, Pm[:, i, j], "-", color="tab:blue", label=f"P̂, {labels[0]}")
            if Po is not None:
                ax.loglog(dense / 2 / np.pi, Po[:, i, j], "--", color="tab:red", lw=0.9, label=f"P̂, {labels[1]}")
            ax.loglog(dense / 2 / np.pi, Pt[:, i, j], "-", color="0.6", lw=0.8, label="true stage")
            ax.set_title(f"P[{'xy'[i]}{'xy'[j]}]  [µm/N]")
            # envelope minima reach 0 where a member has a zero: keep the axis on the data
            lo = max(np.abs(frf.P.data[:, i, j]).min(), Pt[:, i, j].min()) / 30
            top = max(np.abs(frf.P.data[:, i, j]).max(), Pm[:, i, j].max(), Po[:, i, j].max() if Po is not None else 0)
            ax.set_ylim(lo, 30 * top)
            ax.grid(True, which="both", alpha=0.3)
    axes[1, 0].set_xlabel("frequency [Hz]")
    axes[1, 1].set_xlabel("frequency [Hz]")
    axes[0, 0].legend(fontsize=7)
    save_figure(fig, path)
    return path.name


def fig_gamma(path, vb, ob, dt):
    """Fig. 13 analogue: γ(ω) per validation data set, sup γ and |W_γ|."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for r, mk in zip(vb.sets, "o^sv"):
        ax.semilogx(r.omega / 2 / np.pi, r.gamma, mk, ms=3, label=r.name)
    dense = 2 * np.pi * np.geomspace(vb.omega[0] / 2 / np.pi, FS / 2 * 0.999, 800)
    ax.semilogx(dense / 2 / np.pi, np.abs(freqresp(ob.W, dense)[:, 0, 0]), "-", color="k", label="|W_γ| (P_dyn)")
    ax.axhline(vb.static, color="c", ls="--", label=f"sup γ = {vb.static:.3g} (P_sta)")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("γ(ω) = σ̄(Δ)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    save_figure(fig, path)
    return path.name


def fig_controllers(path, ctrls):
    """Fig. 15 analogue: |C| of each controller, 2×2 (µm input)."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    dense = 2 * np.pi * np.geomspace(1.0, FS / 2 * 0.999, 1000)
    for name, ev in ctrls.items():
        G = np.abs(freqresp(ev.C_um, dense))
        for i in range(2):
            for j in range(2):
                axes[i, j].loglog(dense / 2 / np.pi, np.maximum(G[:, i, j], 1e-12), color=COLORS.get(name), label=name)
    for i in range(2):
        for j in range(2):
            axes[i, j].set_title(f"C[{'xy'[i]}{'xy'[j]}]  [N/µm]")
            axes[i, j].set_ylim(1e-4, None)
            axes[i, j].grid(True, which="both", alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    for ax in axes[1]:
        ax.set_xlabel("frequency [Hz]")
    save_figure(fig, path)
    return path.name


def fig_sensitivities(path, ctrls, P_hat, frf):
    """Fig. 17 analogue: diagonal of S = (I + P C)^{-1} on P̂ (lines) and on the FRF (dots)."""
    plt = _plt()
    names = list(ctrls)
    fig, axes = plt.subplots(len(names), 2, figsize=(10, 2.8 * len(names)), sharex=True, squeeze=False)
    dense = 2 * np.pi * np.geomspace(1.0, FS / 2 * 0.999, 1000)
    Pm = freqresp(P_hat, dense)
    for r, name in enumerate(names):
        C = ctrls[name].C_um
        Sm = sensitivity(Pm, freqresp(C, dense))
        So = sensitivity(frf.P.data, freqresp(C, frf.P.omega))
        for i in range(2):
            ax = axes[r, i]
            ax.semilogx(dense / 2 / np.pi, 20 * np.log10(np.abs(Sm[:, i, i])), color=COLORS.get(name), label=f"{name} on P̂")
            ax.semilogx(frf.P.omega / 2 / np.pi, 20 * np.log10(np.abs(So[:, i, i])), ".", ms=3, color="k",
                        label=f"{name} on FRF")
            ax.set_title(f"{name}: S[{'xy'[i]}{'xy'[i]}] [dB]")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("frequency [Hz]")
    save_figure(fig, path)
    return path.name


def fig_errors(path_t, path_c, sims):
    """Figs. 18–19 analogue: error signals [nm] and cumulative power spectra [nm²]."""
    plt = _plt()
    fig, axes = plt.subplots(len(sims), 2, figsize=(10, 2.6 * len(sims)), sharex=True, squeeze=False)
    for r, (name, s) in enumerate(sims.items()):
        t = np.arange(s.e.shape[0]) * s.dt
        for i in range(2):
            axes[r, i].plot(t, s.e[:, i] * 1e9, lw=0.5, color=COLORS.get(name))
            axes[r, i].set_title(f"{name}: e_{'xy'[i]} [nm], σ = {s.sigma[i] * 1e9:.1f} nm")
            axes[r, i].grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    save_figure(fig, path_t)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for name, s in sims.items():
        for i in range(2):
            axes[i].semilogx(s.freq[1:], s.cps[1:, i] * 1e18, color=COLORS.get(name), label=name)
    for i in range(2):
        axes[i].set_title(f"cumulative power spectrum, {'xy'[i]} [nm²]")
        axes[i].set_xlabel("frequency [Hz]")
        axes[i].grid(True, which="both", alpha=0.3)
        axes[i].legend(fontsize=8)
    save_figure(fig, path_c)
    return path_t.name, path_c.name
