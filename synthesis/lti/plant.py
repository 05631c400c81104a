"""Generalized plants ``P = [[P11, P12], [P21, P22]]`` split into their ``w, u, z, y`` channels.

The convention is MATLAB's and python-control's ``P, nmeas, ncon``: the last ``nmeas`` outputs are
measurements ``y``, the last ``ncon`` inputs controls ``u``.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from .systems import as_ss, ss_data, ss_from_matrices

__all__ = ["GeneralizedPlant", "partition"]


@dataclass(frozen=True)
class GeneralizedPlant:
    """A generalized plant ``P = [[P11, P12], [P21, P22]]`` split as in DESIGN.md.

    Inputs ``[w; u]`` (``u`` = last ``ncon``), outputs ``[z; y]`` (``y`` = last ``nmeas``)::

        x' = A x + B1 w + B2 u
        z  = C1 x + D11 w + D12 u
        y  = C2 x + D21 w + D22 u

    Examples
    --------
    >>> from synthesis import partition
    >>> from synthesis.reference import mixed_sensitivity_sp
    >>> P, nmeas, ncon = mixed_sensitivity_sp()
    >>> g = partition(P, nmeas, ncon)        # a GeneralizedPlant
    >>> g.B1.shape, g.B2.shape, g.C1.shape, g.D12.shape, g.dt
    ((4, 1), (4, 1), (2, 4), (2, 1), 0.0)
    """

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    D22: np.ndarray
    dt: float

    @property
    def nx(self) -> int:
        return self.A.shape[0]

    @property
    def nw(self) -> int:
        return self.B1.shape[1]

    @property
    def nu(self) -> int:
        return self.B2.shape[1]

    @property
    def nz(self) -> int:
        return self.C1.shape[0]

    @property
    def ny(self) -> int:
        return self.C2.shape[0]

    def ss(self) -> control.StateSpace:
        """The plant as one ``StateSpace`` with inputs ``[w; u]`` and outputs ``[z; y]``."""
        B = np.hstack([self.B1, self.B2])
        C = np.vstack([self.C1, self.C2])
        D = np.block([[self.D11, self.D12], [self.D21, self.D22]])
        return ss_from_matrices(self.A, B, C, D, self.dt)

    def transposed(self) -> "GeneralizedPlant":
        """The dual plant ``Pᵀ``: ``(Aᵀ, [C1ᵀ, C2ᵀ], [B1ᵀ; B2ᵀ], Dᵀ)`` with ``z`` as its disturbance
        and ``y`` as its control.  ``F_l(Pᵀ, Kᵀ) = F_l(P, K)ᵀ``, so both have the same H∞ and H2
        optima, and the measurement side of ``P`` is the control side of ``Pᵀ``.

        Examples
        --------
        >>> from synthesis import partition
        >>> from synthesis.reference import mixed_sensitivity_sp
        >>> g = partition(*mixed_sensitivity_sp())
        >>> d = g.transposed()
        >>> (d.nw, d.nu, d.nz, d.ny) == (g.nz, g.ny, g.nw, g.nu), bool((d.D12 == g.D21.T).all())
        (True, True)
        """
        return GeneralizedPlant(A=self.A.T, B1=self.C1.T, B2=self.C2.T, C1=self.B1.T, C2=self.B2.T,
                                D11=self.D11.T, D12=self.D21.T, D21=self.D12.T, D22=self.D22.T, dt=self.dt)

    def replace(self, **kw) -> "GeneralizedPlant":
        """A copy with some matrices replaced (a pure update)."""
        fields = {k: getattr(self, k) for k in self.__dataclass_fields__}
        fields.update(kw)
        return GeneralizedPlant(**fields)


def partition(P, nmeas: int, ncon: int) -> GeneralizedPlant:
    """Split ``P`` into its ``w, u, z, y`` channels (DESIGN.md: last ``nmeas`` outputs are ``y``,
    last ``ncon`` inputs are ``u``).  Raises ``ValueError`` naming the wrong size.

    Examples
    --------
    >>> from synthesis import partition
    >>> from synthesis.reference import scherer_example7
    >>> P, nmeas, ncon = scherer_example7("hinf")
    >>> g = partition(P, nmeas, ncon)
    >>> g.A.shape, g.B1.shape, g.B2.shape, g.C1.shape, g.C2.shape, g.D21.tolist()
    ((3, 3), (3, 1), (3, 1), (2, 3), (1, 3), [[2.0]])
    """
    P = as_ss(P, "plant P")
    for nm, v in (("nmeas", nmeas), ("ncon", ncon)):
        if not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{nm} must be a positive integer, got {v!r}")
    if nmeas >= P.noutputs:
        raise ValueError(f"nmeas={nmeas} leaves no performance output: P has {P.noutputs} outputs")
    if ncon >= P.ninputs:
        raise ValueError(f"ncon={ncon} leaves no disturbance input: P has {P.ninputs} inputs")
    A, B, C, D = ss_data(P)
    nw, nz = P.ninputs - ncon, P.noutputs - nmeas
    return GeneralizedPlant(
        A=A, B1=B[:, :nw], B2=B[:, nw:], C1=C[:nz], C2=C[nz:],
        D11=D[:nz, :nw], D12=D[:nz, nw:], D21=D[nz:, :nw], D22=D[nz:, nw:],
        dt=float(P.dt or 0),
    )
