"""Structured singular value μ: block structures, certified upper and lower bounds, skewed μ.

Conventions (DESIGN.md): the perturbation ``Δ = blockdiag(Δ_1, …, Δ_N)`` has block ``Δ_i`` of size
``rows_i × cols_i``, so ``Δ`` is ``Σrows × Σcols`` and the matrix ``M`` it closes is
``Σcols × Σrows``; the loop is ``det(I − M Δ)`` and

    μ_Δ(M) = 1 / min{ σ̄(Δ) : Δ structured, det(I − M Δ) = 0 }   (0 if no Δ makes it singular).

Upper bounds (Doyle 1982; Fan, Tits & Doyle 1991):

* complex structures: ``μ ≤ min_D σ̄(D_l M D_r⁻¹)`` over scalings commuting with Δ
  (``D_r Δ = Δ D_l``): ``d_i I`` for a full block (``I_{cols_i}`` on the left, ``I_{rows_i}`` on the
  right), a Hermitian positive-definite ``D_i`` for a repeated scalar ``δ I_n``.  With ``X = D²``
  this is the generalized-eigenvalue LMI ``M^H X_l M ≼ β² X_r``.
* mixed real/complex (Fan–Tits–Doyle D-G bound): ``μ ≤ β`` if
  ``M^H X_l M + j(G M − M^H G^H) ≼ β² X_r`` for some structured ``X ≻ 0`` and a ``G`` shaped like
  Δ that is zero except for a Hermitian block on each real block.

Three upper-bound methods (``method=``):

* ``"lmi"``: the exact convex optimum of the LMI above per frequency (cvxpy + Clarabel, compiled
  once with M as a DPP parameter; bisection on β with the exact bound re-evaluated from the
  returned scalings; re-centred rounds with a shrinking bound κ on X so the solver's absolute
  accuracy becomes ~1e-9 relative).  The reference; slow (tens of ms per SDP, ~10–40 SDPs per
  frequency).
* ``"fast"``: for structures of full complex blocks, all frequencies at once in NumPy:
  ``σ̄(e^X M e^{−X})`` is convex in the diagonal ``X`` (Sezginer & Overton 1990), so the smooth
  Schatten-norm surrogate ``(1/t) log Σ_k σ_k^t`` is minimised by a damped Newton method with the
  exact (spectral divided-difference) Hessian, following a homotopy ``t = 2 → 2·10⁹`` (×10 per
  stage) that starts at the Frobenius (Osborne) optimum; the bound returned is the exact σ̄ at
  the best iterate.  A frequency leaves the homotopy once σ̄ meets the power-iteration lower bound
  (then it is μ itself) or stops improving.  Warm starts across frequencies are unnecessary: each
  frequency starts from its own closed-form-iterated Osborne point.
  With 1×1 real scalars the D-G bound is computed the same way (vectorised): from the complex
  optimum, ``λ_max(A^H A + j(Ĝ A − A^H Ĝ^T))`` (``A = D_l M D_r⁻¹``, ``Ĝ = D_r⁻¹ G D_l⁻¹``) is
  minimised over ``(log d, ĝ)`` by the Newton homotopy on ``(1/t) log Σ exp(t λ_k)`` — a local
  method (convex in ĝ for fixed d, not jointly), run from two starts (the complex optimum and
  D = I) keeping the better; every iterate is a valid bound; checked against the LMI in tests.  Structures with repeated scalars ``δ I_n``, ``n > 1``, need a full Hermitian ``D``
  (and ``G``) block: for them the diagonal-D fast bound is the starting upper bracket and the
  result is polished by the LMI at every frequency (so "fast" is then only as fast as "lmi").
* ``"slicot"``: SLICOT AB13MD (via ``slycot.ab13md``), the classic Fan–Tits–Doyle code: square
  full complex blocks and 1×1 real scalars only (cold-started at each frequency).  AB13MD's own
  number is not trusted: the reported bound is the larger of it and the bound its returned
  (D, G) certify when re-evaluated.

Lower bounds: the Packard–Fan–Doyle power iteration (Packard & Doyle 1993, §9) for complex
structures, vectorised over frequencies and restarts, then refined by realigning Q with the exact
eigenvectors of QM; for mixed structures a random search over the real parameters with the
complex part solved by the power iteration on the reduced (upper-LFT) matrix; for purely real
1×1 scalars, exact roots of the bilinear ``det(I − MΔ)`` in random pairs of δ's.  Every lower bound comes with the explicit structured ``Δ`` with
``det(I − M Δ) = 0`` and ``σ̄(Δ) = 1/lower``, so it is valid whatever the iteration did.

Skewed μ (Oomen et al. 2014, eq. (32)): :func:`skewed_mu`.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from .certificate import Certificate, Check
from .lti import as_ss, freqresp, is_discrete, poles, stability_margin

__all__ = [
    "Block",
    "BlockStructure",
    "MuBounds",
    "SkewedMu",
    "mu_bounds",
    "mu_certificate",
    "skewed_mu",
    "upper_bound_value",
]

_KINDS = ("complex", "repeated_complex", "real")


# --------------------------------------------------------------------------------------------
# Block structures
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Block:
    """One uncertainty block ``Δ_i`` of size ``rows × cols``.

    ``kind``: ``"complex"`` (a full complex ``rows × cols`` matrix), ``"repeated_complex"``
    (``δ I_n``, δ complex, ``rows == cols == n``) or ``"real"`` (``δ I_n``, δ real, square).
    ``performance`` marks the fictitious performance block (used by :func:`skewed_mu`).
    """

    kind: str
    rows: int
    cols: int
    performance: bool = False

    def __post_init__(self):
        if self.kind not in _KINDS:
            raise ValueError(f"block kind must be one of {_KINDS}, got {self.kind!r}")
        for nm in ("rows", "cols"):
            v = getattr(self, nm)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 1:
                raise ValueError(f"block {nm} must be a positive integer, got {v!r}")
        if self.kind != "complex" and self.rows != self.cols:
            raise ValueError(f"a {self.kind} scalar block δ·I must be square, got {self.rows}x{self.cols}")

    @property
    def is_full(self) -> bool:
        return self.kind == "complex"


@dataclass(frozen=True)
class BlockStructure:
    """A block-diagonal uncertainty structure: a tuple of :class:`Block`.

    ``Δ`` is ``n_rows × n_cols`` (``n_rows = Σ rows_i``), so the matrix analysed is
    ``n_cols × n_rows`` and the loop is ``det(I − M Δ)``.
    """

    blocks: tuple[Block, ...]

    def __post_init__(self):
        if not isinstance(self.blocks, tuple) or not self.blocks:
            raise ValueError("a BlockStructure needs a non-empty tuple of Block")
        if not all(isinstance(b, Block) for b in self.blocks):
            raise TypeError("BlockStructure.blocks must contain Block objects")
        if sum(b.performance for b in self.blocks) > 1:
            raise ValueError("at most one block can be the performance block")

    @classmethod
    def from_list(cls, spec, performance: int | None = None) -> "BlockStructure":
        """Build from a MATLAB ``mussv``/dkpy-like list, one entry per block:

        * ``[r, c]`` with ``r, c > 0``: a full complex ``r × c`` block (``[2, 2]`` is a 2×2 block);
        * ``[n, 0]``: a repeated complex scalar ``δ I_n`` (``[1, 0]`` is a 1×1 complex scalar);
        * ``[-n, 0]`` (or the bare integer ``-n``): a repeated real scalar ``δ I_n``;
        * a bare positive integer ``n``: an ``n × n`` full complex block.

        ``performance`` is the index (negative allowed) of the performance block, or ``None``.
        Raises ``ValueError`` for malformed entries.
        """
        if isinstance(spec, BlockStructure):
            return spec
        spec = list(spec)
        blocks = []
        for k, e in enumerate(spec):
            if isinstance(e, Block):
                blocks.append(e)
                continue
            if np.ndim(e) == 0:
                e = int(e)
                e = [e, e] if e > 0 else [e, 0]
            e = [int(v) for v in np.asarray(e).ravel()]
            if len(e) != 2:
                raise ValueError(f"block {k}: expected [rows, cols], got {e}")
            r, c = e
            if r > 0 and c > 0:
                blocks.append(Block("complex", r, c))
            elif r > 0 and c == 0:
                blocks.append(Block("repeated_complex", r, r))
            elif r < 0 and c == 0:
                blocks.append(Block("real", -r, -r))
            else:
                raise ValueError(f"block {k}: cannot interpret [{r}, {c}] (see BlockStructure.from_list)")
        if performance is not None:
            n = len(blocks)
            if not -n <= performance < n:
                raise ValueError(f"performance index {performance} out of range for {n} blocks")
            p = performance % n
            if not blocks[p].is_full:
                raise ValueError("the performance block must be a full complex block")
            blocks = [Block(b.kind, b.rows, b.cols, i == p) for i, b in enumerate(blocks)]
        return cls(tuple(blocks))

    def __len__(self) -> int:
        return len(self.blocks)

    def __iter__(self):
        return iter(self.blocks)

    @property
    def n_rows(self) -> int:
        return int(sum(b.rows for b in self.blocks))

    @property
    def n_cols(self) -> int:
        return int(sum(b.cols for b in self.blocks))

    @property
    def performance_index(self) -> int | None:
        for i, b in enumerate(self.blocks):
            if b.performance:
                return i
        return None

    @property
    def all_full_complex(self) -> bool:
        return all(b.is_full for b in self.blocks)

    @property
    def has_real(self) -> bool:
        return any(b.kind == "real" for b in self.blocks)

    @property
    def row_slices(self) -> tuple[slice, ...]:
        """Slices of Δ's rows (= M's columns) per block."""
        o = np.cumsum([0] + [b.rows for b in self.blocks])
        return tuple(slice(int(o[i]), int(o[i + 1])) for i in range(len(self.blocks)))

    @property
    def col_slices(self) -> tuple[slice, ...]:
        """Slices of Δ's columns (= M's rows) per block."""
        o = np.cumsum([0] + [b.cols for b in self.blocks])
        return tuple(slice(int(o[i]), int(o[i + 1])) for i in range(len(self.blocks)))

    def to_list(self) -> list[list[int]]:
        """The inverse of :meth:`from_list`."""
        out = []
        for b in self.blocks:
            out.append([b.rows, b.cols] if b.is_full else ([b.rows, 0] if b.kind == "repeated_complex" else [-b.rows, 0]))
        return out

    def _selectors(self) -> tuple[np.ndarray, np.ndarray]:
        """0/1 membership arrays ``(L, R)`` of shapes ``(N, n_cols)`` and ``(N, n_rows)``."""
        L = np.zeros((len(self), self.n_cols))
        R = np.zeros((len(self), self.n_rows))
        for i, (rs, cs) in enumerate(zip(self.row_slices, self.col_slices)):
            L[i, cs] = 1.0
            R[i, rs] = 1.0
        return L, R


def _as_structure(blocks) -> BlockStructure:
    if isinstance(blocks, BlockStructure):
        return blocks
    return BlockStructure.from_list(blocks)


# --------------------------------------------------------------------------------------------
# Input handling
# --------------------------------------------------------------------------------------------


def _frequency_data(M, bs: BlockStructure, omega):
    """Return ``(Mf (n_freq, n_cols, n_rows) complex, omega or None)`` with all checks."""
    omega_out = None
    if hasattr(M, "A") and hasattr(M, "B") or type(M).__name__ in ("TransferFunction", "StateSpace"):
        if omega is None:
            raise ValueError("mu_bounds: a system M needs an omega grid (rad/s)")
        sys = as_ss(M, "M")
        margin = stability_margin(sys)
        if not margin > 0:
            p = poles(sys)
            bad = p[np.abs(p) >= 1.0] if is_discrete(sys) else p[p.real >= 0]
            raise ValueError(
                "mu_bounds: the closed loop M is unstable (μ of an unstable loop is meaningless); "
                f"unstable poles: {np.array2string(np.sort_complex(bad), precision=4)}")
        omega_out = np.asarray(omega, dtype=float).ravel()
        if omega_out.size == 0:
            raise ValueError("mu_bounds: omega is empty")
        Mf = freqresp(sys, omega_out)
    else:
        Mf = np.asarray(M)
        if Mf.dtype == object:
            raise TypeError("mu_bounds: M must be a numeric array or a system")
        if Mf.ndim == 2:
            Mf = Mf[None]
        if Mf.ndim != 3:
            raise ValueError(f"mu_bounds: M must be (n_freq, n, m) or 2-D, got shape {Mf.shape}")
        if omega is not None:
            omega_out = np.asarray(omega, dtype=float).ravel()
            if omega_out.size != Mf.shape[0]:
                raise ValueError(f"omega has {omega_out.size} points but M has {Mf.shape[0]} frequencies")
    Mf = np.asarray(Mf, dtype=complex)
    if Mf.shape[0] == 0:
        raise ValueError("mu_bounds: M has no frequencies")
    if not np.all(np.isfinite(Mf)):
        bad = np.unique(np.nonzero(~np.isfinite(Mf))[0])
        raise ValueError(f"mu_bounds: M contains NaN or infinite entries (frequency indices {bad[:10].tolist()})")
    if omega_out is not None and not np.all(np.isfinite(omega_out)):
        raise ValueError("mu_bounds: omega contains NaN or infinite entries")
    if Mf.shape[1:] != (bs.n_cols, bs.n_rows):
        square = all(b.rows == b.cols for b in bs)
        hint = " (the structure is square, so M must be square)" if square and Mf.shape[1] != Mf.shape[2] else ""
        raise ValueError(
            f"mu_bounds: M is {Mf.shape[1]}x{Mf.shape[2]} but the block structure {bs.to_list()} needs "
            f"M of size Σcols x Σrows = {bs.n_cols}x{bs.n_rows}{hint}")
    return Mf, omega_out


def _default_rng(rng):
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(0 if rng is None else rng)


# --------------------------------------------------------------------------------------------
# Scalings helpers
# --------------------------------------------------------------------------------------------


def _diag_scalings(x: np.ndarray, bs: BlockStructure):
    """``exp(x)`` per block as the diagonal vectors of ``D_l`` (n_cols) and ``D_r`` (n_rows)."""
    L, R = bs._selectors()
    return np.exp(x @ L), np.exp(x @ R)


def _herm_sqrt(X: np.ndarray) -> np.ndarray:
    w, V = np.linalg.eigh(X)
    return (V * np.sqrt(np.maximum(w, 0.0))[..., None, :]) @ np.conj(np.swapaxes(V, -1, -2))


def upper_bound_value(M, D_left, D_right, G=None) -> np.ndarray:
    """Re-evaluate the upper bound certified by given scalings, independently of any optimiser.

    Complex case (``G`` None or zero): ``σ̄(D_l M D_r⁻¹)`` per frequency.  Mixed case: the
    smallest β with ``M^H X_l M + j(G M − M^H G^H) ≼ β² X_r`` (``X = D^H D``), i.e. the square
    root of the largest generalized eigenvalue of that pencil.  Shapes: ``M`` (n_freq, n_cols,
    n_rows), ``D_left`` (n_freq, n_cols, n_cols), ``D_right`` (n_freq, n_rows, n_rows), ``G``
    (n_freq, n_rows, n_cols).  Returns ``(n_freq,)``; ``inf`` where ``D_right`` is singular.
    """
    M = np.asarray(M, complex)
    if M.ndim == 2:
        M, D_left, D_right = M[None], np.asarray(D_left)[None], np.asarray(D_right)[None]
        G = None if G is None else np.asarray(G)[None]
    if G is None or not np.any(G):
        try:
            A = D_left @ M @ np.linalg.inv(D_right)
        except np.linalg.LinAlgError:
            return np.full(M.shape[0], np.inf)
        return np.linalg.svd(A, compute_uv=False)[:, 0]
    H = lambda X: np.conj(np.swapaxes(X, -1, -2))
    Xl = H(D_left) @ D_left
    GM = G @ M
    Q = H(M) @ Xl @ M + 1j * (GM - H(GM))
    Q = 0.5 * (Q + H(Q))
    try:
        Ri = np.linalg.inv(D_right)
    except np.linalg.LinAlgError:
        return np.full(M.shape[0], np.inf)
    # β² = λ_max(D_r^{-H} Q D_r^{-1}) since X_r = D_r^H D_r.
    S = H(Ri) @ Q @ Ri
    lam = np.linalg.eigvalsh(0.5 * (S + H(S)))[:, -1]
    return np.sqrt(np.maximum(lam, 0.0))


# --------------------------------------------------------------------------------------------
# "fast": batched Newton homotopy on the Schatten surrogate (full complex blocks)
# --------------------------------------------------------------------------------------------


def _osborne(M: np.ndarray, bs: BlockStructure, iters: int = 60) -> np.ndarray:
    """Block Osborne balancing: minimise ‖D_l M D_r⁻¹‖_F over log-scalings ``x`` (last = 0).

    Each sweep sets ``x_i`` to the exact minimiser with the others fixed (closed form:
    ``e^{4 x_i} = row-energy-into-i / column-energy-out-of-i``); convex, so it converges.  The
    ``(n_freq, N)`` result starts the Newton homotopy.
    """
    nf = M.shape[0]
    N = len(bs)
    L, R = bs._selectors()
    P = np.abs(M) ** 2  # (nf, n_cols, n_rows)
    # block energy matrix E[k, a, b] = Σ_{p∈C_a, q∈R_b} |M_pq|²
    E = np.einsum("ap,kpq,bq->kab", L, P, R)
    x = np.zeros((nf, N))
    tiny = 1e-300
    for _ in range(iters):
        x_old = x.copy()
        for i in range(N - 1):
            # terms with a == i (rows of block i, scaled by e^{2x_i}), b != i
            num = np.sum(np.delete(E[:, i, :] * np.exp(-2 * x), i, axis=1), axis=1)  # Σ_b≠i E_ib e^{-2x_b}
            den = np.sum(np.delete(E[:, :, i] * np.exp(2 * x), i, axis=1), axis=1)  # Σ_a≠i E_ai e^{2x_a}
            # f(x_i) = e^{2x_i} num + e^{-2x_i} den  ->  e^{4 x_i} = den / num
            ok = (num > tiny) & (den > tiny)
            x[ok, i] = 0.25 * np.log(den[ok] / num[ok])
        if np.max(np.abs(x - x_old)) < 1e-10:
            break
    return np.clip(x, -300, 300)


def _phi_parts(lam, p):
    """φ(λ) = exp(p (log λ − c)) with ``c = log λ_max`` held constant, its derivative
    φ'(λ) = (p/λ_max) exp((p−1)(log λ − c)) and the first divided differences of φ'."""
    lmax = lam[:, -1:]
    floor = np.maximum(lmax, 1e-300) * 1e-30
    lam = np.maximum(lam, floor)
    ll = np.log(lam / lmax)
    phi = np.exp(p * ll)
    q = p - 1.0
    psi = (p / lmax) * np.exp(q * ll)  # φ'
    a, b = lam[:, :, None], lam[:, None, :]
    pa, pb = psi[:, :, None], psi[:, None, :]
    diff = a - b
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # ψ(a) − ψ(b) = ψ(b) expm1(q log(a/b)): accurate when a ≈ b
        r = np.log(a / b)
        num = np.where(pa >= pb, -pa * np.expm1(-q * r), pb * np.expm1(q * r))
        dd = num / diff
    same = (diff == 0) | ~np.isfinite(dd)
    d2 = q * psi / lam  # ψ'
    dd = np.where(same, 0.5 * (d2[:, :, None] + d2[:, None, :]), dd)
    return phi, psi, dd


def _surrogate(M, x, bs, p, derivs=True):
    """F(x) = (1/2p) log Σ_k λ_k(H)^p with ``H = A^H A``, ``A = D_l M D_r⁻¹`` (i.e. the
    Schatten-2p norm of A, in log form), its gradient and Hessian in the free variables
    ``x[:, :-1]``.  Returns (F, g, Hess, sigma_max)."""
    L, R = bs._selectors()
    dl, dr = np.exp(x @ L), np.exp(x @ R)
    A = dl[:, :, None] * M / dr[:, None, :]
    H = np.conj(np.swapaxes(A, 1, 2)) @ A
    if not derivs:
        lam = np.maximum(np.linalg.eigvalsh(H), 0.0)
        lmax = np.maximum(lam[:, -1], 1e-300)
        with np.errstate(divide="ignore"):
            ll = np.log(np.maximum(lam, lmax[:, None] * 1e-30) / lmax[:, None])
        F = 0.5 * np.log(lmax) + np.log(np.sum(np.exp(p * ll), axis=1)) / (2 * p)
        return F, None, None, np.sqrt(lmax)
    lam, V = np.linalg.eigh(H)
    lam = np.maximum(lam, 0.0)
    smax = np.sqrt(lam[:, -1])
    phi, dphi, dd = _phi_parts(lam, p)
    T = phi.sum(axis=1)
    F = 0.5 * np.log(np.maximum(lam[:, -1], 1e-300)) + np.log(T) / (2 * p)
    if not derivs:
        return F, None, None, smax
    Lf, Rf = L[:-1], R[:-1]  # free variables (last block fixed at 0)
    Ah = np.conj(np.swapaxes(A, 1, 2))
    # H_i = −(S_i H + H S_i) + 2 A^H L_i A ;  in the eigenbasis Ĥ_i = V^H H_i V
    SH = Rf[None, :, :, None] * H[:, None]  # (nf, k, n, n)   S_i H
    HS = H[:, None] * Rf[None, :, None, :]
    AhLA = np.einsum("fpr,kr,frq->fkpq", Ah, Lf, A)
    Hi = -(SH + HS) + 2 * AhLA
    Vh = np.conj(np.swapaxes(V, 1, 2))
    Hhat = Vh[:, None] @ Hi @ V[:, None]  # (nf, k, n, n)
    dT = np.einsum("fn,fknn->fk", dphi, Hhat).real
    # second-order part: tr(Φ' H_ij), Φ' = V diag(φ') V^H, with H_ij as derived from A(x)
    Fp = (V * dphi[:, None, :]) @ Vh  # (nf, n, n)
    # tr(Φ' X) for the terms of H_ij:
    #  S_iS_jH + HS_iS_j        -> δ_ij 2 Re tr(S_i H Φ')
    #  S_iHS_j + S_jHS_i        -> 2 Re Σ_{p∈R_i,q∈R_j} H_pq Φ'_qp
    #  −2(S_jK_i + K_iS_j) − 2(S_iK_j + K_jS_i), K_i = A^H L_i A
    #                           -> −4 Re[tr(S_j K_i Φ') + tr(S_i K_j Φ')]
    #  4 A^H L_iL_j A           -> δ_ij 4 tr(L_i A Φ' A^H)
    HF = H @ Fp
    t1 = np.einsum("kp,fpp->fk", Rf, HF).real
    B = H * np.swapaxes(Fp, 1, 2)  # H_pq Φ'_qp
    t2 = np.einsum("ip,fpq,jq->fij", Rf, B, Rf).real
    KF = AhLA @ Fp[:, None]  # (nf, k, n, n): K_i Φ'
    t3 = np.einsum("jp,fipp->fij", Rf, KF).real  # tr(S_j K_i Φ')
    AFA = A @ Fp @ Ah
    t4 = np.einsum("kr,frr->fk", Lf, AFA).real
    k = Lf.shape[0]
    eye = np.eye(k)
    d2T = 2 * t1[:, :, None] * eye + 2 * t2 - 4 * (t3 + np.swapaxes(t3, 1, 2)) + 4 * t4[:, :, None] * eye
    d2T = d2T + np.einsum("fkl,fikl,fjlk->fij", dd, Hhat, Hhat).real
    g = dT / (2 * p * T[:, None])
    Hs = (d2T / T[:, None, None] - dT[:, :, None] * dT[:, None, :] / T[:, None, None] ** 2) / (2 * p)
    return F, g, 0.5 * (Hs + np.swapaxes(Hs, 1, 2)), smax


def _sigma_max(M, x, bs):
    dl, dr = _diag_scalings(x, bs)
    A = dl[:, :, None] * M / dr[:, None, :]
    return np.linalg.svd(A, compute_uv=False)[:, 0]


def _upper_fast_diag(M: np.ndarray, bs: BlockStructure, lower_hint=None, t_max: float = 2e9,
                     t_factor: float = 10.0, max_newton: int = 30):
    """Diagonal-D upper bound for all frequencies at once; returns ``(upper, x)``.

    Valid for any structure (a diagonal ``d_i I`` commutes with every block kind), and the exact
    optimum of the D-scaling for full complex blocks.  The homotopy in ``t`` is run on the
    frequencies still active: a frequency stops when its exact σ̄ meets ``lower_hint`` (a valid
    lower bound, so it is then optimal) or when a ten-fold increase of ``t`` improves σ̄ by less
    than 1e-13 relative (the surrogate's minimiser has converged to σ̄'s).
    """
    nf = M.shape[0]
    N = len(bs)
    x = _osborne(M, bs)
    best = _sigma_max(M, x, bs)
    xbest = x.copy()
    if N == 1:
        return best, xbest
    lh = np.zeros(nf) if lower_hint is None else np.asarray(lower_hint, float)
    alive = best > lh * (1 + 1e-12)
    stage_best = best.copy()
    t = 2.0
    while np.any(alive):
        p = t / 2.0
        idx = np.nonzero(alive)[0]
        Ma, xa = M[idx], x[idx]
        for _ in range(max_newton):
            if idx.size == 0:
                break
            F, g, Hs, smax = _surrogate(Ma, xa, bs, p)
            better = smax < best[idx]
            best[idx[better]] = smax[better]
            xbest[idx[better]] = xa[better]
            # regularised Newton direction (the Hessian is PSD up to rounding; clip its spectrum)
            w, U = np.linalg.eigh(Hs)
            wmax = np.maximum(np.max(np.abs(w), axis=1, keepdims=True), 1e-300)
            w = np.maximum(w, 1e-12 * wmax + 1e-300)
            step = -np.einsum("fij,fj,fkj,fk->fi", U, 1.0 / w, U, g)
            # a log-scaling step of more than e^2 per iteration is never needed after Osborne
            big = np.max(np.abs(step), axis=1)
            step = step * np.minimum(1.0, 2.0 / np.maximum(big, 1e-300))[:, None]
            dec = -np.einsum("fi,fi->f", g, step)  # Newton decrement²
            active = dec > 1e-15
            if not np.any(active):
                break
            # vectorised backtracking (Armijo) on the surrogate, only where still moving
            sub = np.nonzero(active)[0]
            s = np.ones(sub.size)
            done = np.zeros(sub.size, bool)
            xs = xa[sub]
            xnew = xs.copy()
            for _ls in range(40):
                todo = np.nonzero(~done)[0]
                xt = xs[todo].copy()
                xt[:, :-1] = np.clip(xt[:, :-1] + s[todo, None] * step[sub[todo]], -300, 300)
                Ft = _surrogate(Ma[sub[todo]], xt, bs, p, derivs=False)[0]
                ok = np.isfinite(Ft) & (Ft <= F[sub[todo]] - 1e-4 * s[todo] * dec[sub[todo]])
                xnew[todo[ok]] = xt[ok]
                done[todo[ok]] = True
                if np.all(done):
                    break
                s[todo[~ok]] *= 0.5
            xa[sub] = xnew
            # frequencies whose line search could not move are converged for this t
            keep = np.ones(idx.size, bool)
            keep[sub[~done]] = False
            keep &= active
            x[idx] = xa
            idx, Ma, xa = idx[keep], Ma[keep], xa[keep]
        x[idx] = xa
        ids = np.nonzero(alive)[0]
        smax = _sigma_max(M[ids], x[ids], bs)
        better = smax < best[ids]
        best[ids[better]] = smax[better]
        xbest[ids[better]] = x[ids[better]]
        if t >= t_max:
            break
        alive[ids] = best[ids] > lh[ids] * (1 + 1e-12)
        if t >= 200.0:
            # a smooth optimum (simple top singular value) is reached once σ̄ stops improving;
            # at a kink the error falls ~1/t, so a 10x step in t still improves it visibly
            alive[ids] &= stage_best[ids] - best[ids] > 1e-13 * best[ids]
        stage_best = best.copy()
        t = min(t_factor * t, t_max)
    return best, xbest


def _dg_parts(M, v, bs, nx, Esel, derivs=True):
    """H(x, ĝ) = A^H A + j Σ_k ĝ_k (E_k A − A^H E_k^T) with A = D_l M D_r⁻¹ (the D-G matrix of
    Fan–Tits–Doyle after the congruence by D_r⁻¹, ``Ĝ = D_r⁻¹ G D_l⁻¹``), and its first/second
    derivatives in ``v = (x_free, ĝ)``.  ``λ_max(H) = β²`` is the D-G bound of these scalings."""
    L, R = bs._selectors()
    x = np.concatenate([v[:, :nx], np.zeros((v.shape[0], 1))], axis=1)
    g = v[:, nx:]
    dl, dr = np.exp(x @ L), np.exp(x @ R)
    A = dl[:, :, None] * M / dr[:, None, :]
    Ah = np.conj(np.swapaxes(A, 1, 2))

    def J(B):  # j(E B − B^H E^T) summed with weights later; returns (..., K, n, n)
        EB = np.einsum("kpc,...cq->...kpq", Esel, B)
        return 1j * (EB - np.conj(np.swapaxes(EB, -1, -2)))

    JA = J(A)  # (nf, K, n, n)
    H = Ah @ A + np.einsum("fk,fkpq->fpq", g, JA)
    if not derivs:
        return H
    Lf, Rf = L[:nx], R[:nx]
    Ai = Lf[None, :, :, None] * A[:, None] - A[:, None] * Rf[None, :, None, :]  # (nf, nx, nc, nr)
    Aij = (Lf[None, :, None, :, None] * Lf[None, None, :, :, None] * A[:, None, None]
           - Lf[None, :, None, :, None] * A[:, None, None] * Rf[None, None, :, None, :]
           - Lf[None, None, :, :, None] * A[:, None, None] * Rf[None, :, None, None, :]
           + A[:, None, None] * (Rf[None, :, None, None, :] * Rf[None, None, :, None, :]))
    Aih = np.conj(np.swapaxes(Ai, -1, -2))
    Hx = Aih @ A[:, None] + Ah[:, None] @ Ai + np.einsum("fk,fikpq->fipq", g, J(Ai))
    Hxx = (np.conj(np.swapaxes(Aij, -1, -2)) @ A[:, None, None] + Ah[:, None, None] @ Aij
           + Aih[:, :, None] @ Ai[:, None, :] + Aih[:, None, :] @ Ai[:, :, None]
           + np.einsum("fk,fijkpq->fijpq", g, J(Aij)))
    Hg = JA
    Hxg = J(Ai)  # (nf, nx, K, n, n)
    return H, Hx, Hxx, Hg, Hxg


def _dg_surrogate(M, v, bs, nx, Esel, t, derivs=True):
    """F = (1/t) log Σ_k exp(t λ_k(H)) ≥ λ_max(H), gradient and Hessian in v."""
    if not derivs:
        lam = np.linalg.eigvalsh(_dg_parts(M, v, bs, nx, Esel, derivs=False))
        c = lam[:, -1]
        return c + np.log(np.sum(np.exp(t * (lam - c[:, None])), axis=1)) / t, None, None, c
    H, Hx, Hxx, Hg, Hxg = _dg_parts(M, v, bs, nx, Esel)
    nf, n = H.shape[0], H.shape[1]
    K = Hg.shape[1]
    nv = nx + K
    Ha = np.concatenate([Hx, Hg], axis=1)  # (nf, nv, n, n)
    Hab = np.zeros((nf, nv, nv, n, n), complex)
    Hab[:, :nx, :nx] = Hxx
    Hab[:, :nx, nx:] = Hxg
    Hab[:, nx:, :nx] = np.swapaxes(Hxg, 1, 2)
    lam, V = np.linalg.eigh(H)
    c = lam[:, -1]
    e = lam - c[:, None]
    phi = np.exp(t * e)
    T = phi.sum(axis=1)
    dphi = t * phi
    a, b = e[:, :, None], e[:, None, :]
    with np.errstate(all="ignore"):
        diff = a - b
        pa, pb = phi[:, :, None], phi[:, None, :]
        num = np.where(pa >= pb, -pa * np.expm1(-t * diff), pb * np.expm1(t * diff))
        dd = t * num / diff
    same = (diff == 0) | ~np.isfinite(dd)
    dd = np.where(same, 0.5 * t * t * (pa + pb), dd)
    Vh = np.conj(np.swapaxes(V, 1, 2))
    Hhat = Vh[:, None] @ Ha @ V[:, None]
    dT = np.einsum("fn,fann->fa", dphi, Hhat).real
    Fp = (V * dphi[:, None, :]) @ Vh
    d2T = np.einsum("fqp,fabpq->fab", Fp, Hab).real + np.einsum("fkl,fakl,fblk->fab", dd, Hhat, Hhat).real
    F = c + np.log(T) / t
    g = dT / (t * T[:, None])
    Hs = (d2T / T[:, None, None] - dT[:, :, None] * dT[:, None, :] / T[:, None, None] ** 2) / t
    return F, g, 0.5 * (Hs + np.swapaxes(Hs, 1, 2)), c


def _upper_fast_dg(M, bs: BlockStructure, x0, lower_hint=None, t0: float = 10.0, t_max: float = 1e10,
                   max_newton: int = 30):
    """Vectorised D-G upper bound for full complex blocks plus 1×1 real scalars.

    Starts from the complex D-optimum ``x0`` with ``G = 0`` and minimises ``λ_max(H(x, ĝ))`` (see
    :func:`_dg_parts`) by the same damped-Newton homotopy as the complex case, on the surrogate
    ``(1/t) log Σ exp(t λ_k)`` (M normalised per frequency so λ_max starts at 1).  A descent method
    on a problem that is convex in ĝ for fixed x; every iterate is a valid D-G bound, and the
    best is returned as ``(upper, x, G)`` with G in Δ's shape (n_freq, n_rows, n_cols)."""
    nf = M.shape[0]
    N = len(bs)
    nx = N - 1
    ridx = [i for i, b in enumerate(bs) if b.kind == "real"]
    K = len(ridx)
    Esel = np.zeros((K, bs.n_rows, bs.n_cols))
    for k, i in enumerate(ridx):
        Esel[k, bs.row_slices[i].start, bs.col_slices[i].start] = 1.0
    scale = _sigma_max(M, x0, bs)
    scale = np.where(scale > 0, scale, 1.0)
    Mn = M / scale[:, None, None]
    v = np.concatenate([x0[:, :nx], np.zeros((nf, K))], axis=1)
    lam0 = np.linalg.eigvalsh(_dg_parts(Mn, v, bs, nx, Esel, derivs=False))[:, -1]
    best = lam0.copy()
    vbest = v.copy()
    lh = np.zeros(nf) if lower_hint is None else (np.asarray(lower_hint, float) / scale) ** 2
    alive = best > lh * (1 + 1e-12)
    stage_best = best.copy()
    t = t0
    while np.any(alive):
        idx = np.nonzero(alive)[0]
        for _ in range(max_newton):
            if idx.size == 0:
                break
            F, gr, Hs, lmx = _dg_surrogate(Mn[idx], v[idx], bs, nx, Esel, t)
            better = lmx < best[idx]
            best[idx[better]] = lmx[better]
            vbest[idx[better]] = v[idx[better]]
            w, U = np.linalg.eigh(Hs)
            wmax = np.maximum(np.max(np.abs(w), axis=1, keepdims=True), 1e-300)
            w = np.maximum(w, 1e-12 * wmax + 1e-300)
            step = -np.einsum("fij,fj,fkj,fk->fi", U, 1.0 / w, U, gr)
            big = np.max(np.abs(step), axis=1)
            step = step * np.minimum(1.0, 2.0 / np.maximum(big, 1e-300))[:, None]
            dec = -np.einsum("fi,fi->f", gr, step)
            active = dec > 1e-16
            if not np.any(active):
                break
            sub = np.nonzero(active)[0]
            st = np.ones(sub.size)
            done = np.zeros(sub.size, bool)
            vs = v[idx[sub]]
            vnew = vs.copy()
            for _ls in range(40):
                todo = np.nonzero(~done)[0]
                vt = vs[todo] + st[todo, None] * step[sub[todo]]
                vt[:, :nx] = np.clip(vt[:, :nx], -300, 300)
                Ft = _dg_surrogate(Mn[idx[sub[todo]]], vt, bs, nx, Esel, t, derivs=False)[0]
                ok = np.isfinite(Ft) & (Ft <= F[sub[todo]] - 1e-4 * st[todo] * dec[sub[todo]])
                vnew[todo[ok]] = vt[ok]
                done[todo[ok]] = True
                if np.all(done):
                    break
                st[todo[~ok]] *= 0.5
            v[idx[sub]] = vnew
            keep = np.ones(idx.size, bool)
            keep[sub[~done]] = False
            keep &= active
            idx = idx[keep]
        ids = np.nonzero(alive)[0]
        lm = np.linalg.eigvalsh(_dg_parts(Mn[ids], v[ids], bs, nx, Esel, derivs=False))[:, -1]
        better = lm < best[ids]
        best[ids[better]] = lm[better]
        vbest[ids[better]] = v[ids[better]]
        if t >= t_max:
            break
        alive[ids] = best[ids] > lh[ids] * (1 + 1e-12)
        if t >= 1e3:
            alive[ids] &= stage_best[ids] - best[ids] > 1e-13 * np.abs(best[ids])
        stage_best = best.copy()
        t = min(10.0 * t, t_max)
    x = np.concatenate([vbest[:, :nx], np.zeros((nf, 1))], axis=1)
    dl, dr = _diag_scalings(x, bs)
    # Ĝ = D_r⁻¹ G D_l⁻¹ in the normalised problem; undo both: G = scale · D_r Ĝ D_l
    G = np.einsum("fk,kpc->fpc", vbest[:, nx:], Esel) * (dr[:, :, None] * dl[:, None, :]) * scale[:, None, None]
    return scale * np.sqrt(np.maximum(best, 0.0)), x, G.astype(complex)


