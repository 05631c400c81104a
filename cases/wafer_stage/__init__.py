"""Wafer stage (seed 003): Oomen et al. 2014's identification-for-robust-control pipeline on a simulated stage.

Modules: :mod:`.plant` (the simulated 2×2 stage and its disturbances), :mod:`.controllers`
(``C_exp``), :mod:`.weights` (loop-shaping weights, the four-block criterion), :mod:`.simulate`
(standstill errors), :mod:`.pipeline` (Steps 1–5 with the project's packages), :mod:`.figures`.
"""

from __future__ import annotations

import time

import numpy as np

from cases._report import CaseContext, Section, fmt, md_table

NAME = "wafer-stage"

PAPER_TABLE_I = {   # Oomen et al. 2014, Table I: J(P̂,C), f_BW [Hz], J_WC(P_sta,C), J_WC(P_dyn,C)
    "C_exp": (18.17, 40.4, 18.60, 18.21),
    "C_NP": (2.21, 83.9, float("inf"), float("inf")),
    "C_RP": (3.31, 69.1, None, 3.32),
}
PAPER_GAMMA = 0.43
PAPER_TABLE_II = {  # Table II: σx, σy, px, py [nm]
    "C_exp": (25.3, 13.5, 129.4, 60.4),
    "C_RP": (12.7, 6.4, 54.1, 27.4),
}


def _holds(b: bool) -> str:
    return "**holds**" if b else "**does not hold**"


