"""compleib: H∞ synthesis on the COMPleib plants (Leibfritz 2005) by Riccati and LMI, per SDP solver.

Per plant: the state dimension n, whether the Riccati assumptions hold (regular) or which fails
(singular), and per method and solver the achieved γ (AB13DD on the returned controller), the
proven optimality gap where the result carries one, and the seconds; then Dolan–Moré performance
profiles of accuracy (γ against the best γ found for the plant) and time.

Quick: the plants with n ≤ 30, Riccati and the LMI with its default solver (the structured
interior-point method of :mod:`synthesis.core.structured`).  ``--full``: every plant, and the LMI
also with Clarabel and each optional SDP solver that is installed (SCS, CVXOPT, SDPA; MOSEK only
with a licence; `synthesis.core.solve.available_solvers`).  Each LMI cell reports how many SDPs it
solved, the seconds inside the solvers and the ratio of its total time to them.  Every cell is a task of one sweep (``cases.sweep``): its rows go to
``compleib.jsonl`` in the report folder as they finish, and a second run resumes.
"""

from __future__ import annotations

import re

import numpy as np

from synthesis.core import available_solvers

from .._report import CaseContext, Section, fmt, md_table, save_figure
from ..sweep import DONE, TIMEOUT, Task, case_sweep
from .plants import load_plant, plant_names, regularity
from .profile import plot_profiles

NAME = "compleib"

QUICK_MAX_STATES = 30
EPS = 1e-5                       # regularisation of singular plants for the Riccati column
LIMIT = {False: 600.0, True: 1800.0}   # seconds per task, quick / full


def columns(full: bool) -> list[tuple[str, str]]:
    """(method, solver) pairs of the quick or full table, Riccati first; solver ``""`` is the
    method's default (for the LMI the structured interior-point method)."""
    return [("riccati", ""), ("lmi", "")] + ([("lmi", s) for s in available_solvers()] if full else [])


def _column_label(method: str, solver: str) -> str:
    if method == "riccati":
        return "Riccati (reg. where singular)"
    return f"LMI {solver}" if solver else "LMI (default: structured IPM)"


def case_plants(full: bool) -> list[str]:
    """The plants of the quick (n ≤ 20) or full table."""
    return [nm for nm in plant_names() if full or load_plant(nm)[0].nstates <= QUICK_MAX_STATES]


def plant_tasks(names, cols, eps: float = EPS) -> list[Task]:
    """One task per plant and (method, solver) in ``cols``, the largest plants first (the sweep
    ends sooner when the long cells start early)."""
    plants = {nm: load_plant(nm) for nm in names}
    order = sorted(names, key=lambda nm: -plants[nm][0].nstates)
    return [Task("cases.compleib.rows:hinf_row", nm, "hinf", method, solver, settings={"eps": eps},
                 data=plants[nm]) for nm in order for method, solver in cols]


def _short_reason(msg: str) -> str:
    """The failing assumption in a few words (``(A3) zero at ω = 0``) or the message's first clause."""
    m = re.match(r"\((A\d)\).*at ω = (\S+)", msg)
    if m:
        return f"({m.group(1)}) zero at ω = {m.group(2)}"
    return msg.split(";")[0].split(": ")[0][:48]


def _gamma_cell(rec) -> str:
    if rec is None:
        return "not run"
    if rec.outcome == TIMEOUT:
        return f"timeout ({fmt(rec.limit, 3)} s)"
    if rec.outcome != DONE:
        return "failed: " + (rec.reason or "").splitlines()[0][:60]
    row = rec.row
    if row["refused"]:
        return "refused: " + _short_reason(row["refused"]) + (" (even regularised)" if row["regularized"] else "")
    if not row["certified"]:
        return f"no certified controller ({row['status'][:40]})"
    text = fmt(row["gamma"], 7)
    if row["regularized"]:
        text += " (reg.)"
    if row["status"] != "optimal":
        text += f" ({row['status']})"
    return text


def _solve_cells(row) -> list:
    """SDP solves, seconds inside the solvers, total/solver, the winning bound and the controller's
    source of an LMI cell."""
    if row is None or row.get("sdp_solves") is None:
        return [None, None, None, None, None]
    inside = row["solver_seconds"]
    ratio = row["seconds"] / inside if inside and row["seconds"] is not None else None
    return [row["sdp_solves"], inside, ratio, row.get("bound"), row.get("controller")]


def _time_ratio(lmi, ric) -> float | None:
    """LMI seconds / Riccati seconds of one plant, both measured in the same sweep."""
    if lmi is None or ric is None or lmi.outcome != DONE or ric.outcome != DONE:
        return None
    a, b = lmi.row["seconds"], ric.row["seconds"]
    return a / b if a is not None and b else None


def _cost(rec, field: str) -> float:
    ok = rec is not None and rec.outcome == DONE and rec.row["certified"] and rec.row[field] is not None
    return float(rec.row[field]) if ok else np.inf