def _upper_fast_dg_multistart(M, bs, x_complex, lower_hint):
    """:func:`_upper_fast_dg` from two starts — the complex D-optimum and unit scalings — keeping
    the better bound per frequency: the joint (log d, ĝ) problem is not convex, and on random
    tests a single start occasionally stalled ~1e-5 above the LMI optimum."""
    starts = [x_complex, np.zeros_like(x_complex)]
    best = None
    for x0 in starts:
        u, x, G = _upper_fast_dg(M, bs, x0, lower_hint=lower_hint)
        if best is None:
            best = [u, x, G]
            continue
        b = u < best[0]
        best[0] = np.where(b, u, best[0])
        best[1] = np.where(b[:, None], x, best[1])
        best[2] = np.where(b[:, None, None], G, best[2])
    return tuple(best)


# --------------------------------------------------------------------------------------------
# "lmi": exact D (D-G) scaling optimum per frequency by cvxpy + Clarabel
# --------------------------------------------------------------------------------------------


def _lmi_problem(bs: BlockStructure):
    """The feasibility LMI at a fixed β, compiled once per structure (cvxpy DPP parameters
    ``Mp`` (the scaled matrix), ``b2 = β²`` and ``kappa``):

        maximise s  s.t.  [[β² X_r − j(G M − M^H G^H) − s I,  M^H X_l],
                           [X_l M,                             X_l    ]] ≽ 0,
                          I ≼ X_r ≼ κ I,  −κ I ≼ G_i ≼ κ I,

    with X (and G on real blocks) block-structured.  Since ``X_l ≻ 0`` the Schur complement is
    ``β² X_r − M^H X_l M − j(G M − M^H G^H) ≽ s I``, so ``s > 0`` proves ``μ_upper < β``; the
    Schur form keeps M a parameter (DPP), so the problem is compiled once for all frequencies."""
    import cvxpy as cp

    nl, nr = bs.n_cols, bs.n_rows
    Mp = cp.Parameter((nl, nr), complex=True, name="M")
    b2 = cp.Parameter(nonneg=True, name="beta2")
    kappa = cp.Parameter(pos=True, name="kappa")
    s = cp.Variable(name="margin")
    Xv, Gv = [], []
    for i, b in enumerate(bs):
        if b.is_full:
            Xv.append(cp.Variable(name=f"x{i}"))
        else:
            Xv.append(cp.Variable((b.rows, b.rows), hermitian=True, name=f"X{i}"))
        Gv.append(cp.Variable((b.rows, b.rows), hermitian=True, name=f"G{i}") if b.kind == "real" else None)

    def bdiag(side):
        sizes = [b.cols if side == "l" else b.rows for b in bs]
        rows = []
        for i, (X, k) in enumerate(zip(Xv, sizes)):
            row = []
            for j, kj in enumerate(sizes):
                if i == j:
                    row.append(X * np.eye(k) if bs.blocks[i].is_full else X)
                else:
                    row.append(np.zeros((k, kj)))
            rows.append(row)
        return cp.bmat(rows)

    Xl, Xr = bdiag("l"), bdiag("r")
    top = b2 * Xr - s * np.eye(nr)
    if bs.has_real:
        rows = []
        for i, bi in enumerate(bs):
            row = []
            for j, bj in enumerate(bs):
                row.append(Gv[i] if (i == j and Gv[i] is not None) else np.zeros((bi.rows, bj.cols)))
            rows.append(row)
        GM = cp.bmat(rows) @ Mp
        top = top - 1j * (GM - GM.H)
    XM = Xl @ Mp
    big = cp.bmat([[top, XM.H], [XM, Xl]])
    cons = [0.5 * (big + big.H) >> 0, Xr >> np.eye(nr), Xr << kappa * np.eye(nr)]
    # G bounded too: otherwise the margin is unbounded where a real block alone gives μ = 0
    for g in Gv:
        if g is not None:
            cons += [g << kappa * np.eye(g.shape[0]), g >> -kappa * np.eye(g.shape[0])]
    prob = cp.Problem(cp.Maximize(s), cons)
    return prob, Mp, b2, kappa, s, Xv, Gv


