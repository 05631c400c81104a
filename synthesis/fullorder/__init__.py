"""Full-order plant preparation shared by the H∞ and H2 methods (:mod:`synthesis.hinf`,
:mod:`synthesis.h2`): exact normalisations of a generalized plant, the ε-regularisation of a singular one, the synthesis assumptions, the
stateless plant's static optimum, and the change of variables of Scherer, Gahinet & Chilali 1997
with the bounded-real LMI posed in it.
"""

from .assumptions import AssumptionError, check_riccati_assumptions, check_stabilizable_detectable
from .normalize import NormalizedPlant, normalize_plant
from .regularise import regularised_plant
from .sgc import LmiVariables, PoleRegion, lmi_variables, pole_region, reconstruct_controller

__all__ = [
    "AssumptionError", "check_riccati_assumptions", "check_stabilizable_detectable",
    "NormalizedPlant", "normalize_plant", "regularised_plant",
    "LmiVariables", "PoleRegion", "lmi_variables", "pole_region", "reconstruct_controller",
]