def run(ctx: CaseContext) -> Section:
    names = case_plants(ctx.full)
    cols = columns(ctx.full)
    tasks = plant_tasks(names, cols)
    sweep = case_sweep(ctx, NAME, tasks, limit=LIMIT[ctx.full])
    by_cell = {(t.plant, t.method, t.solver): sweep.record(t) for t in tasks}

    header = ["plant", "n", "nw, nu, nz, ny", "rank D12, D21", "Riccati assumptions"]
    for m, s in cols:
        lab = _column_label(m, s)
        header += [f"γ {lab}", f"gap {lab}", f"s {lab}"]
        if m == "lmi":
            header += [f"SDPs {lab}", f"s in solver {lab}", f"total/solver {lab}", f"bound {lab}", f"K {lab}"]
    if ("lmi", "") in cols:
        header += ["LMI/Riccati time (regular)"]
    rows, gam, sec = [], [], []
    for nm in names:
        P, ny, nu = load_plant(nm)
        reg = regularity(P, ny, nu)
        row = [nm, P.nstates, f"{P.ninputs - nu}, {nu}, {P.noutputs - ny}, {ny}",
               f"{reg.rank_d12}/{reg.ncon}, {reg.rank_d21}/{reg.nmeas}", reg.label]
        for m, s in cols:
            rec = by_cell[(nm, m, s)]
            done = rec is not None and rec.outcome == DONE
            row += [_gamma_cell(rec), rec.row["gap"] if done else None, rec.row["seconds"] if done else None]
            if m == "lmi":
                row += _solve_cells(rec.row if done else None)
        if ("lmi", "") in cols:
            row.append(_time_ratio(by_cell[(nm, "lmi", "")], by_cell[(nm, "riccati", "")]) if reg.regular else None)
        rows.append(row)
        gam.append([_cost(by_cell[(nm, m, s)], "gamma") for m, s in cols])
        sec.append([_cost(by_cell[(nm, m, s)], "seconds") for m, s in cols])
    gam, sec = np.array(gam), np.array(sec)
    labels = [_column_label(m, s) for m, s in cols]

    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    plot_profiles(axes[0], gam, labels, excess=True, title="accuracy: achieved γ vs the best γ per plant")
    plot_profiles(axes[1], sec, labels, title="time: seconds vs the fastest per plant")
    fig_name = "compleib_profiles.png"
    save_figure(fig, ctx.figure_path(fig_name))

    solved = np.isfinite(gam).sum(axis=0)
    best = gam.min(axis=1) if gam.size else np.zeros(0)      # inf where no column certified a controller
    within = [int(np.sum(np.isfinite(gam[:, k]) & (gam[:, k] <= best * (1 + 1e-4)))) for k in range(len(labels))]
    summary = md_table(["method / solver", "plants certified", "within 1e-4 of the best γ", "total seconds"],
                       [[lab, f"{solved[k]}/{len(names)}", f"{within[k]}/{len(names)}",
                         float(np.sum(sec[:, k][np.isfinite(sec[:, k])]))] for k, lab in enumerate(labels)])
    scope = ("all plants" if ctx.full else f"plants with n ≤ {QUICK_MAX_STATES}") + \
        f"; columns: {', '.join(labels)}"
    notes = (f"COMPleib 1.1 plants shipped in `cases/data/compleib` ({scope}). γ: closed-loop H∞ norm of the "
             "returned controller re-evaluated by SLICOT AB13DD; cells without a certified controller say why. "
             f"Singular plants: the Riccati column is the ε-regularised problem's value, **(reg.)** "
             f"(ε = {EPS:g}: extra outputs ε·u and extra measurement noise ε·v), an upper bound on the plant's "
             "optimum; its gap is the regularised problem's (that problem's lower bound is no lower bound for "
             "the plant); 'refused' names the assumption that fails even then. gap: γ/γ_lower − 1 where the result "
             "carries a proven lower bound (— otherwise); bound: which proven lower bound gave it (riccati test; "
             "full information / full control test: the existence test of the plant with the state measured, "
             "resp. controlled, which a singular plant's side still meets; lmi dual; parrott). K: where an LMI cell's "
             "controller came from — its own reconstruction (LMI) or, on a singular plant, the incumbent its search "
             "starts from (ε-regularised Riccati: the ε-regularised plant's central controller, ε down from 1e-3 in the "
             "normalised plant's units while it improves, certified on the plant itself). s: the synthesis's own wall time; SDPs: how many SDPs the LMI synthesis solved; "
             "s in solver: the seconds inside the SDP solvers; total/solver: the cell's time over that (targets "
             "≤ 1.5, ≤ 6 SDPs on regular plants, LMI ≤ 5× Riccati on regular plants with n ≤ 20). Every SDP solver "
             "runs with the tolerances `synthesis.core.solve` sets for it. Sweep: "
             + sweep.summary())
    md = "\n\n".join([notes, md_table(header, rows, digits=7), summary,
                      "Performance profiles (Dolan & Moré 2002): for each column the fraction of plants whose γ "
                      "(left) or time (right) is within a factor τ of the best column on that plant; failures "
                      "never count."])
    return Section("COMPleib: Riccati vs LMI per SDP solver", md, (fig_name,))