def _lmi_one(Mk: np.ndarray, bs: BlockStructure, lo: float, x0: np.ndarray, solver, rtol: float,
             max_solves: int, lmi, kappas=(1e4, 1e2)):
    """Bisection on β for one frequency; returns (upper, D_l, D_r, G or None, n_solves, ok).

    The SDP resolves its margin ``s`` only to ~1e-8 of the data scale, which is set by the
    bound κ on ``X``; so the bisection is run in rounds: each round re-centres M with the best
    scalings so far (an exact structured similarity, so the optimum is unchanged) and shrinks κ,
    which turns the solver's absolute accuracy into a relative accuracy of the bound."""
    dl0, dr0 = _diag_scalings(x0[None], bs)
    Pl = np.diag(dl0[0]).astype(complex)
    Pr = np.diag(dr0[0]).astype(complex)
    nl, nr = bs.n_cols, bs.n_rows
    hi = float(np.linalg.norm(Pl @ Mk @ np.linalg.inv(Pr), 2))
    if not hi > 1e-300:
        return 0.0, np.eye(nl), np.eye(nr), (np.zeros((nr, nl)) if bs.has_real else None), 0, True
    lo0 = min(max(lo, 1e-6 * hi), hi)
    best = (Pl, Pr, np.zeros((nr, nl), complex) if bs.has_real else None)
    n = 0
    ok = False
    hi_prev_round = np.inf
    # after the κ schedule, extra re-centred rounds while they still improve the bound: the
    # optimum scaling can be unbounded (block-triangular M), which one κ-box cannot follow
    schedule = list(kappas) + [kappas[-1]] * 4
    for r, kappa in enumerate(schedule):
        hi_start = hi
        if r >= len(kappas) and not hi_prev_round > hi * (1 + 1e-7):
            break
        Ms = Pl @ Mk @ np.linalg.inv(Pr)
        c = float(np.linalg.norm(Ms, 2))
        Mt = Ms / c
        prob, Mp, b2, kap, s, Xv, Gv = lmi
        Mp.value = Mt
        kap.value = kappa
        # the first round searches the whole bracket; later rounds a narrow one around hi
        lo_r = lo0 if r == 0 else max(lo0, hi / (1 + (1e-4 if r < len(kappas) else 1e-2)))
        raised = False
        # the first (wide-κ) round cannot resolve the bound beyond ~1e-5: leave that to the next
        rt = max(rtol, 1e-5) if r == 0 else rtol
        while n < max_solves:
            if hi / lo_r - 1 <= rt:
                if raised or lo_r <= lo0:
                    break
                lo_r = max(lo0, hi / (1 + 1e-2))  # every test was feasible: widen downwards
                continue
            beta = np.sqrt(lo_r * hi)
            b2.value = (beta / c) ** 2
            try:
                with warnings.catch_warnings():
                    # "inaccurate" solves are judged by re-evaluating the bound from X, not trusted
                    warnings.simplefilter("ignore")
                    prob.solve(solver=solver)
            except Exception:  # cvxpy.SolverError and numerical failures: treat as infeasible
                lo_r, raised = beta, True
                n += 1
                continue
            n += 1
            if s.value is None or any(X.value is None for X in Xv):
                lo_r, raised = beta, True
                continue
            # whatever the status, the returned scalings prove the bound they re-evaluate to
            Xl, Xr, G = _lmi_assemble(Xv, Gv, bs)
            # back to M's coordinates: X = P^H X̃ P, G = c P_r^H G̃ P_l
            Xl = np.conj(Pl.T) @ Xl @ Pl
            Xr = np.conj(Pr.T) @ Xr @ Pr
            if G is not None:
                G = c * (np.conj(Pr.T) @ G @ Pl)
            Dl, Dr = _blockwise_sqrt(Xl, bs, "l"), _blockwise_sqrt(Xr, bs, "r")
            with np.errstate(all="ignore"):
                bnew = float(upper_bound_value(Mk[None], Dl[None], Dr[None], None if G is None else G[None])[0])
            if np.isfinite(bnew) and bnew < hi:
                hi, best = bnew, (Dl, Dr, G)
            if prob.status in ("optimal", "optimal_inaccurate") and s.value > 0 and bnew < beta * (1 + 1e-12):
                ok = True
                continue
            lo_r, raised = min(beta, hi), True
        if hi / lo_r - 1 <= rt:
            ok = True
        Pl, Pr = best[0], best[1]
        hi_prev_round = hi_start
        if hi / lo0 - 1 <= rtol:
            break
    Dl, Dr, G = best
    return hi, Dl, Dr, G, n, ok


