"""A controller of a singular H∞ problem from Riccati equations alone: the central controller of
the ε-regularised plant, certified on the original one.

The ε-regularised plant :math:`P_ε` (:func:`synthesis.fullorder.regularised_plant`) is regular, so
the Riccati γ-iteration brackets its optimum γ_ε and SLICOT SB10FD gives its central controller
``K`` just above it.  ``K`` is a controller of the original plant ``P`` (same ``u``, ``y``) and
``‖T(P, K)‖∞ ≤ ‖T(P_ε, K)‖∞`` (the original closed loop is a sub-block), so certified on ``P`` it
is an upper bound of the singular optimum reached without any SDP — the incumbent that the LMI
path's own reconstruction (a back-off above the elimination optimum) has to beat.

γ_ε falls towards the original infimum as ε → 0, while the central controller's gain grows and
its closed loop loses digits; ε is therefore decreased tenfold from 10⁻³ (in the normalised
plant's units, so the ladder does not depend on the user's units) only while the certified norm
improves by more than the bracket's relative width (10⁻⁶).  Nothing is claimed from the regularised plant itself: the certificate on ``P`` is the
answer.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..core.candidates import LevelSearch, certify_normalized
from ..core.result import Certified
from ..fullorder.assumptions import AssumptionError
from ..fullorder.normalize import DATA_SCALE, NormalizedPlant, normalize_plant
from ..fullorder.regularise import regularised_plant
from ..lti import GeneralizedPlant
from .riccati import central_controller, riccati_bracket

__all__ = ["EPS_LADDER", "RegularisedTry", "RegularisedIncumbent", "regularised_incumbent", "regularised_scale"]

EPS_LADDER = (1e-3, 1e-4, 1e-5, 1e-6)   # ε in the normalised plant's units, tried in turn
_GTOL = 1e-6                            # relative width of the regularised plant's bracket
_BACKOFFS = (1e-6, 1e-5, 1e-4, 1e-3, 1e-2)  # central controllers at γ_ε (1 + b), b in turn


@dataclass(frozen=True)
class RegularisedTry:
    """One ε of the ladder: the upper end of the regularised plant's bracket (γ_ε, original
    units; NaN when it could not be bracketed), the best norm certified on the original plant
    (``inf`` if none), the Riccati tests spent, and what stopped it (empty when nothing did)."""

    eps: float
    gamma_regularised: float
    achieved: float
    tests: int
    detail: str = ""


@dataclass(frozen=True)
class RegularisedIncumbent:
    """The kept controller (``None`` if none was certified), the ε (normalised units) and the level
    γ_ε (1 + b) (original units) it was built at (NaN without one), and the ladder's record."""

    controller: Certified | None
    eps: float
    level: float
    tries: tuple[RegularisedTry, ...]


def regularised_incumbent(g: GeneralizedPlant, P_ss, *, eps_ladder=EPS_LADDER,
                          scale: float | None = None) -> RegularisedIncumbent:
    """The best certified central controller of the ε-regularised plant over ``eps_ladder`` (see
    the module docstring), with the level it was built at and the ladder's record.

    ``g`` is the partitioned plant ``P_ss`` (continuous or discrete; a discrete plant is regularised
    in its bilinear image, which preserves the H∞ norm).  The ladder stops at the first ε whose
    certified norm does not improve on the previous one by more than the bracket's relative width
    (that ε is not kept), or whose regularised plant the Riccati iteration cannot bracket.
    ``scale``: an upper bound within 1 % of the first ε's optimum
    (original units), when the caller has one; a coarse bracket finds it otherwise.

    Examples
    --------
    >>> from synthesis import partition
    >>> from synthesis.hinf import regularised_incumbent
    >>> from synthesis.reference import singular_d12
    >>> P, ny, nu = singular_d12()
    >>> best = regularised_incumbent(partition(P, ny, nu), P).controller
    >>> bool(best.passed), round(best.achieved, 5)      # the singular optimum is 1/sqrt(5)
    (True, 0.44721)
    """
    base = _base(g)
    best: Certified | None = None
    kept_eps, level, tries = np.nan, np.nan, []
    scale = None if scale is None else float(scale) / base.gamma_scale   # in base.g's units
    for eps in eps_ladder:
        try:
            cand, lv, t, next_scale = _central_at(base, float(eps), P_ss, g, scale)
        except (ValueError, AssumptionError, np.linalg.LinAlgError) as exc:
            tries.append(RegularisedTry(float(eps), np.nan, np.inf, 0, f"regularised plant not bracketed: {exc}"))
            break
        if cand is None or not cand.passed:
            tries.append(dataclasses.replace(t, detail="no central controller certified"))
            break
        if best is not None and not cand.achieved < best.achieved * (1 - _GTOL):
            # an improvement within the bracket's width is no evidence that a smaller ε helps, and
            # keeping the larger ε's controller then does not turn on that difference
            tries.append(dataclasses.replace(t, detail=f"not better than ε = {tries[-1].eps:g} by {_GTOL:g}"))
            break
        tries.append(t)
        best, kept_eps, level = cand, float(eps), lv
        scale = next_scale
    return RegularisedIncumbent(best, kept_eps, level, tuple(tries))


