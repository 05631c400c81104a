"""Reference synthesis problems with published or analytic optima (DESIGN.md "Reference values").

Each builder returns ``(P, nmeas, ncon)`` as a ``control.StateSpace`` generalized plant (the
distillation μ-problem also its ``BlockStructure``); the optimum it is known for is in the
docstring.  Tests and the ``compare-solvers`` case use them.
"""

from __future__ import annotations

import warnings

import control
import numpy as np

from .mu import BlockStructure

__all__ = [
    "mixed_sensitivity_sp",
    "scherer_example7",
    "additive_unstable",
    "fast_sampled_motion",
    "singular_d12",
    "weighted_sensitivity",
    "l1_reference",
    "random_plant",
    "DISTILLATION_G0",
    "distillation_plant",
    "distillation_inverse_controller",
    "acc_benchmark",
]


def mixed_sensitivity_sp() -> tuple[control.StateSpace, int, int]:
    """S&P mixed sensitivity: G = 200/((10s+1)(0.05s+1)²), W_P = (s/1.5 + 10)/(s + 1e-3), W_u = 1,
    outputs [W_P(r − Gu); u; r − Gu], inputs [r; u].  γ_opt = 1.3659 (S&P §2.8, Example 2.11)."""
    s = control.tf("s")
    G = 200 / ((10 * s + 1) * (0.05 * s + 1) ** 2)
    Wp = (s / 1.5 + 10) / (s + 10 * 1e-4)
    with warnings.catch_warnings():  # augw still calls the deprecated control.connect
        warnings.simplefilter("ignore", FutureWarning)
        P = control.augw(control.ss(G), control.ss(Wp), control.ss([], [], [], [[1.0]]))
    return control.ss(P.A, P.B, P.C, P.D), 1, 1


def scherer_example7(channel: str) -> tuple[control.StateSpace, int, int]:
    """Scherer, Gahinet & Chilali 1997, Example 7.  ``channel="h2"``: ‖T‖2,opt = 7.748350599360575;
    ``channel="hinf"``: γ_opt ≈ 9.5081."""
    A = np.array([[0.0, 10, 2], [-1, 1, 0], [0, 2, -5]])
    B1 = np.array([[1.0], [0], [1]])
    B2 = np.array([[0.0], [1], [0]])
    C2 = np.array([[0.0, 1, 0]])
    D21 = np.array([[2.0]])
    if channel == "h2":
        C1 = np.array([[0.0, 1, 0], [0, 0, 1], [0, 0, 0]])
        D12 = np.array([[0.0], [0], [1]])
    elif channel == "hinf":
        C1 = np.array([[1.0, 0, 0], [0, 0, 0]])
        D12 = np.array([[0.0], [1]])
    else:
        raise ValueError(f"channel must be 'h2' or 'hinf', got {channel!r}")
    nz = C1.shape[0]
    D = np.block([[np.zeros((nz, 1)), D12], [D21, np.zeros((1, 1))]])
    return control.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), D), 1, 1


def additive_unstable() -> tuple[control.StateSpace, int, int]:
    """Additive robust stabilisation of 1/(s−1): P11 = 0, P12 = P21 = 1, P22 = 1/(s−1).
    min ‖K(1 − P22 K)^{-1}‖∞ = 1/σ_min... = 2 (the Hankel-norm bound: 1/(stable-part gap) = 2)."""
    return control.ss([[1.0]], [[0.0, 1.0]], [[0.0], [1.0]], [[0.0, 1.0], [1.0, 0.0]]), 1, 1


def fast_sampled_motion(dt: float = 1 / 2500) -> tuple[control.StateSpace, int, int]:
    """A 2.5 kHz motion-control problem (poles within 1e-3 of z = 1): mass 1/(m s²) with a 5 Hz
    low-frequency shaping weight and control/noise weights, sampled by ZOH.

    Generalized plant: inputs [d (force disturbance); n (sensor noise); u], outputs
    [W_e · e; 0.01 u; y = x + 1e-3 n] with e = position; a regular problem (D12, D21 full rank).
    """
    m = 10.0
    s = control.tf("s")
    G = control.ss(1 / (m * s**2 + 2 * 0.7 * 2 * np.pi * 1.0 * m * s + m * (2 * np.pi * 0.5) ** 2))
    wb = 2 * np.pi * 5
    We = control.ss(1e5 * (s / (10 * wb) + 1) / (s / wb + 1e-2))
    # interconnection: x = G (d + u); e = x; y = x + 1e-3 n
    A = np.block([[G.A, np.zeros((G.nstates, We.nstates))], [We.B @ G.C, We.A]])
    Bd = np.vstack([G.B, np.zeros((We.nstates, 1))])
    Bn = np.zeros((A.shape[0], 1))
    Bu = Bd.copy()
    C1 = np.vstack([np.hstack([We.D @ G.C, We.C]), np.zeros((1, A.shape[0]))])
    C2 = np.hstack([G.C, np.zeros((1, We.nstates))])
    D = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.01], [0.0, 1e-3, 0.0]])
    Pc = control.ss(A, np.hstack([Bd, Bn, Bu]), np.vstack([C1, C2]), D)
    return control.c2d(Pc, dt, "zoh"), 1, 1