def _lmi_assemble(Xv, Gv, bs: BlockStructure):
    Xl = np.zeros((bs.n_cols, bs.n_cols), complex)
    Xr = np.zeros((bs.n_rows, bs.n_rows), complex)
    G = np.zeros((bs.n_rows, bs.n_cols), complex) if bs.has_real else None
    for X, Gi, b, rs, cs in zip(Xv, Gv, bs, bs.row_slices, bs.col_slices):
        v = np.asarray(X.value)
        if b.is_full:
            Xl[cs, cs] = float(np.real(v)) * np.eye(b.cols)
            Xr[rs, rs] = float(np.real(v)) * np.eye(b.rows)
        else:
            v = 0.5 * (v + np.conj(v.T))
            Xl[cs, cs] = v
            Xr[rs, rs] = v
        if Gi is not None:
            g = np.asarray(Gi.value)
            G[rs, cs] = 0.5 * (g + np.conj(g.T))
    return Xl, Xr, G


def _blockwise_sqrt(X: np.ndarray, bs: BlockStructure, side: str) -> np.ndarray:
    out = np.zeros_like(X)
    for b, sl in zip(bs, bs.col_slices if side == "l" else bs.row_slices):
        blk = X[sl, sl]
        if b.is_full:
            out[sl, sl] = np.sqrt(max(float(np.real(blk[0, 0])), 0.0)) * np.eye(blk.shape[0])
        else:
            out[sl, sl] = _herm_sqrt(blk)
    return out