def regularised_scale(g: GeneralizedPlant, eps: float = EPS_LADDER[0]) -> float | None:
    """The upper end (original units) of the coarse (1 %) Riccati bracket of ``g`` regularised with
    ``eps`` in its normalised units — the γ-normalisation of a singular plant, and the ``scale`` of
    :func:`regularised_incumbent`'s first ε; ``None`` when that plant cannot be bracketed.

    Examples
    --------
    >>> from synthesis import partition
    >>> from synthesis.hinf import regularised_scale
    >>> from synthesis.reference import singular_d12
    >>> c = regularised_scale(partition(*singular_d12()))
    >>> bool(0.4472 <= c <= 0.4472 * 1.02)      # within 1 % above the regularised optimum ≈ 1/sqrt(5)
    True
    """
    base = _base(g)
    try:
        scale, _, _ = _coarse(regularised_plant(base.g, eps))
    except (ValueError, AssumptionError, np.linalg.LinAlgError):
        return None
    return scale * base.gamma_scale


def _base(g: GeneralizedPlant) -> NormalizedPlant:
    """The normalised plant ε is measured in (a discrete plant in its bilinear image)."""
    return normalize_plant(g, bilinear=True, orthonormal=False, gamma_scale=DATA_SCALE)


def _coarse(gr: GeneralizedPlant) -> tuple[float, tuple[float, float], int]:
    """The coarse (1 %) bracket of the regular plant ``gr``: its upper end (``gr``'s units), the hint
    it gives a fine bracket normalised by that end, and the Riccati tests spent."""
    n0 = normalize_plant(gr, orthonormal=True, gamma_scale=DATA_SCALE)
    coarse = riccati_bracket(n0.g, gtol=1e-2)
    scale = coarse.upper.gamma * n0.gamma_scale
    return scale, (coarse.lower_value * n0.gamma_scale / scale, 1.0), coarse.tests


def _central_at(base: NormalizedPlant, eps: float, P_ss, g: GeneralizedPlant,
                scale: float | None = None) -> tuple[Certified | None, float, RegularisedTry, float]:
    """The best certified central controller of ``base.g`` regularised with ``eps``: a fine bracket
    (relative width ``_GTOL``) at γ ≈ 1, then the back-offs ``_BACKOFFS`` until one does not
    improve (:class:`LevelSearch`).  The γ-normalisation is ``scale`` (``base.g``'s units), the
    previous, larger ε's optimum, with the bracket hinted just below it (γ_ε does not grow as ε
    decreases: the added channels only shrink); without one, a coarse bracket fixes it.  Returns
    the controller, its level (original units), the record and this ε's optimum in ``base.g``'s
    units (the next ε's ``scale``)."""
    gr = regularised_plant(base.g, eps)
    if scale is None:
        scale, hint, tests = _coarse(gr)
    else:
        hint, tests = (1.0 - 1e-2, 1.0), 0
    n1 = normalize_plant(gr, orthonormal=True, gamma_scale=scale)
    fine = riccati_bracket(n1.g, gtol=_GTOL, hint=hint)
    unit = scale * base.gamma_scale  # a γ of n1.g in the original plant's units
    search = LevelSearch()
    for b in _BACKOFFS:
        level = fine.upper.gamma * (1 + b)
        Kn = central_controller(n1.g, level)
        if Kn is None:
            continue
        label = f"central controller of the ε-regularised plant (ε = {eps:g}) at γ_ε (1 + {b:g})"
        cands = [dataclasses.replace(cd, label=f"{label}, {cd.label}")
                 for cd in certify_normalized(n1, Kn, P_ss, g, "hinf", back=base.controller)]
        search.offer(cands, level * unit)
        if search.done:
            break
    best = search.best
    achieved = best.achieved if best is not None and best.passed else np.inf
    return (best, search.level, RegularisedTry(eps, fine.upper.gamma * unit, achieved, tests + fine.tests),
            fine.upper.gamma * scale)
