"""H∞ synthesis: elimination LMIs (convex) and the Riccati γ-iteration (classic), each with a proven bracket."""

from .bisect import bisect_gamma
from .hinfsyn import hinfsyn, plant_of
from .riccati import GammaBracket, riccati_bracket
from .existence import RiccatiTest, full_information_test, parrott_bound, riccati_test
from .relaxation_bound import RelaxationBound, relaxation_bound
from .regularised_candidate import RegularisedIncumbent, RegularisedTry, regularised_incumbent, regularised_scale

__all__ = ["hinfsyn", "bisect_gamma", "plant_of", "RiccatiTest", "riccati_test", "full_information_test", "parrott_bound",
           "RelaxationBound", "relaxation_bound", "GammaBracket", "riccati_bracket",
           "RegularisedIncumbent", "RegularisedTry", "regularised_incumbent", "regularised_scale"]
