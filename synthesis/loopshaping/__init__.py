"""Loop shaping: Glover–McFarlane normalised coprime factor design and its stability margin."""

from .ncfmargin import ncfmargin
from .ncfsyn import NcfsynResult, ncf_gamma_min, ncf_plant, ncfsyn

__all__ = ["ncfsyn", "NcfsynResult", "ncfmargin", "ncf_plant", "ncf_gamma_min"]