def weighted_sensitivity(P, W) -> tuple[control.StateSpace, int, int]:
    """SISO weighted-sensitivity problem: inputs ``[w, u]``, outputs ``[z, y]`` with
    ``z = W (w − P u)``, ``y = w − P u`` — about ``K0 = 0`` (stable ``P``) the Youla form is
    ``T_zw = W (1 − P Q)``.  ``P``, ``W``: SISO transfer functions with the same ``dt``."""
    P, W = control.tf(P), control.tf(W)
    WP = W * P
    tf = control.tf([[W.num[0][0], (-WP).num[0][0]], [[1.0], (-P).num[0][0]]],
                    [[W.den[0][0], WP.den[0][0]], [[1.0], P.den[0][0]]], P.dt)
    return control.ss(tf), 1, 1


def l1_reference() -> tuple[control.StateSpace, int, int]:
    """DESIGN.md's ℓ1 reference (:func:`weighted_sensitivity`): ``P(λ) = λ(1 − 2λ)/(1 − 0.5λ)``,
    ``W = 1/(1 − 0.9λ)``, ``λ = z⁻¹``, ``dt = 1``; ``min_Q ‖W(1 − PQ)‖₁ = 29/11``."""
    return weighted_sensitivity(control.tf([1.0, -2.0], [1.0, -0.5, 0.0], 1.0),
                                control.tf([1.0, 0.0], [1.0, -0.9], 1.0))


def singular_d12() -> tuple[control.StateSpace, int, int]:
    """A singular H∞ problem: the control is not penalised (D12 = 0), so SB10AD's (A2) fails.
    Plant 1/(s+1)(s+2) with z = [x1], w = disturbance at the input and sensor noise."""
    A = np.array([[-1.0, 1.0], [0.0, -2.0]])
    B1 = np.array([[0.0, 0.0], [1.0, 0.0]])
    B2 = np.array([[0.0], [1.0]])
    C1 = np.array([[1.0, 0.0]])
    C2 = np.array([[1.0, 0.0]])
    D = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    return control.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), D), 1, 1


def random_plant(n: int, rng: np.random.Generator, nw: int = 2, nz: int = 2, nu: int = 1, ny: int = 1,
                 dt: float = 0.0) -> tuple[control.StateSpace, int, int]:
    """A random regular generalized plant (D12 = [0; I], D21 = [0, I]; D11 = 0) with ``n`` states,
    stable and unstable modes mixed, for size sweeps and property tests."""
    if nz < nu + 0 or nw < ny:
        raise ValueError("need nz >= nu and nw >= ny for a regular plant")
    A = rng.standard_normal((n, n)) / np.sqrt(n)
    A = A - (np.max(np.linalg.eigvals(A).real) + 0.3 * rng.uniform(-1, 1)) * np.eye(n)
    B = rng.standard_normal((n, nw + nu))
    C = rng.standard_normal((nz + ny, n))
    D = np.zeros((nz + ny, nw + nu))
    D[nz - nu:nz, nw:] = np.eye(nu)
    D[nz:, nw - ny:nw] = np.eye(ny)
    P = control.ss(A, B, C, D)
    if dt > 0:
        P = control.c2d(P, dt, "zoh")
    return P, ny, nu


#: The steady-state gain of the LV distillation model, ``G(s) = G0 / (75 s + 1)``.
DISTILLATION_G0 = np.array([[87.8, -86.4], [108.2, -109.6]])


def distillation_plant() -> tuple[control.StateSpace, int, int, BlockStructure]:
    """The S&P distillation μ-problem as ``(P, nmeas, ncon, blocks)``.

    ``G = G0/(75s+1)``, input uncertainty ``G (I + W_I Δ_I)`` with ``W_I = (s+0.2)/(0.5s+1) I``
    and performance weight ``W_P = (0.5s+0.05)/(s+1e-6) I``.  Inputs ``[w_Δ (2); w (2); u (2)]``,
    outputs ``[z_Δ (2); z (2); v (2)]``::

        z_Δ = W_I u
        z   = W_P (G (u + w_Δ) + w)          (weighted control error, w the disturbance/reference)
        v   = −(G (u + w_Δ) + w)             (measurement for u = K v, i.e. negative feedback)

    so that ``N = F_l(P, K)`` has ``N11 = −W_I T_I``, ``N22 = W_P S`` (S&P eq. (8.32)).  Blocks
    ``[[1, 1], [1, 1], [2, 2]]``: two 1×1 complex input-uncertainty blocks and the 2×2 full
    performance block (last, marked ``performance=True``).  6 states.
    """
    G0 = DISTILLATION_G0
    I2, Z2 = np.eye(2), np.zeros((2, 2))
    # states: x_g (G, one per input channel), x_i (W_I), x_p (W_P)
    # G: x_g' = -x_g/75 + (u + w_Δ)/75,  y = G0 x_g
    # W_I = 2(s+0.2)/(s+2) = 2 - 3.6/(s+2):  x_i' = -2 x_i + u,  z_Δ = -3.6 x_i + 2 u
    # W_P = 0.5 + (0.05 - 0.5e-6)/(s+1e-6):  x_p' = -1e-6 x_p + e,  z = (0.05-0.5e-6) x_p + 0.5 e
    # with e = y + w = G0 x_g + w
    cp = 0.05 - 0.5e-6
    A = np.block([
        [-I2 / 75, Z2, Z2],
        [Z2, -2 * I2, Z2],
        [G0, Z2, -1e-6 * I2],
    ])
    B = np.block([
        [I2 / 75, Z2, I2 / 75],
        [Z2, Z2, I2],
        [Z2, I2, Z2],
    ])
    C = np.block([
        [Z2, -3.6 * I2, Z2],
        [0.5 * G0, Z2, cp * I2],
        [-G0, Z2, Z2],
    ])
    D = np.block([
        [Z2, Z2, 2 * I2],
        [Z2, 0.5 * I2, Z2],
        [Z2, -I2, Z2],
    ])
    P = control.ss(A, B, C, D)
    blocks = BlockStructure.from_list([[1, 1], [1, 1], [2, 2]], performance=-1)
    return P, 2, 2, blocks