def run(ctx: CaseContext) -> Section:
    from .figures import fig_controllers, fig_errors, fig_frf_model, fig_gamma, fig_sensitivities
    from .pipeline import U, controller_in_metres, full_settings, quick_settings, run_pipeline
    from .plant import DT, wafer_stage
    from .simulate import standstill

    s = full_settings() if ctx.full else quick_settings()
    res = run_pipeline(s, ctx.seed, ctx.log)
    P_true = wafer_stage()
    md = [
        "Seed 003 (Oomen et al., IEEE TCST 2014) Steps 1–5 on a **simulated** 2×2 stage (rigid body "
        "16/13 kg, oblique resonances at 208/214 Hz, three more above 400 Hz, ZOH + one-sample delay, "
        "2.5 kHz; 1/f²-like force disturbances, larger in x, 0.3 nm interferometer noise).  The true "
        "system only generates data and tests the final controllers.  Design units: µm and N.",
        "",
    ]
    figures = []
    ev = res.controllers
    if res.failure:
        md += [f"**Stopped early** — {res.failure}.  Steps reached: {', '.join(res.reached) or 'none'}.", ""]
    if res.ident is not None:
        idr = res.ident
        md += [f"Nominal model P̂: McMillan degree {idr.model.nstates} (order {idr.order}), criterion (17) on "
               f"the data {idr.criterion:.4g}; identification certificate "
               f"{'passed' if idr.certificate.passed else 'failed: ' + '; '.join(c.name + f' ({c.value:.3g} > {c.bound:.3g})' for c in idr.certificate.failures())}.",
               ""]
    if res.validation is not None:
        vb = res.validation
        md += [f"Validation: γ = sup γ(ω) = {vb.static:.4g} (paper {PAPER_GAMMA}), attained on "
               f"'{vb.worst_set}' at {vb.worst_omega / 2 / np.pi:.1f} Hz; W_γ of order {res.overbound.order} "
               f"(‖W_γ‖∞ = {res.overbound.peak:.7g}, capped at sup γ; |W_γ|/γ over the data: mean "
               f"{res.overbound.mean_ratio:.3g}, max {res.overbound.max_ratio:.3g} — issue 6's target max ratio ≤ 1.5 at order ≤ 4 "
               f"{'is met' if res.overbound.max_ratio <= 1.5 else 'is not met'}); every validation data set lies in "
               f"P_sta (and P_dyn) by construction of γ and |W_γ| ≥ γ "
               f"({'certified' if res.overbound.certificate.passed else 'overbound certificate FAILED'}).", ""]
    # ---- Table I
    if ev:
        rows = []
        for name in ("C_exp", "C_NP", "C_RP"):
            if name not in ev:
                continue
            e = ev[name]
            p = PAPER_TABLE_I[name]
            rows.append([name, e.minimised, e.J_nom, np.nanmin(e.f_bw), e.J_sta, e.J_dyn,
                         f"{fmt(p[0], 4)} / {fmt(p[1], 4)} / {fmt(p[2], 4)} / {fmt(p[3], 4)}"])
        md += ["### Table I analogue (ours; paper's J(P̂,C) / f_BW / J_WC(P_sta) / J_WC(P_dyn) beside)", "",
               md_table(["controller", "minimised", "J(P̂,C)", "f_BW [Hz]", "J_WC(P_sta,C)", "J_WC(P_dyn,C)",
                         "paper"], rows, 4), ""]
        ce = ev["C_exp"]
        if np.isfinite(res.gamma):
            bound = ce.J_nom + res.gamma
            md += [f"γ = {res.gamma:.4g}, J(P̂, C_exp) + γ = {bound:.4g} (paper 18.17 + 0.43 = 18.60).", ""]
            tol = 1e-3 * bound
            c1 = ce.J_nom <= ce.J_dyn + 1e-9
            # P_dyn ⊆ P_sta up to ‖W_γ‖∞ / sup γ (the overbound is capped there, certified by AB13DD)
            wg_ratio = res.overbound.peak / res.gamma
            c2 = ce.J_dyn <= ce.J_sta * max(wg_ratio, 1.0) + 1e-9
            c3 = ce.J_sta <= bound
            c3t = ce.J_sta <= bound + tol
            md += [f"- J(P̂,C_exp) ≤ J_WC(P_dyn,C_exp) ≤ J_WC(P_sta,C_exp) ≤ J(P̂,C_exp)+γ: "
                   f"{fmt(ce.J_nom, 5)} ≤ {fmt(ce.J_dyn, 5)} ≤ {fmt(ce.J_sta, 5)} ≤ {fmt(bound, 5)} — first "
                   f"{_holds(c1)}, second {_holds(c2)}, third {_holds(c3)}"
                   + ("" if c3 or not c3t else " exactly but holds within 0.1 % (the skewed-μ upper bound's "
                      "accuracy on the grid)") +
                   (f"; the second is tested up to ‖W_γ‖∞/sup γ = 1 + {wg_ratio - 1:.1e} (W_γ is fitted under that cap, so "
                    f"P_dyn ⊆ P_sta to that factor; J_WC(P_dyn) − J_WC(P_sta) = {ce.J_dyn - ce.J_sta:.1e})") + "."]
        if "C_NP" in ev:
            e = ev["C_NP"]
            rs_np = np.isfinite(e.J_dyn)
            line = (f"- C_NP not robustly stable for P_dyn while C_RP is: C_NP J_WC(P_dyn) = {fmt(e.J_dyn, 4)} "
                    f"({'robust stability not proven' if not rs_np else 'robustly stable'})")
            if "C_RP" in ev:
                rp = ev["C_RP"]
                ok = (not rs_np) and np.isfinite(rp.J_dyn)
                line += f", C_RP J_WC(P_dyn) = {fmt(rp.J_dyn, 4)} — {_holds(ok)}."
            md += [line]
            if "C_RP" in ev and ev["C_RP"].rs_dyn is not None:
                rd = ev["C_RP"].rs_dyn
                dk = res.dk
                dk_cert = ("passed" if dk.certificate.passed else
                           "failed (" + "; ".join(c.name for c in dk.certificate.failures()) + ")")
                md += [f"- C_RP's robust-stability certificate on P_dyn: max μ upper bound of the "
                       f"robust-stability channel M11 = {float(np.max(rd.rs_upper)):.4g} < 1 on the "
                       f"{rd.omega.size}-point grid (robustly stable: {rd.robustly_stable}); skewed-μ certificate "
                       f"{'passed' if rd.certificate.passed else 'FAILED'}.  Skewed-μ D-K on the reduced "
                       f"plant: certified level α = {dk.alpha:.4g} (‖D S_α F_l D⁻¹‖∞ ≤ 1), check-grid skewed μ "
                       f"{dk.mu:.4g} (lower {dk.mu_lower:.4g}); D-K certificate {dk_cert}."]
            if "C_RP" in ev:
                fb = {k: np.nanmin(ev[k].f_bw) for k in ev}
                ok = fb["C_exp"] < fb["C_RP"] < fb["C_NP"]
                md += [f"- Bandwidths C_exp < C_RP < C_NP: {fb['C_exp']:.1f} < {fb['C_RP']:.1f} < {fb['C_NP']:.1f} Hz "
                       f"— {_holds(ok)} (paper 40.4 < 69.1 < 83.9 Hz)."]
        md += [""]
    # ---- Table II: the true system
    sims = {}
    if ev:
        t0 = time.perf_counter()
        for name, e in ev.items():
            if e.true_stable:
                sims[name] = standstill(P_true, controller_in_metres(e.C_um), s.seconds,
                                        np.random.default_rng([ctx.seed, 2014]), transient=0.4, dt=DT)
        ctx.log(f"standstill simulations: {time.perf_counter() - t0:.1f} s")
        rows = []
        for name, e in ev.items():
            sm = sims.get(name)
            p = PAPER_TABLE_II.get(name)
            rows.append([name, e.true_stable, np.nanmin(e.f_bw_true), f"{e.S_peak_true[0]:.1f} / {e.S_peak_true[1]:.1f}",
                         e.J_true,
                         *(list(np.r_[sm.sigma, sm.peak] * 1e9) if sm else ["—"] * 4),
                         " / ".join(fmt(v, 4) for v in p) if p else "not implemented (paper: destabilises)"])
        md += [f"### Table II analogue: the controllers on the true stage ({fmt(s.seconds, 3)} s standstill, "
               "same disturbance realisation for each)", "",
               md_table(["controller", "stable", "f_BW true [Hz]", "max |S_ii| true [dB] x / y", "J(P_o,C) (grid)",
                         "σx [nm]", "σy [nm]", "px [nm]", "py [nm]", "paper σx/σy/px/py"], rows, 4), ""]
        if "C_NP" in ev:
            e = ev["C_NP"]
            md += [f"- C_NP on the true stage: {'stable' if e.true_stable else 'unstable'} (paper: unstable, "
                   f"|S| peaks ≈ 40 dB on the FRF); here max |S_ii| = {max(e.S_peak_true):.1f} dB.  "
                   + ("The pattern **does not hold** in this simulation: the robust-stability test on P_dyn "
                      "fails, but the true stage happens to be a benign member of the set."
                      if e.true_stable else "The pattern **holds**.")]
        if "C_exp" in sims and "C_RP" in sims:
            a, b = sims["C_exp"].sigma, sims["C_RP"].sigma
            r = a / b
            ok = bool(np.all(r >= 1.8))
            md += [f"- C_RP (about) halves the standstill error of C_exp: σ ratio x {r[0]:.2f}, y {r[1]:.2f} "
                   f"(paper 25.3/12.7 = 1.99, 13.5/6.4 = 2.11) — {_holds(ok)}"
                   + (" (a reduction by at least 1.8 in both axes; a larger factor than the paper's comes from "
                      "the simulated disturbance spectrum, which has almost all its power below 20 Hz where "
                      "the loop-gain increase is largest)" if ok and np.any(r > 2.5) else "")
                   + ("" if ok else f" (C_RP's bandwidth {np.nanmin(ev['C_RP'].f_bw):.0f} Hz is below the paper's "
                      "69 Hz)") + "."]
            md += [f"- x error larger than y (cable slab in x): {_holds(bool(a[0] > a[1] and b[0] > b[1]))}."]
        md += [""]
    # ---- figures
    try:
        if res.exp is not None and res.ident is not None:
            env = None
            if res.P_dyn is not None:
                try:
                    from uncertainty.envelopes import envelopes
                    om_e = 2 * np.pi * np.geomspace(1.0, 1240.0, 80 if not ctx.full else 200)
                    env = [envelopes(res.P_sta, om_e), envelopes(res.P_dyn, om_e)]
                except Exception as ex:      # a figure must not sink the case; say so
                    ctx.log(f"envelopes skipped: {ex}")
                    md += [f"(Model-set envelopes not drawn: {type(ex).__name__}: {ex}.)", ""]
            figures.append(fig_frf_model(ctx.figure_path("wafer_fig12_frf_model.png"), res.exp.frf,
                                         res.ident.model, P_true * U, env))
        if res.validation is not None:
            figures.append(fig_gamma(ctx.figure_path("wafer_fig13_gamma.png"), res.validation, res.overbound, DT))
        if ev:
            figures.append(fig_controllers(ctx.figure_path("wafer_fig15_controllers.png"), ev))
            if res.ident is not None:
                figures.append(fig_sensitivities(ctx.figure_path("wafer_fig17_sensitivities.png"), ev,
                                                 res.ident.model, res.exp.frf))
        if sims:
            figures += list(fig_errors(ctx.figure_path("wafer_fig18_errors.png"),
                                       ctx.figure_path("wafer_fig19_cps.png"), sims))
    except Exception as ex:
        ctx.log(f"figure failed: {ex}")
        md += [f"(A figure failed: {type(ex).__name__}: {ex}.)", ""]
    md += ["Seconds per step: " + ", ".join(f"{k} {v:.1f}" for k, v in res.seconds.items()) + "."]
    if res.dk is not None:
        red = res.reduction
        md += ["", f"Skewed-μ D-K ({res.dk.stop_reason}; D-K plant reduced from {red.original_order} to "
               f"{red.order} states by balanced truncation, relative error {red.relative_error:.2g}): "
               + "; ".join(f"iteration {h.iteration}: α = {h.alpha:.4g} ({h.winner}, K-step "
                           f"{h.k_seconds:.1f} s of {h.seconds:.1f} s)" for h in res.dk.history)
               + f"; D-K {res.dk.seconds:.1f} s in total."]
    return Section(title="Wafer stage: identification for robust control (Oomen et al. 2014)",
                   markdown="\n".join(md), figures=tuple(figures))
