"""uncertainty: model sets as LFTs, validation-based bounds γ(ω), dynamic overbounds W_γ, worst-case performance.

Oomen et al. 2014 (IEEE TCST 22(1)), sections III-B, IV-A, IV-C and IV-E: a nominal model and
validation data become a model set ``P = F_u(H, Δ)`` that contains the true system, and its
worst-case performance is computed by skewed μ.
"""

from .envelopes import Envelope, envelopes, plot_envelopes
from .overbound import Overbound, OverboundCandidate, overbound
from .performance import WorstCasePerformance, closed_loop_matrix, stable_interpolant, worst_case_performance
from .sets import (KINDS, DualYoulaSet, ModelSet, additive_set, coprime_factor_set, dual_youla_set,
                   input_multiplicative_set, lft_response, output_multiplicative_set, rcr_set, require_stabilising)
from .validation import DataSetBound, ValidationBound, closed_loop_affine_maps, validation_bound

__all__ = [
    "ModelSet", "KINDS", "additive_set", "input_multiplicative_set", "output_multiplicative_set",
    "coprime_factor_set", "dual_youla_set", "DualYoulaSet", "rcr_set", "lft_response", "require_stabilising",
    "validation_bound", "ValidationBound", "DataSetBound", "closed_loop_affine_maps",
    "overbound", "Overbound", "OverboundCandidate",
    "worst_case_performance", "WorstCasePerformance", "closed_loop_matrix", "stable_interpolant",
    "envelopes", "Envelope", "plot_envelopes",
]