def distillation_inverse_controller() -> control.StateSpace:
    """S&P's inverse-based controller ``K = 0.7 (75s+1)/(s+1e-5) · G0⁻¹`` (2 states).

    ``0.7(75s+1)/(s+1e-5) = 52.5 + 0.7(1 − 75e-5)/(s + 1e-5)``.
    """
    Gi = np.linalg.inv(DISTILLATION_G0)
    A = -1e-5 * np.eye(2)
    B = np.eye(2)
    C = 0.7 * (1 - 75e-5) * Gi
    D = 52.5 * Gi
    return control.ss(A, B, C, D)


def acc_benchmark(k_range: tuple[float, float] = (0.5, 2.0), w_perf: float = 1.0, perf_bandwidth: float = 0.1,
                  w_u: float = 0.1, w_n: float = 0.1) -> tuple[control.StateSpace, int, int, BlockStructure]:
    """The ACC two-mass–spring benchmark (Wie & Bernstein 1992) as a robust-performance μ-problem
    ``(P, nmeas, ncon, blocks)`` with a *real* uncertain spring.

    Unit masses, ``m₁ ẍ₁ = −k (x₁ − x₂) + u``, ``m₂ ẍ₂ = k (x₁ − x₂) + w`` (``w`` the disturbance on
    the second mass), ``y = x₂ + w_n n``; the stiffness ``k = k₀ + k_d δ``, ``δ ∈ [−1, 1]`` real,
    ``k₀``/``k_d`` the centre and half-width of ``k_range``.  Inputs ``[w_δ, w, n, u]``, outputs
    ``[z_δ, z_p, z_u, y]`` with ``z_δ = x₁ − x₂`` (``w_δ = δ z_δ``, entering as ``∓k_d w_δ`` on the
    two masses), ``z_p = W_p x₂``, ``W_p = w_perf · a/(s + a)``, ``a = perf_bandwidth`` (rad/s), and
    ``z_u = w_u u``.  Blocks ``[[-1, 0], [2, 2]]``: the real scalar and the 2×2 full performance
    block.  5 states (``x₁, x₂, ẋ₁, ẋ₂`` and ``W_p``'s).
    """
    k_lo, k_hi = (float(x) for x in k_range)
    if not 0 < k_lo < k_hi:
        raise ValueError(f"k_range must be (lo, hi) with 0 < lo < hi, got {k_range!r}")
    k0, kd = 0.5 * (k_lo + k_hi), 0.5 * (k_hi - k_lo)
    a = float(perf_bandwidth)
    # states [x1, x2, v1, v2, x_p] with x_p' = -a x_p + a x2 and z_p = w_perf x_p
    A = np.array([[0, 0, 1, 0, 0], [0, 0, 0, 1, 0], [-k0, k0, 0, 0, 0], [k0, -k0, 0, 0, 0], [0, a, 0, 0, -a]],
                 float)
    B = np.zeros((5, 4))
    B[2, 0], B[3, 0] = -kd, kd      # w_δ: the spring's deviation force
    B[3, 1] = 1.0                   # w on the second mass
    B[2, 3] = 1.0                   # u on the first mass
    C = np.zeros((4, 5))
    C[0, 0], C[0, 1] = 1.0, -1.0    # z_δ = x1 - x2
    C[1, 4] = float(w_perf)         # z_p
    C[3, 1] = 1.0                   # y = x2 + w_n n
    D = np.zeros((4, 4))
    D[2, 3] = float(w_u)
    D[3, 2] = float(w_n)
    blocks = BlockStructure.from_list([[-1, 0], [2, 2]], performance=-1)
    return control.ss(A, B, C, D), 1, 1, blocks