def _upper_lmi(M, bs, lower, solver, rtol, max_solves, x0=None):
    nf = M.shape[0]
    if x0 is None:
        x0 = _osborne(M, bs)
    up = np.zeros(nf)
    Dl = np.zeros((nf, bs.n_cols, bs.n_cols), complex)
    Dr = np.zeros((nf, bs.n_rows, bs.n_rows), complex)
    G = np.zeros((nf, bs.n_rows, bs.n_cols), complex) if bs.has_real else None
    solves = 0
    ok = np.ones(nf, bool)
    lmi = _lmi_problem(bs)
    for k in range(nf):
        u, a, b, g, n, good = _lmi_one(M[k], bs, float(lower[k]), x0[k], solver, rtol, max_solves, lmi)
        up[k], Dl[k], Dr[k] = u, a, b
        if G is not None:
            G[k] = g
        solves += n
        ok[k] = good
    return up, Dl, Dr, G, solves, ok


# --------------------------------------------------------------------------------------------
# "slicot": AB13MD
# --------------------------------------------------------------------------------------------


def _upper_slicot(M, bs):
    import slycot

    for i, b in enumerate(bs):
        if b.rows != b.cols:
            raise ValueError(f"method='slicot' (AB13MD) needs square blocks; block {i} is {b.rows}x{b.cols}")
        if b.kind == "real" and b.rows != 1:
            raise ValueError(f"method='slicot' (AB13MD) handles only 1x1 real scalars; block {i} is δ·I_{b.rows}")
        if b.kind == "repeated_complex" and b.rows != 1:
            raise ValueError(f"method='slicot' (AB13MD) cannot express a repeated complex scalar δ·I_{b.rows} (block {i})")
    nblock = np.array([b.rows for b in bs], dtype=np.int64)
    itype = np.array([1 if b.kind == "real" else 2 for b in bs], dtype=np.int64)
    nf, n = M.shape[0], M.shape[1]
    up = np.zeros(nf)
    D = np.zeros((nf, n, n), complex)
    G = np.zeros((nf, n, n), complex) if bs.has_real else None
    for k in range(nf):
        Z = np.asfortranarray(M[k].astype(complex))
        # cold start at every frequency: AB13MD warm-started with the x of a neighbouring
        # frequency was seen to never return on purely real structures
        bound, d, g, _ = slycot.ab13md(Z, nblock, itype)
        up[k] = float(bound)
        D[k] = np.diag(np.asarray(d, float))
        if G is not None:
            G[k] = np.diag(np.asarray(g, float))
    return up, D, D.copy(), G


# --------------------------------------------------------------------------------------------
# Lower bounds
# --------------------------------------------------------------------------------------------


