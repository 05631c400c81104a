"""The COMPleib plants shipped with the project: loading, regularity, and the ε-regularised plant.

Each ``cases/data/compleib/NAME.mat`` holds ``A, B1, B, C1, C, D11, D12, D21`` of one continuous
plant of COMPleib 1.1 (Leibfritz 2005): inputs ``[w; u]``, outputs ``[z; y]``, ``D22 = 0``::

    x' = A x + B1 w + B u,    z = C1 x + D11 w + D12 u,    y = C x + D21 w
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np
import scipy.io

from synthesis.fullorder import AssumptionError, check_riccati_assumptions, regularised_plant
from synthesis.lti import partition

__all__ = ["DATA_DIR", "plant_names", "load_plant", "Regularity", "regularity", "regularized_plant"]

DATA_DIR = Path(__file__).resolve().parents[1] / "data" / "compleib"

_MATRICES = ("A", "B1", "B", "C1", "C", "D11", "D12", "D21")


def _natural(name: str):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", name)]


def plant_names(data_dir: Path = DATA_DIR) -> list[str]:
    """Names of the plants in ``data_dir`` in natural order (AC1, AC2, …, AC10, …, HE1, …)."""
    return sorted((p.stem for p in Path(data_dir).glob("*.mat")), key=_natural)


def load_plant(name: str, data_dir: Path = DATA_DIR) -> tuple[control.StateSpace, int, int]:
    """``(P, nmeas, ncon)`` of COMPleib plant ``name`` (e.g. ``"HE6"``): ``P`` a continuous
    ``control.StateSpace`` with inputs ``[w; u]`` and outputs ``[z; y]``.

    Raises ``ValueError`` for an unknown name (listing the known ones) or a file whose matrices are
    missing, non-finite or of inconsistent sizes (naming the file and the matrix).
    """
    path = Path(data_dir) / f"{name}.mat"
    if not path.is_file():
        raise ValueError(f"no COMPleib plant {name!r} in {data_dir}; known: {', '.join(plant_names(data_dir))}")
    raw = scipy.io.loadmat(path)
    missing = [k for k in _MATRICES if k not in raw]
    if missing:
        raise ValueError(f"{path.name}: missing matrices {missing}")
    m = {k: np.atleast_2d(np.asarray(raw[k], float)) for k in _MATRICES}
    bad = [k for k, v in m.items() if not np.all(np.isfinite(v))]
    if bad:
        raise ValueError(f"{path.name}: non-finite entries in {bad}")
    n, nw, nu, nz, ny = m["A"].shape[0], m["B1"].shape[1], m["B"].shape[1], m["C1"].shape[0], m["C"].shape[0]
    expected = {"A": (n, n), "B1": (n, nw), "B": (n, nu), "C1": (nz, n), "C": (ny, n), "D11": (nz, nw),
                "D12": (nz, nu), "D21": (ny, nw)}
    wrong = [f"{k} is {m[k].shape[0]}x{m[k].shape[1]}, expected {e[0]}x{e[1]}" for k, e in expected.items()
             if m[k].shape != e]
    if wrong:
        raise ValueError(f"{path.name}: " + "; ".join(wrong))
    P = control.ss(m["A"], np.hstack([m["B1"], m["B"]]), np.vstack([m["C1"], m["C"]]),
                   np.block([[m["D11"], m["D12"]], [m["D21"], np.zeros((ny, nu))]]))
    return P, ny, nu


@dataclass(frozen=True)
class Regularity:
    """Whether the Riccati formulas apply to a plant (assumptions (A2)–(A4) of
    :mod:`synthesis.fullorder.assumptions`): ``rank_d12`` of ``ncon`` and ``rank_d21`` of ``nmeas`` (numerical
    ranks, for the table), ``regular`` and, if not, ``reason`` (the failing assumption as
    :func:`synthesis.fullorder.assumptions.check_riccati_assumptions` words it)."""

    rank_d12: int
    ncon: int
    rank_d21: int
    nmeas: int
    regular: bool
    reason: str = ""

    @property
    def label(self) -> str:
        """``regular``, or ``singular: …`` with the rank deficiency or the failing assumption."""
        if self.regular:
            return "regular"
        if self.reason.startswith(("(A, B2)", "(C2, A)")):
            return "(A1) fails: " + self.reason.split(":")[0]
        if self.rank_d12 < self.ncon or self.rank_d21 < self.nmeas:
            return f"singular: rank D12 {self.rank_d12}/{self.ncon}, D21 {self.rank_d21}/{self.nmeas}"
        m = re.match(r"\((A\d)\)", self.reason)
        return f"singular: ({m.group(1)}) boundary zero" if m else "singular: " + self.reason.split(";")[0]


def regularity(P, nmeas: int, ncon: int) -> Regularity:
    """The :class:`Regularity` of ``P``; the verdict is the Riccati path's own assumption check."""
    g = partition(P, nmeas, ncon)
    try:
        check_riccati_assumptions(g)
        ok, why = True, ""
    except AssumptionError as exc:
        ok, why = False, str(exc)
    return Regularity(int(np.linalg.matrix_rank(g.D12)), g.nu, int(np.linalg.matrix_rank(g.D21)), g.ny, ok, why)


def regularized_plant(P, nmeas: int, ncon: int, eps: float = 1e-5) -> tuple[control.StateSpace, int, int]:
    """The ε-regularised plant (:func:`synthesis.fullorder.regularised_plant` of the partitioned
    ``P``, ε in ``P``'s own units): extra performance outputs ``ε u`` and extra disturbance inputs
    ``ε v`` on the measurements, so that ``[D12; ε I]`` has full column rank and ``[D21, ε I]`` full
    row rank (and the boundary-zero conditions hold).  Inputs ``[w; v; u]``, outputs ``[z; ε u; y]``.

    Its optimal γ is at least that of ``P`` (channels are only added), and a controller for it
    achieves no more than its γ on ``P``.
    """
    return regularised_plant(partition(P, nmeas, ncon), eps).ss(), nmeas, ncon
