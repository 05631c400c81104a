"""Which optional SDP solvers this installation can run through cvxpy."""

from __future__ import annotations

import warnings

import cvxpy as cp

__all__ = ["OPTIONAL_SOLVERS", "optional_solvers"]

#: the SDP solvers compared besides the default (cvxpy's names), in table order
OPTIONAL_SOLVERS = ("SCS", "CVXOPT", "SDPA", "MOSEK")


def _licensed(name: str) -> bool:
    """A solver that needs a licence (MOSEK) counts only if it solves a 2×2 SDP here."""
    X = cp.Variable((2, 2), symmetric=True)
    prob = cp.Problem(cp.Minimize(cp.trace(X)), [X >> 0, X[0, 0] >= 1])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            prob.solve(solver=name)
    except Exception:  # a missing licence surfaces as the solver's own exception type, not cvxpy's
        return False
    return prob.status in ("optimal", "optimal_inaccurate")


def optional_solvers() -> list[str]:
    """The solvers of :data:`OPTIONAL_SOLVERS` installed for cvxpy (MOSEK only with a working licence)."""
    installed = set(cp.installed_solvers())
    return [s for s in OPTIONAL_SOLVERS if s in installed and (s != "MOSEK" or _licensed(s))]