def _crandn(rng, shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def _normalise(v):
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def _power_Q(M: np.ndarray, bs: BlockStructure, rng, restarts: int, iters: int, init=None):
    """Packard–Fan–Doyle power iteration (Packard & Doyle 1993, §9) for complex structures.

    Batched over ``(n_freq, restarts)``.  Iterates on ``a, w ∈ C^{n_rows}`` and ``b, z ∈ C^{n_cols}``:
    ``b ∝ M a``; ``z_i = (‖w_i‖/‖b_i‖) b_i`` (full) or ``(w_i^H b_i/|w_i^H b_i|) w_i`` (repeated);
    ``w ∝ M^H z``; ``a_i = (‖b_i‖/‖w_i‖) w_i`` (full) or ``q_i b_i`` with ``q_i`` the conjugate
    phase of ``w_i^H b_i`` (repeated).  Its fixed points are the stationary points of
    ``ρ(Q M)`` over the structured unitary ``Q``; the structured ``Q`` built from the final vectors is
    returned, shape (n_freq, restarts, n_rows, n_cols).
    """
    nf = M.shape[0]
    nr, nc = bs.n_rows, bs.n_cols
    a = _normalise(_crandn(rng, (nf, restarts, nr)))
    w = _normalise(_crandn(rng, (nf, restarts, nr)))
    if init is not None:
        a[:, 0], w[:, 0] = init
    rs, cs = bs.row_slices, bs.col_slices
    eps = 1e-300
    L, R = bs._selectors()
    full = np.array([b.is_full for b in bs])
    Lf, Rf = L[full], R[full]  # full-block selectors
    # repeated scalars: paired positions (row index r_k of Δ with column index c_k) and their block
    rep_r = np.concatenate([np.arange(r.start, r.stop) for b, r in zip(bs, rs) if not b.is_full] or [np.zeros(0, int)])
    rep_c = np.concatenate([np.arange(c.start, c.stop) for b, c in zip(bs, cs) if not b.is_full] or [np.zeros(0, int)])
    rep_id = np.concatenate([np.full(b.rows, k) for k, b in enumerate([b for b in bs if not b.is_full])] or [np.zeros(0, int)])
    nrep = int(np.sum(~full))
    S = np.zeros((nrep, rep_r.size))
    S[rep_id, np.arange(rep_r.size)] = 1.0
    Mt = np.swapaxes(M, 1, 2)
    Mc = np.conj(M)

    def b_from_a(a):
        return _normalise(a @ Mt)  # (nf, R, n_rows) @ (nf, n_rows, n_cols): b = M a per restart

    def rep_phase(w, b):
        ip = (np.conj(w[..., rep_r]) * b[..., rep_c]) @ S.T  # w_i^H b_i per repeated block
        return (ip / np.maximum(np.abs(ip), eps)) @ S  # expanded to the paired positions

    def nrm(v, sel):
        return np.sqrt(np.maximum((v.real ** 2 + v.imag ** 2) @ sel.T, 0.0))

    for it in range(iters):
        b = b_from_a(a)
        z = np.zeros_like(b)
        if Lf.size:
            ratio = nrm(w, Rf) / np.maximum(nrm(b, Lf), eps)
            z += b * (ratio @ Lf)
        if nrep:
            z[..., rep_c] = rep_phase(w, b) * w[..., rep_r]
        w = _normalise(z @ Mc)  # w = M^H z
        a_new = np.zeros_like(w)
        if Rf.size:
            ratio = nrm(b, Lf) / np.maximum(nrm(w, Rf), eps)
            a_new += w * (ratio @ Rf)
        if nrep:
            a_new[..., rep_r] = np.conj(rep_phase(w, b)) * b[..., rep_c]
        a_new = _normalise(a_new)
        if it % 10 == 9 and np.min(np.abs(np.sum(np.conj(a_new) * a, axis=-1))) > 1 - 1e-14:
            a = a_new
            break
        a = a_new
    b = b_from_a(a)
    Q = np.zeros((nf, restarts, nr, nc), complex)
    for blk, r, c in zip(bs, rs, cs):
        if blk.is_full:
            wh = _normalise(w[..., r])
            bh = _normalise(b[..., c])
            Q[..., r, c] = wh[..., :, None] * np.conj(bh[..., None, :])
        else:
            ip = np.sum(np.conj(w[..., r]) * b[..., c], axis=-1)
            ph = np.where(np.abs(ip) > eps, np.conj(ip) / np.maximum(np.abs(ip), eps), 1.0)
            Q[..., r, c] = ph[..., None, None] * np.eye(blk.rows)
    return Q, (a, w)


def _best_from_Q(M, Q):
    """ρ(Q M) per candidate, best candidate per frequency: returns (lower, Delta = Q/λ, Q)."""
    QM = np.einsum("fkrc,fcs->fkrs", Q, M)
    lam = np.linalg.eigvals(QM)
    idx = np.argmax(np.abs(lam), axis=-1)
    lmax = np.take_along_axis(lam, idx[..., None], axis=-1)[..., 0]  # (nf, R)
    kbest = np.argmax(np.abs(lmax), axis=1)
    nf = M.shape[0]
    lb = lmax[np.arange(nf), kbest]
    Qb = Q[np.arange(nf), kbest]
    low = np.abs(lb)
    Delta = np.where(low[:, None, None] > 0, Qb / np.where(low > 0, lb, 1.0)[:, None, None], 0.0)
    return low, Delta, Qb


def _refine_Q(M, bs: BlockStructure, Q, sweeps: int):
    """Fixed-point refinement from exact eigenvectors: given Q, realign each block of Q with the
    dominant right/left eigenvectors of ``Q M`` (first-order ascent of |λ|).  A sweep is kept only
    where it increases ρ(QM), so the bound never decreases; frequencies that stall drop out."""
    rs, cs = bs.row_slices, bs.col_slices
    Q = Q.copy()
    act = np.arange(M.shape[0])
    lam, V = np.linalg.eig(Q @ M)
    cur = np.max(np.abs(lam), axis=-1)
    for _ in range(sweeps):
        if act.size == 0:
            break
        Ma, la, Va = M[act], lam, V
        na = act.size
        k = np.argmax(np.abs(la), axis=-1)
        l0 = la[np.arange(na), k]
        x = Va[np.arange(na), :, k]
        try:
            W = np.linalg.inv(Va)
        except np.linalg.LinAlgError:
            break
        y = np.conj(W[np.arange(na), k, :])  # left eigenvector: y^H = row k of V^{-1}, y^H x = 1
        b = np.einsum("fcr,fr->fc", Ma, x)
        cfac = np.conj(l0)  # (y^H x = 1)
        Qn = np.zeros((na,) + Q.shape[1:], complex)
        for blk, r, c in zip(bs, rs, cs):
            yi, bi = y[:, r], b[:, c]
            if blk.is_full:
                ph = np.exp(-1j * np.angle(cfac))
                Qn[:, r, c] = ph[:, None, None] * _normalise(yi)[:, :, None] * np.conj(_normalise(bi))[:, None, :]
            else:
                ip = cfac * np.sum(np.conj(yi) * bi, -1)
                ph = np.where(np.abs(ip) > 0, np.conj(ip) / np.maximum(np.abs(ip), 1e-300), 1.0)
                Qn[:, r, c] = ph[:, None, None] * np.eye(blk.rows)
        lamn, Vn = np.linalg.eig(Qn @ Ma)
        new = np.max(np.abs(lamn), axis=-1)
        acc = new > cur[act] * (1 + 1e-15)
        Q[act[acc]] = Qn[acc]
        cur[act[acc]] = new[acc]
        act, lam, V = act[acc], lamn[acc], Vn[acc]
    return Q


def _lower_complex(M, bs: BlockStructure, rng, restarts: int = 6, iters: int = 150, neighbours: bool = True,
                   sweeps: int = 30):
    """Complex-structure lower bound with its certificate Δ (see module docstring)."""
    Q, _ = _power_Q(M, bs, rng, restarts, iters)
    low, Delta, Qb = _best_from_Q(M, Q)
    # warm start across frequencies: each frequency also tries its neighbours' best Q
    nf = M.shape[0]
    if nf > 1 and neighbours:
        cand = np.stack([Qb, np.roll(Qb, 1, 0), np.roll(Qb, -1, 0)], axis=1)
        low2, Delta2, Qb2 = _best_from_Q(M, cand)
        better = low2 > low
        low = np.where(better, low2, low)
        Qb = np.where(better[:, None, None], Qb2, Qb)
    if sweeps:
        Qb = _refine_Q(M, bs, Qb, sweeps=sweeps)
    low, Delta, Qb = _best_from_Q(M, Qb[:, None])
    return low, Delta


def _lower_real_pairs(M, bs, ridx, rows_r, cols_r, rng, best_low, best_D, n_cand):
    """Purely real scalar structures (1×1 blocks): with all but two δ's fixed, ``det(I − MΔ)`` is
    bilinear, ``a + b δ_i + c δ_j + d δ_i δ_j``; it vanishes for real δ's where
    ``Im[(a + b δ_i) conj(c + d δ_i)] = 0`` (a real quadratic in δ_i) and then
    ``δ_j = −(a + b δ_i)/(c + d δ_i)``.  Random pairs and random fixed values are tried; each root
    is an exact destabilising real Δ, so the bound is ``1/max|δ|``."""
    nf = M.shape[0]
    nR = len(ridx)
    In = np.eye(bs.n_cols)
    scale = np.where(best_low > 0, 1.0 / np.maximum(best_low, 1e-300),
                     1.0 / (np.linalg.norm(M, ord=2, axis=(1, 2)) + 1e-300))
    for trial in range(n_cand):
        i, j = rng.choice(nR, size=2, replace=False)
        rest = rng.uniform(-1, 1, size=(nf, nR)) * scale[:, None] * (0.0 if trial == 0 else 1.0)
        corners = {}
        for (u, v) in ((0, 0), (1, 0), (0, 1), (1, 1)):
            dv = rest.copy()
            dv[:, i], dv[:, j] = u, v
            D = np.zeros((nf, bs.n_rows, bs.n_cols))
            D[:, rows_r, cols_r] = dv
            corners[(u, v)] = np.linalg.det(In - M @ D)
        a = corners[(0, 0)]
        b = corners[(1, 0)] - a
        c = corners[(0, 1)] - a
        d = corners[(1, 1)] - corners[(1, 0)] - corners[(0, 1)] + a
        q2 = np.imag(b * np.conj(d))
        q1 = np.imag(a * np.conj(d)) + np.imag(b * np.conj(c))
        q0 = np.imag(a * np.conj(c))
        disc = q1 ** 2 - 4 * q2 * q0
        with np.errstate(all="ignore"):
            sq = np.sqrt(np.maximum(disc, 0.0))
            roots = np.stack([(-q1 + sq) / (2 * q2), (-q1 - sq) / (2 * q2),
                              np.where(np.abs(q2) < 1e-300, -q0 / q1, np.nan)], axis=1)
        for k in range(roots.shape[1]):
            di = roots[:, k]
            with np.errstate(all="ignore"):
                dj = -(a + b * di) / (c + d * di)
            valid = (disc >= 0) & np.isfinite(di) & np.isfinite(dj) & (np.abs(np.imag(dj)) <= 1e-9 * (1 + np.abs(dj)))
            dv = rest.copy()
            dv[:, i] = np.where(valid, di, 0.0)
            dv[:, j] = np.where(valid, np.real(dj), 0.0)
            mx = np.max(np.abs(dv), axis=1)
            val = np.where(valid & (mx > 0), 1.0 / np.maximum(mx, 1e-300), 0.0)
            better = val > best_low
            if np.any(better):
                D = np.zeros((int(better.sum()), bs.n_rows, bs.n_cols), complex)
                D[:, rows_r, cols_r] = dv[better]
                best_D[better] = D
                best_low = np.where(better, val, best_low)
    return best_low, best_D


def _lower_mixed(M, bs: BlockStructure, rng, n_dirs: int = 16, n_radii: int = 6):
    """Mixed real/complex lower bound: ``Δ = diag(δ-part, Δ_c)``.

    For a real part ``δ`` (fixed), ``det(I − MΔ) = det(I − M_rr δ) det(I − M_c(δ) Δ_c)`` with the
    reduced matrix ``M_c(δ) = M_cc + M_cr δ (I − M_rr δ)⁻¹ M_rc``; the complex part is solved by the
    power iteration on ``M_c(δ)`` and the candidate's bound is ``1/max(|δ|_∞, 1/μ_c)``.  The real
    part is searched over random directions and radii (plus δ = 0), then refined locally.  With no
    complex block, real eigenvalues of ``Q M`` for real diagonal sign patterns ``Q`` are used.
    """
    nf = M.shape[0]
    ridx = [i for i, b in enumerate(bs) if b.kind == "real"]
    cidx = [i for i, b in enumerate(bs) if b.kind != "real"]
    rs, cs = bs.row_slices, bs.col_slices
    rows_r = np.concatenate([np.arange(rs[i].start, rs[i].stop) for i in ridx])
    cols_r = np.concatenate([np.arange(cs[i].start, cs[i].stop) for i in ridx])
    nR = len(ridx)
    # expand per-real-block scalars to the diagonal of δ (n_rr entries)
    expand = np.concatenate([np.full(bs.blocks[i].rows, k) for k, i in enumerate(ridx)])
    best_low = np.zeros(nf)
    best_D = np.zeros((nf, bs.n_rows, bs.n_cols), complex)

    if not cidx:
        # purely real: candidates Q = diag(s), s in [-1, 1]^nR (vertices + random); a real eigenvalue
        # λ of Q M gives the real Δ = Q/λ.
        nv = min(2 ** nR, 64)
        S = rng.choice([-1.0, 1.0], size=(nv, nR))
        S = np.vstack([S, rng.uniform(-1, 1, size=(n_dirs, nR))])
        for s in S:
            Q = np.zeros((bs.n_rows, bs.n_cols))
            Q[rows_r, cols_r] = s[expand]
            lam = np.linalg.eigvals(Q[None] @ M)
            real = np.abs(lam.imag) <= 1e-10 * np.maximum(np.abs(lam), 1e-300)
            mag = np.where(real, np.abs(lam.real), 0.0)
            k = np.argmax(mag, axis=1)
            val = mag[np.arange(nf), k]
            lr = lam[np.arange(nf), k].real
            better = val > best_low
            best_low = np.where(better, val, best_low)
            best_D[better] = Q[None] / lr[better, None, None]
        if nR >= 2 and all(bs.blocks[i].rows == 1 for i in ridx):
            best_low, best_D = _lower_real_pairs(M, bs, ridx, rows_r, cols_r, rng, best_low, best_D, n_dirs)
        return best_low, best_D

    rows_c = np.concatenate([np.arange(rs[i].start, rs[i].stop) for i in cidx])
    cols_c = np.concatenate([np.arange(cs[i].start, cs[i].stop) for i in cidx])
    bsc = BlockStructure(tuple(bs.blocks[i] for i in cidx))
    # M is n_cols x n_rows: its rows follow Δ's columns
    Mrr = M[:, cols_r][:, :, rows_r]
    Mrc = M[:, cols_r][:, :, rows_c]
    Mcr = M[:, cols_c][:, :, rows_r]
    Mcc = M[:, cols_c][:, :, rows_c]
    nrr = rows_r.size

    def evaluate(dvec, iters=25, sweeps=0):
        """dvec: (nf, C, nR) candidate real-block values -> best (lower, Delta, dvec) per frequency."""
        C = dvec.shape[1]
        dd = dvec[..., expand].reshape(nf * C, nrr)
        Dr = dd[:, :, None] * np.eye(nrr)
        rep = lambda X: np.repeat(X, C, axis=0)
        Ir = np.eye(nrr) - rep(Mrr) @ Dr
        okr = np.linalg.cond(Ir) < 1e10
        Ir = np.where(okr[:, None, None], Ir, np.eye(nrr))
        Mc = rep(Mcc) + rep(Mcr) @ Dr @ np.linalg.solve(Ir, rep(Mrc))
        lc, Dc = _lower_complex(Mc, bsc, rng, restarts=2, iters=iters, neighbours=False, sweeps=sweeps)
        dmax = np.max(np.abs(dd), axis=1)
        inv = np.maximum(dmax, np.where(lc > 0, 1.0 / np.maximum(lc, 1e-300), np.inf))
        low = np.where(okr & np.isfinite(inv) & (inv > 0), 1.0 / inv, 0.0).reshape(nf, C)
        k = np.argmax(low, axis=1)
        sel = np.arange(nf) * C + k
        Delta = np.zeros((nf, bs.n_rows, bs.n_cols), complex)
        Delta[:, rows_r[:, None], cols_r[None, :]] = Dr[sel]
        Delta[:, rows_c[:, None], cols_c[None, :]] = Dc[sel]
        lowb = low[np.arange(nf), k]
        Delta = np.where((lowb > 0)[:, None, None], Delta, 0.0)
        return lowb, Delta, dvec[np.arange(nf), k]

    best_low, best_D, _ = evaluate(np.zeros((nf, 1, nR)))
    best_dir = np.zeros((nf, nR))
    scale = np.where(best_low > 0, best_low, np.linalg.norm(M, ord=2, axis=(1, 2)) + 1e-300)
    radii = np.linspace(1.0 / n_radii, 1.0, n_radii)

    def take(res, best_low, best_D, best_dir):
        low, D, d = res
        better = low > best_low
        best_D = np.where(better[:, None, None], D, best_D)
        best_dir = np.where(better[:, None], d, best_dir)
        return np.where(better, low, best_low), best_D, best_dir, better

    s = rng.uniform(-1, 1, size=(nf, n_dirs, nR))
    # half of the entries on the vertices ±1, where real-μ worst cases often sit
    s = np.where(rng.random((nf, n_dirs, nR)) < 0.5, np.sign(s), s)
    s /= np.maximum(np.max(np.abs(s), axis=2, keepdims=True), 1e-300)
    cand = (s[:, :, None, :] * radii[None, None, :, None]).reshape(nf, n_dirs * n_radii, nR) / scale[:, None, None]
    best_low, best_D, best_dir, _ = take(evaluate(cand), best_low, best_D, best_dir)
    # local refinement around the best real part
    step = 0.2 / scale
    for _ in range(8):
        cand = best_dir[:, None, :] + step[:, None, None] * rng.standard_normal((nf, 8, nR))
        best_low, best_D, best_dir, better = take(evaluate(cand), best_low, best_D, best_dir)
        step = np.where(better, step, 0.6 * step)
    # the complex part of the best candidate solved accurately
    best_low, best_D, best_dir, _ = take(evaluate(best_dir[:, None, :], iters=150, sweeps=30), best_low, best_D, best_dir)
    return best_low, best_D


# --------------------------------------------------------------------------------------------
# Results and certificate
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _FrequencyBounds:
    """Upper/lower bounds per frequency with their scalings and worst-case Δ (the fields shared by
    :class:`MuBounds` and :class:`SkewedMu`); the peaks are derived from ``upper``/``lower``."""

    omega: np.ndarray | None
    upper: np.ndarray
    lower: np.ndarray
    D_left: np.ndarray
    D_right: np.ndarray
    G: np.ndarray | None
    Delta: np.ndarray
    method: str
    seconds: float
    certificate: Certificate
    blocks: BlockStructure

    @property
    def peak_index(self) -> int:
        """Index of the largest upper bound on the grid."""
        return int(np.argmax(self.upper))

    @property
    def peak_upper(self) -> float:
        return float(self.upper[self.peak_index])

    @property
    def peak_lower(self) -> float:
        return float(np.max(self.lower))

    @property
    def peak_omega(self) -> float | None:
        """Frequency (rad/s) of ``peak_upper``; ``None`` without an ``omega``."""
        return None if self.omega is None else float(self.omega[self.peak_index])


@dataclass(frozen=True)
class MuBounds(_FrequencyBounds):
    """μ bounds per frequency with their evidence.

    ``upper`` / ``lower``: (n_freq,).  ``D_left`` (n_freq, n_cols, n_cols), ``D_right`` (n_freq,
    n_rows, n_rows): the scalings of the upper bound, ``σ̄(D_left M D_right⁻¹) = upper`` for complex
    structures; ``G`` (n_freq, n_rows, n_cols) for structures with real blocks (the D-G bound, see
    :func:`upper_bound_value`), else ``None``.  ``d`` (n_freq, n_blocks): the scalar scaling of
    each full block (for a repeated block ``det(D_i)^{1/n}``), normalised so the last block's is 1.
    ``Delta`` (n_freq, n_rows, n_cols): the structured perturbation of the lower bound,
    ``det(I − M Δ) = 0`` and ``σ̄(Δ) = 1/lower`` (zero where ``lower == 0``).  Peaks
    (``peak_upper``, ``peak_lower``, ``peak_omega``, ``peak_index``) are over the frequency grid.
    ``status`` is "ok" or says which frequencies the optimiser did not converge at (the bounds are
    valid regardless).
    """

    d: np.ndarray
    status: str = "ok"
    details: dict = field(default_factory=dict)


def _structure_residual(Delta: np.ndarray, bs: BlockStructure) -> float:
    """Largest relative deviation of ``Delta`` from the block structure (off-block entries,
    non-scalar repeated blocks, imaginary parts of real blocks)."""
    nrm = np.maximum(np.linalg.norm(Delta, axis=(1, 2)), 1e-300)
    mask = np.zeros(Delta.shape[1:], bool)
    res = np.zeros(Delta.shape[0])
    for b, r, c in zip(bs, bs.row_slices, bs.col_slices):
        mask[r, c] = True
        blk = Delta[:, r, c]
        if b.kind != "complex":
            sc = np.trace(blk, axis1=1, axis2=2) / b.rows
            dev = np.linalg.norm(blk - sc[:, None, None] * np.eye(b.rows), axis=(1, 2))
            res = np.maximum(res, dev / nrm)
            if b.kind == "real":
                res = np.maximum(res, np.abs(sc.imag) / nrm)
    off = np.linalg.norm(np.where(mask[None], 0.0, Delta), axis=(1, 2))
    return float(np.max(np.maximum(res, off / nrm)))


def _scaling_residual(D: np.ndarray, bs: BlockStructure, side: str) -> float:
    """Deviation of a returned scaling from the commuting structure (and from Hermitian PD)."""
    nrm = np.maximum(np.linalg.norm(D, axis=(1, 2)), 1e-300)
    mask = np.zeros(D.shape[1:], bool)
    res = np.zeros(D.shape[0])
    for b, sl in zip(bs, bs.col_slices if side == "l" else bs.row_slices):
        mask[sl, sl] = True
        blk = D[:, sl, sl]
        if b.is_full:
            sc = np.trace(blk, axis1=1, axis2=2) / blk.shape[1]
            res = np.maximum(res, np.linalg.norm(blk - sc[:, None, None] * np.eye(blk.shape[1]), axis=(1, 2)) / nrm)
        else:
            res = np.maximum(res, np.linalg.norm(blk - np.conj(np.swapaxes(blk, 1, 2)), axis=(1, 2)) / nrm)
    off = np.linalg.norm(np.where(mask[None], 0.0, D), axis=(1, 2))
    res = np.maximum(res, off / nrm)
    return float(np.max(res))


def mu_certificate(M, bs: BlockStructure, upper, lower, D_left, D_right, G, Delta,
                   tol: float = 1e-8) -> Certificate:
    """Independent checks of μ bounds (used by :func:`mu_bounds`; public so a user can re-check).

    * ``lower <= upper``: ``lower ≤ upper (1 + tol)`` at every frequency;
    * ``upper re-evaluated``: :func:`upper_bound_value` from the returned scalings is
      ``≤ upper (1 + tol)`` (the scalings really prove the bound);
    * ``scalings structured``: ``D`` commutes with Δ (``d_i I`` / Hermitian blocks), PD;
    * ``Delta singular``: ``σ_min(I − M Δ) / (1 + σ̄(M) σ̄(Δ)) ≤ tol`` where ``lower > 0``;
    * ``Delta norm``: ``|σ̄(Δ) · lower − 1| ≤ tol`` where ``lower > 0``;
    * ``Delta structured``: Δ has the block structure (relative deviation ≤ 1e-10).
    """
    checks = []
    ratio = np.where(upper > 0, lower / np.where(upper > 0, upper, 1.0), np.where(lower > 0, np.inf, 0.0))
    r = float(np.max(ratio))
    checks.append(Check("lower <= upper", r <= 1 + tol, r, 1 + tol, "max lower/upper"))
    reval = upper_bound_value(M, D_left, D_right, G)
    rr = np.where(upper > 0, reval / np.where(upper > 0, upper, 1.0), np.where(reval > 0, np.inf, 1.0))
    worst = float(np.max(rr))
    checks.append(Check("upper re-evaluated", worst <= 1 + tol, worst, 1 + tol,
                        "max (bound from the returned D, G) / upper"))
    sres = max(_scaling_residual(D_left, bs, "l"), _scaling_residual(D_right, bs, "r"))
    eigmin = min(float(np.min(np.linalg.eigvalsh(0.5 * (X + np.conj(np.swapaxes(X, 1, 2)))))) for X in (D_left, D_right))
    checks.append(Check("scalings structured", sres <= 1e-10 and eigmin > 0, sres, 1e-10,
                        f"min eigenvalue of D = {eigmin:.3g}"))
    pos = lower > 0
    if np.any(pos):
        Mp, Dp = M[pos], Delta[pos]
        Ic = np.eye(M.shape[1])
        smin = np.linalg.svd(Ic - Mp @ Dp, compute_uv=False)[:, -1]
        sD = np.linalg.svd(Dp, compute_uv=False)[:, 0]
        sM = np.linalg.svd(Mp, compute_uv=False)[:, 0]
        sing = float(np.max(smin / (1 + sM * sD)))
        nerr = float(np.max(np.abs(sD * lower[pos] - 1)))
        checks.append(Check("Delta singular", sing <= tol, sing, tol, "max σ_min(I − MΔ)/(1+σ̄(M)σ̄(Δ))"))
        checks.append(Check("Delta norm", nerr <= tol, nerr, tol, "max |σ̄(Δ)·lower − 1|"))
        st = _structure_residual(Dp, bs)
        checks.append(Check("Delta structured", st <= 1e-10, st, 1e-10, "relative deviation from the block structure"))
    else:
        checks.append(Check("Delta singular", True, 0.0, tol, "lower bound is 0 at every frequency (trivially valid)"))
    return Certificate(tuple(checks))


def _d_from_scalings(D_left, bs: BlockStructure):
    nf = D_left.shape[0]
    d = np.zeros((nf, len(bs)))
    for i, (b, sl) in enumerate(zip(bs, bs.col_slices)):
        blk = D_left[:, sl, sl]
        if b.is_full:
            d[:, i] = np.real(blk[:, 0, 0])
        else:
            w = np.linalg.eigvalsh(blk)
            d[:, i] = np.exp(np.mean(np.log(np.maximum(w, 1e-300)), axis=1))
    return d


def _normalise_scalings(D_left, D_right, G, bs):
    """Divide by the last block's scalar so that ``d[:, -1] == 1`` (X and G scale by its square)."""
    d = _d_from_scalings(D_left, bs)
    c = d[:, -1]
    c = np.where(c > 0, c, 1.0)
    D_left = D_left / c[:, None, None]
    D_right = D_right / c[:, None, None]
    if G is not None:
        G = G / (c ** 2)[:, None, None]
    return D_left, D_right, G, d / c[:, None]


# --------------------------------------------------------------------------------------------
# Public entry point
# --------------------------------------------------------------------------------------------


def _diag_to_mats(x, bs):
    dl, dr = _diag_scalings(x, bs)
    return (dl[:, :, None] * np.eye(bs.n_cols)).astype(complex), (dr[:, :, None] * np.eye(bs.n_rows)).astype(complex)


def _scalar_only(bs: BlockStructure) -> bool:
    """True when every scalar block is 1×1, so a diagonal D (and a diagonal G) is the full
    commuting set and the vectorised fast methods need no LMI."""
    return all(b.is_full or b.rows == 1 for b in bs)


def _compute_lower(Mf, bs, rng, restarts, iters):
    if bs.has_real:
        return _lower_mixed(Mf, bs, rng)
    return _lower_complex(Mf, bs, rng, restarts=restarts, iters=iters)


def mu_bounds(M, blocks, method: str = "fast", omega=None, lower: bool = True, solver: str | None = None,
              rng=None, restarts: int = 6, iters: int = 150, rtol: float = 1e-8, max_solves: int = 80,
              tol: float = 1e-8) -> MuBounds:
    """Upper and lower bounds of the structured singular value μ_Δ(M) per frequency.

    Parameters
    ----------
    M : array ``(n_freq, n_cols, n_rows)`` (or 2-D for one frequency), or a stable
        ``control.StateSpace`` / ``TransferFunction`` evaluated on ``omega`` (rad/s) by
        :func:`synthesis.lti.freqresp`.
    blocks : :class:`BlockStructure` or a list for :meth:`BlockStructure.from_list`.
    method : ``"fast"`` | ``"lmi"`` | ``"slicot"`` (see the module docstring).
    lower : compute the lower bound (power iteration); if False ``lower`` is zeros.
    solver : cvxpy solver for ``"lmi"`` (default Clarabel).
    rng : ``numpy.random.Generator`` or seed (default seed 0) for the power-iteration starts.
    rtol, max_solves : relative bracket width and SDP budget of the LMI bisection per frequency.
    tol : tolerance of the certificate checks.

    Returns
    -------
    :class:`MuBounds`; its ``certificate`` re-checks everything independently of the optimiser.

    Raises
    ------
    ValueError : unknown method, block sizes that do not match ``M``, NaN/inf in ``M``, a system
        without ``omega``, an unstable system (the unstable poles are named), a structure
        ``"slicot"`` cannot express (non-square blocks, repeated scalars).
    """
    t0 = time.perf_counter()
    bs = _as_structure(blocks)
    if method not in ("fast", "lmi", "slicot"):
        raise ValueError(f"unknown method {method!r}; use 'fast', 'lmi' or 'slicot'")
    Mf, om = _frequency_data(M, bs, omega)
    if method == "slicot" and Mf.shape[1] != Mf.shape[2]:
        raise ValueError(f"method='slicot' needs a square M, got {Mf.shape[1]}x{Mf.shape[2]}")
    if method == "slicot":
        _upper_slicot(Mf[:1], bs)  # validates the structure before any other work
    gen = _default_rng(rng)
    nf = Mf.shape[0]
    details: dict = {}
    if lower:
        low, Delta = _compute_lower(Mf, bs, gen, restarts, iters)
    else:
        low, Delta = np.zeros(nf), np.zeros((nf, bs.n_rows, bs.n_cols), complex)
    status = "ok"
    G = None
    if method == "fast":
        up, x = _upper_fast_diag(Mf, bs, lower_hint=low)
        if _scalar_only(bs) and not bs.has_real:
            D_left, D_right = _diag_to_mats(x, bs)
            details["polish"] = "none (diagonal D is exact for full complex blocks)"
        elif _scalar_only(bs):
            up, x, G = _upper_fast_dg_multistart(Mf, bs, x, low)
            D_left, D_right = _diag_to_mats(x, bs)
            details["polish"] = "none (vectorised D-G Newton homotopy for 1x1 real scalars)"
        else:
            # repeated scalars need a full Hermitian D block and real blocks a G: LMI polish,
            # started from the diagonal-D optimum (a valid upper bracket).
            bracket = low if lower else _compute_lower(Mf, bs, _default_rng(0), 2, 50)[0]
            up2, Dl2, Dr2, G2, nsol, ok = _upper_lmi(Mf, bs, bracket, solver or "CLARABEL", rtol, max_solves, x0=x)
            D_left, D_right = _diag_to_mats(x, bs)
            use = up2 <= up
            up = np.where(use, up2, up)
            D_left = np.where(use[:, None, None], Dl2, D_left)
            D_right = np.where(use[:, None, None], Dr2, D_right)
            if bs.has_real:
                G = np.where(use[:, None, None], G2, 0.0)
            details["polish"] = f"LMI at every frequency ({nsol} SDP solves)"
            if not np.all(ok):
                status = f"LMI polish did not converge at {int(np.sum(~ok))} frequencies"
    elif method == "lmi":
        # the bisection bracket needs a lower end; without a reported lower bound use a quick one
        bracket = low if lower else _compute_lower(Mf, bs, _default_rng(0), 2, 50)[0]
        up, D_left, D_right, G, nsol, ok = _upper_lmi(Mf, bs, bracket, solver or "CLARABEL", rtol, max_solves)
        details["sdp_solves"] = nsol
        if not np.all(ok):
            status = f"LMI bisection did not converge at {int(np.sum(~ok))} frequencies"
    else:
        up, D_left, D_right, G = _upper_slicot(Mf, bs)
    D_left, D_right, G, d = _normalise_scalings(D_left, D_right, G, bs)
    # the bound reported is the one the scalings certify: never smaller than their re-evaluation
    reval = upper_bound_value(Mf, D_left, D_right, G)
    if method == "slicot":
        details["slicot_vs_reevaluated"] = float(np.max(np.abs(reval - up) / np.maximum(up, 1e-300)))
    up = np.maximum(up, reval)
    cert = mu_certificate(Mf, bs, up, low, D_left, D_right, G, Delta, tol)
    return MuBounds(
        omega=om, upper=up, lower=low, D_left=D_left, D_right=D_right, d=d, G=G, Delta=Delta, method=method,
        seconds=time.perf_counter() - t0, certificate=cert, blocks=bs, status=status, details=details,
    )


# --------------------------------------------------------------------------------------------
# Skewed μ (Oomen et al. 2014, eq. (32))
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SkewedMu(_FrequencyBounds):
    """Skewed μ per frequency: the worst-case gain of the performance channel with the other
    blocks' size fixed at 1 (Oomen et al. 2014, eq. (32)).

    ``upper`` / ``lower`` (n_freq,): ``lower ≤ μ_s ≤ upper``; ``inf`` where robust stability of
    the non-performance blocks is not proven (upper) or is disproved (lower).  ``D_left``,
    ``D_right``, ``G``: scalings proving ``μ_upper(S_α M) ≤ 1`` at ``α = upper`` (``S_α`` divides
    the performance rows of M by α).  ``Delta`` (n_freq, n_rows, n_cols): ``det(I − M Δ) = 0``
    with every non-performance block of norm ≤ 1 and ``lower = 1/σ̄(Δ_perf)``.
    """


def _scale_perf(M, bs, alpha):
    cs = bs.col_slices[bs.performance_index]
    Ms = M.copy()
    Ms[:, cs, :] = Ms[:, cs, :] / alpha[:, None, None]
    return Ms


def skewed_mu(M, blocks, method: str = "fast", omega=None, lower: bool = True, solver: str | None = None,
              rng=None, rtol: float = 1e-7, tol: float = 1e-8) -> SkewedMu:
    """Skewed structured singular value (Oomen et al. 2014, eq. (32)) per frequency.

    With ``Δ = diag(Δ_u, Δ_p)`` (``Δ_p`` the block marked ``performance``), the main-loop theorem
    gives ``μ_Δ(S_α M) < 1  ⇔  μ_u(M_uu) < 1 and sup_{σ̄(Δ_u) ≤ 1} σ̄(F_u(M, Δ_u)) < α``, where
    ``S_α`` divides M's performance rows by α.  So

        μ_s(M) = sup_{σ̄(Δ_u) ≤ 1} σ̄(F_u(M, Δ_u)) = inf{ α > 0 : μ_Δ(S_α M) ≤ 1 },

    the worst-case performance gain at that frequency with the uncertainty size fixed at 1.
    ``upper`` bisects (in log α, vectorised over frequencies) on the μ upper bound of ``method``:
    the returned value ``α`` has ``μ_upper(S_α M) ≤ 1`` proven by the returned scalings.  ``lower``
    bisects on the μ lower bound; a Δ with ``det(I − S_α M Δ) = 0`` and ``σ̄(Δ) ≤ 1`` gives
    ``Δ' = diag(Δ_u, Δ_p/α)`` destabilising M with ``σ̄(Δ_u) ≤ 1``, so ``μ_s ≥ 1/σ̄(Δ_p/α)``.
    Relative accuracy of the bisection: ``rtol``.

    Raises ``ValueError`` as :func:`mu_bounds`, and when no block is marked ``performance``.
    """
    t0 = time.perf_counter()
    bs = _as_structure(blocks)
    pidx = bs.performance_index
    if pidx is None:
        raise ValueError("skewed_mu needs a performance block: build the structure with "
                         "BlockStructure.from_list(..., performance=index)")
    if len(bs) < 2:
        raise ValueError("skewed_mu needs at least one uncertainty block besides the performance block")
    if method not in ("fast", "lmi", "slicot"):
        raise ValueError(f"unknown method {method!r}; use 'fast', 'lmi' or 'slicot'")
    Mf, om = _frequency_data(M, bs, omega)
    gen = _default_rng(rng)
    nf = Mf.shape[0]

    def up_at(alpha, idx):
        Ms = _scale_perf(Mf[idx], bs, alpha)
        if method == "fast" and _scalar_only(bs):
            # the bisection only needs the values; the final α is re-certified through mu_bounds
            u, x = _upper_fast_diag(Ms, bs)
            if bs.has_real:
                u = _upper_fast_dg_multistart(Ms, bs, x, None)[0]
            return u, None
        r = mu_bounds(Ms, bs, method=method, lower=False, solver=solver)
        return r.upper, r

    # bracket: grow α until μ_upper(S_α M) ≤ 1 (impossible where RS is not proven)
    smax = np.linalg.svd(Mf, compute_uv=False)[:, 0]
    hi = np.maximum(smax, 1e-12) * 2.0
    ok = np.zeros(nf, bool)
    for _ in range(40):
        idx = np.nonzero(~ok)[0]
        if idx.size == 0:
            break
        u, _ = up_at(hi[idx], idx)
        good = u <= 1.0
        ok[idx[good]] = True
        hi[idx[~good]] *= 4.0
    lo = hi / 4.0
    # shrink lo until μ_upper > 1 (or α is negligible)
    low_ok = np.zeros(nf, bool)
    for _ in range(60):
        idx = np.nonzero(ok & ~low_ok)[0]
        if idx.size == 0:
            break
        u, _ = up_at(lo[idx], idx)
        above = u > 1.0
        low_ok[idx[above]] = True
        shrink = idx[~above]
        hi[shrink] = lo[shrink]
        lo[shrink] /= 4.0
        tiny = lo < 1e-14 * np.maximum(smax, 1e-300)
        low_ok |= tiny & ok
    for _ in range(200):
        idx = np.nonzero(ok & (hi / lo - 1 > rtol))[0]
        if idx.size == 0:
            break
        mid = np.sqrt(lo[idx] * hi[idx])
        u, _ = up_at(mid, idx)
        good = u <= 1.0
        hi[idx[good]] = mid[good]
        lo[idx[~good]] = mid[~good]
    upper = np.where(ok, hi, np.inf)
    alpha_cert = np.where(ok, hi, 1.0)
    final = mu_bounds(_scale_perf(Mf, bs, alpha_cert), bs, method=method, lower=False, solver=solver)
    D_left, D_right, G = final.D_left, final.D_right, final.G

    # lower bound: largest α with μ_lower(S_α M) >= 1, with the Δ it certifies
    lower_s = np.zeros(nf)
    Delta = np.zeros((nf, bs.n_rows, bs.n_cols), complex)
    rs_p, cs_p = bs.row_slices[pidx], bs.col_slices[pidx]
    unc = np.ones(bs.n_rows, bool)
    unc[rs_p] = False

    def low_at(alpha, idx):
        Ms = _scale_perf(Mf[idx], bs, alpha)
        return _compute_lower(Ms, bs, gen, 6, 150)

    def record(alpha, idx, lvals, Dl):
        nonlocal lower_s, Delta
        valid = lvals >= 1.0
        if not np.any(valid):
            return valid
        D = Dl[valid].copy()
        D[:, :, cs_p] /= alpha[valid][:, None, None]  # Δ' = Δ S_α
        Du = D[:, unc][:, :, np.r_[0:cs_p.start, cs_p.stop:bs.n_cols]]
        nu = np.linalg.svd(Du, compute_uv=False)[:, 0] if Du.size else np.zeros(D.shape[0])
        npf = np.linalg.svd(D[:, rs_p, cs_p], compute_uv=False)[:, 0]
        val = np.where((nu <= 1 + 1e-12) & (npf > 0), 1.0 / np.maximum(npf, 1e-300), 0.0)
        ii = idx[valid]
        better = val > lower_s[ii]
        lower_s[ii[better]] = val[better]
        Delta[ii[better]] = D[better]
        return valid

    if lower:
        # robust stability lost (μ_lower of the uncertainty part ≥ 1) means μ_s = ∞
        bsu = BlockStructure(tuple(b for i, b in enumerate(bs) if i != pidx))
        rows_u = np.nonzero(unc)[0]
        cols_u = np.r_[0:cs_p.start, cs_p.stop:bs.n_cols]
        lu, Du = _compute_lower(Mf[:, cols_u][:, :, rows_u], bsu, gen, 6, 150)
        lost = lu >= 1.0
        if np.any(lost):
            Dfull = np.zeros((int(lost.sum()), bs.n_rows, bs.n_cols), complex)
            Dfull[:, rows_u[:, None], cols_u[None, :]] = Du[lost]
            Delta[lost] = Dfull
            lower_s[lost] = np.inf
        a_hi = np.where(np.isfinite(upper), upper, hi) * (1 + 1e-6)
        a_lo = np.zeros(nf)
        active = ~lost
        idx = np.nonzero(active)[0]
        if idx.size:
            lv, Dl = low_at(a_hi[idx], idx)
            v = record(a_hi[idx], idx, lv, Dl)
            a_lo[idx[v]] = a_hi[idx[v]]
            a_hi_b = a_hi.copy()
            # initial lower end of the bracket
            lo_b = np.where(a_lo > 0, a_lo, a_hi / 4.0)
            done = a_lo > 0
            for _ in range(40):
                ii = np.nonzero(active & ~done)[0]
                if ii.size == 0:
                    break
                lv, Dl = low_at(lo_b[ii], ii)
                v = record(lo_b[ii], ii, lv, Dl)
                done[ii[v]] = True
                a_hi_b[ii[~v]] = lo_b[ii[~v]]
                lo_b[ii[~v]] /= 4.0
                tiny = lo_b < 1e-14 * np.maximum(smax, 1e-300)
                done |= tiny
            for _ in range(200):
                ii = np.nonzero(active & done & (a_hi_b / np.maximum(lo_b, 1e-300) - 1 > rtol) & (lo_b > 0))[0]
                if ii.size == 0:
                    break
                mid = np.sqrt(lo_b[ii] * a_hi_b[ii])
                lv, Dl = low_at(mid, ii)
                v = record(mid, ii, lv, Dl)
                lo_b[ii[v]] = mid[v]
                a_hi_b[ii[~v]] = mid[~v]

    # certificate
    checks = []
    fin = np.isfinite(upper)
    r = float(np.max(np.where(fin, lower_s / np.where(fin, upper, 1.0), 0.0)))
    checks.append(Check("lower <= upper", r <= 1 + tol, r, 1 + tol))
    reval = upper_bound_value(_scale_perf(Mf, bs, alpha_cert), D_left, D_right, G)
    worst = float(np.max(np.where(fin, reval, 0.0)))
    checks.append(Check("upper certified", worst <= 1 + tol, worst, 1 + tol,
                        "max μ bound of S_α M re-evaluated from the scalings at α = upper"))
    pos = lower_s > 0
    if np.any(pos):
        Dp, Mp = Delta[pos], Mf[pos]
        smin = np.linalg.svd(np.eye(bs.n_cols) - Mp @ Dp, compute_uv=False)[:, -1]
        sD = np.linalg.svd(Dp, compute_uv=False)[:, 0]
        sM = np.linalg.svd(Mp, compute_uv=False)[:, 0]
        sing = float(np.max(smin / (1 + sM * sD)))
        checks.append(Check("Delta singular", sing <= tol, sing, tol, "σ_min(I − MΔ)/(1+σ̄(M)σ̄(Δ))"))
        cols_u = np.r_[0:cs_p.start, cs_p.stop:bs.n_cols]
        Du = Dp[:, unc][:, :, cols_u]
        nu = float(np.max(np.linalg.svd(Du, compute_uv=False)[:, 0])) if Du.size else 0.0
        checks.append(Check("Delta uncertainty <= 1", nu <= 1 + 1e-10, nu, 1 + 1e-10))
        npf = np.linalg.svd(Dp[:, rs_p, cs_p], compute_uv=False)[:, 0]
        lp = lower_s[pos]
        fl = np.isfinite(lp)
        err = float(np.max(np.abs(npf[fl] * lp[fl] - 1))) if np.any(fl) else 0.0
        checks.append(Check("lower = 1/σ̄(Delta_perf)", err <= tol, err, tol))
        st = _structure_residual(Dp, bs)
        checks.append(Check("Delta structured", st <= 1e-10, st, 1e-10))
    cert = Certificate(tuple(checks))
    return SkewedMu(
        omega=om, upper=upper, lower=lower_s, D_left=D_left, D_right=D_right, G=G, Delta=Delta, method=method,
        seconds=time.perf_counter() - t0, certificate=cert, blocks=bs,
    )
