"""The row of one COMPleib cell: ``hinfsyn`` on one plant by one method and solver (run in a sweep worker).

For the Riccati method on a singular plant the row is that of the ε-regularised plant
(:func:`cases.compleib.plants.regularized_plant`), marked ``regularized``; its γ is the
regularised problem's, an upper bound on the plant's optimum.
"""

from __future__ import annotations

import math
import warnings

from synthesis.fullorder import AssumptionError
from synthesis.hinf import hinfsyn

from .plants import regularity, regularized_plant

__all__ = ["hinf_row"]


def _finite_or_none(x):
    x = None if x is None else float(x)
    return x if x is None or math.isfinite(x) else None


def hinf_row(task) -> dict:
    """Row of ``hinfsyn(P, nmeas, ncon, method=task.method, solver=task.solver)``.

    ``task.data``: ``(P, nmeas, ncon)``; settings: ``eps`` (regularisation of singular plants for
    the Riccati method).  Row: ``gamma`` (achieved, ``None`` if none certified), ``gamma_lower`` (the
    proven lower bound) and ``gap = gamma/gamma_lower − 1`` (``None`` when not finite), ``status``, ``certified``, ``seconds`` (the synthesis's
    own wall time), ``regularized``, and ``refused`` (the assumption that stopped the method) or
    ``None``; for the LMI method ``sdp_solves`` (how many SDPs the synthesis solved),
    ``solver_seconds`` (the time inside the SDP solvers), ``bound`` (which proven lower bound won) and
    ``controller`` (the LMI result's ``info["controller_source"]``: ``"LMI"``, or ``"ε-regularised
    Riccati"`` when the incumbent of a singular plant won).
    """
    P, nmeas, ncon = task.data
    regularized = False
    if task.method == "riccati" and not regularity(P, nmeas, ncon).regular:
        P, nmeas, ncon = regularized_plant(P, nmeas, ncon, task.options["eps"])
        regularized = True
    solver = task.solver or None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = hinfsyn(P, nmeas, ncon, method=task.method, solver=solver)
    except AssumptionError as exc:
        return {"gamma": None, "gamma_lower": None, "gap": None, "status": "refused", "certified": False,
                "seconds": None, "regularized": regularized, "refused": str(exc), "sdp_solves": None,
                "solver_seconds": None, "bound": None, "controller": None}
    certified = bool(r.certificate.passed)
    solves = r.info.get("solves") if isinstance(r.info, dict) else None
    return {"gamma": _finite_or_none(r.gamma) if certified else None,
            "gamma_lower": _finite_or_none(r.gamma_lower), "gap": _finite_or_none(r.gap),
            "status": str(r.status), "certified": certified, "seconds": float(r.seconds),
            "regularized": regularized, "refused": None,
            "sdp_solves": None if solves is None else len(solves),
            "solver_seconds": None if solves is None else float(r.info.get("solver_seconds", 0.0)),
            "bound": str(r.lower_bound.method), "controller": r.info.get("controller_source") if isinstance(r.info, dict) else None}
