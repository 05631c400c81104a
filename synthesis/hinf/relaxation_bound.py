"""A lower bound for singular plants from the full-information and full-control relaxations.

A plant whose ``D21`` loses rank (noise-free measurements) or whose ``D12`` does (unpenalised
controls) has no Riccati existence test, and the pointwise Parrott bound ignores the dynamics.
Relaxing the side that is singular restores a test on the other side: every output-feedback
controller ``K`` is a full-information controller ``u = K(C2 x + D21 w)``, so

    γ_opt ≥ γ_FI = inf{γ : γ > σ̄((I − D12 D12⁺) D11), X∞(γ) exists and X∞(γ) ⪰ 0}

(the full-information problem: Doyle, Glover, Khargonekar & Francis 1989; Stoorvogel 1992, ch. 3;
with ``D11 ≠ 0`` the X∞ half of ZDG96 Theorem 17.1; its assumptions are on the control side only:
(A, B2) stabilisable, ``D12`` full column rank, no zero of ``P12`` on the axis), and by duality ``γ_opt ≥ γ_FC``, the same
bound of the transposed plant (condition (iii) alone, needing ``D21`` full row rank and (A4)).
Each is bisected with :func:`synthesis.hinf.riccati.riccati_bracket` on
:func:`synthesis.hinf.existence.full_information_test`, whose failures carry their own proofs
(an indefinite X∞ beyond a hundred times its rounding error, or a frequency evaluation where the
Hamiltonian has an eigenvalue on the axis).  For a regular plant both are implied by the full
test and are not needed.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..fullorder.assumptions import AssumptionError, check_boundary_zeros, check_rank_conditions
from ..lti import GeneralizedPlant
from .existence import RiccatiTest, full_information_test
from .riccati import riccati_bracket

__all__ = ["RelaxationBound", "relaxation_bound"]

# relative width of the relaxations' brackets: as fine as the regular plant's bracket
_GTOL = 1e-7


@dataclass(frozen=True)
class RelaxationBound:
    """The relaxation (``"full information"`` or ``"full control"``) whose failed existence test
    ``test`` proves ``value`` (in the units of the plant it ran on), and how many tests the
    bisections took in all."""

    relaxation: str
    test: RiccatiTest
    tests: int

    @property
    def value(self) -> float:
        return self.test.bound

    def __str__(self) -> str:
        return (f"{self.relaxation} Riccati test at γ = {self.test.gamma:.10g}: {self.test.condition} fails "
                f"({self.test.detail})")


def relaxation_bound(g: GeneralizedPlant, gtol: float = _GTOL) -> RelaxationBound | None:
    """The larger of the full-information and full-control lower bounds of the normalised
    continuous plant ``g`` (``D22 = 0``, orthonormalised where full rank, see the module
    docstring), or ``None`` when neither side meets its theorem's assumptions or proves a bound.

    Examples
    --------
    >>> from synthesis import partition
    >>> from synthesis.fullorder.normalize import normalize_plant
    >>> from synthesis.hinf import relaxation_bound
    >>> from synthesis.reference import mixed_sensitivity_sp
    >>> nrm = normalize_plant(partition(*mixed_sensitivity_sp()))
    >>> b = relaxation_bound(nrm.g)
    >>> b.relaxation, round(b.value * nrm.gamma_scale, 4)   # here as high as the optimum, 1.3659
    ('full information', 1.3659)
    """
    best, tests = None, 0
    # the full-control test is the full-information test of the transposed plant, whose X∞ is Y∞
    for name, plant, solution in (("full information", g, "X"), ("full control", g.transposed(), "Y")):
        try:
            check_rank_conditions(plant, side="control")
            check_boundary_zeros(plant, side="control")
            br = riccati_bracket(plant, gtol=gtol,
                                 test=lambda h, gam, s=solution: full_information_test(h, gam, solution=s))
        except (AssumptionError, ValueError):
            continue  # the theorem does not apply, or no γ passes: this side proves nothing
        tests += br.tests
        if br.lower is not None and br.lower.bound > 0 and (best is None or br.lower.bound > best[1].bound):
            best = (name, br.lower)
    return None if best is None else RelaxationBound(best[0], best[1], tests)
