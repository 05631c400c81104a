"""The ε-regularised plant of a singular synthesis problem.

A plant whose ``D12`` lacks full column rank or whose ``D21`` lacks full row rank is singular: the
Riccati solutions of the regular problem do not exist.  Appending the performance outputs ``ε u``
and the disturbance inputs ``ε v`` that enter the measurements,

    B1 → [B1  0],   C1 → [C1; 0],   D11 → [[D11, 0], [0, 0]],   D12 → [D12; ε I],   D21 → [D21, ε I],

gives ``[D12; ε I]`` full column rank and ``[D21, ε I]`` full row rank.  The states, ``u`` and ``y``
are unchanged, so every controller of one plant is a controller of the other; the original closed
loop is a sub-block of the regularised one, so its norm is no larger, and the regularised optimum
is at least the original's and tends to it as ε → 0 (for any fixed controller the added channels
are O(ε)).
"""

from __future__ import annotations

import numpy as np

from ..lti import GeneralizedPlant

__all__ = ["regularised_plant"]


def regularised_plant(g: GeneralizedPlant, eps: float) -> GeneralizedPlant:
    """``g`` with the outputs ``ε u`` appended to ``z`` and the inputs ``ε v`` to ``w`` (module
    docstring); inputs ``[w; v; u]``, outputs ``[z; ε u; y]``.  ``eps`` is in the units of ``g``
    (pass a normalised plant for a scale-free ε).  Raises ``ValueError`` unless ``eps`` is a
    positive finite number.

    Examples
    --------
    >>> import numpy as np
    >>> from synthesis import partition
    >>> from synthesis.fullorder import regularised_plant
    >>> from synthesis.reference import singular_d12
    >>> g = partition(*singular_d12())
    >>> gr = regularised_plant(g, 1e-3)
    >>> (gr.nz, gr.nw) == (g.nz + g.nu, g.nw + g.ny), int(np.linalg.matrix_rank(gr.D12)) == g.nu
    (True, True)
    """
    if not (isinstance(eps, (int, float, np.floating)) and np.isfinite(eps) and eps > 0):
        raise ValueError(f"eps must be a positive finite number, got {eps!r}")
    n, nz, nw, nu, ny = g.nx, g.nz, g.nw, g.nu, g.ny
    return g.replace(
        B1=np.hstack([g.B1, np.zeros((n, ny))]),
        C1=np.vstack([g.C1, np.zeros((nu, n))]),
        D11=np.block([[g.D11, np.zeros((nz, ny))], [np.zeros((nu, nw + ny))]]),
        D12=np.vstack([g.D12, eps * np.eye(nu)]),
        D21=np.hstack([g.D21, eps * np.eye(ny)]),
    )
