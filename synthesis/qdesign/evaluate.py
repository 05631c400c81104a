"""The actual closed loop ``F_l(P, K(Q))`` evaluated for the certificate: frequency responses on
the dense grid, exactly sampled impulse and step responses, and the simulated ℓ1 norm."""

from __future__ import annotations

from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg as sla

from ..lti import freqresp, ss_data, ss_from_matrices
from .specs import Channel


@dataclass
class ClosedLoopEval:
    """Lazily computed responses of the actual closed loop F_l(P, K(Q)) for the certificate."""

    cl: control.StateSpace
    omega: np.ndarray
    dt: float
    _fr: np.ndarray | None = None
    _imp: dict = field(default_factory=dict)

    def freq(self, ch: Channel) -> np.ndarray:
        if self._fr is None:
            self._fr = freqresp(self.cl, self.omega)
        return self._fr[:, list(ch.outputs)][:, :, list(ch.inputs)]

    def sub(self, ch: Channel) -> control.StateSpace:
        A, B, C, D = ss_data(self.cl)
        return ss_from_matrices(A, B[:, list(ch.inputs)], C[list(ch.outputs)], D[np.ix_(ch.outputs, ch.inputs)], self.dt)

    def response(self, ch: Channel, kind: str, t: np.ndarray) -> np.ndarray:
        key = (ch.outputs, ch.inputs, kind, len(t), float(t[-1]) if len(t) else 0.0)
        if key not in self._imp:
            self._imp[key] = simulate(self.sub(ch), kind, t)
        return self._imp[key]


def simulate(sys, kind: str, t: np.ndarray) -> np.ndarray:
    """Impulse or step response samples ``(n_t, n_out, n_in)`` at times ``t`` (exact sampling:
    state recursion in discrete time; matrix exponential in continuous time)."""
    A, B, C, D = ss_data(sys)
    dt = float(sys.dt or 0)
    nt = len(t)
    out = np.zeros((nt, C.shape[0], B.shape[1]))
    n = A.shape[0]
    if dt > 0:
        k = np.rint(np.asarray(t) / dt).astype(int)
        kmax = int(k.max()) if nt else 0
        h = np.zeros((kmax + 1, C.shape[0], B.shape[1]))
        h[0] = D
        X = B.copy()
        for i in range(1, kmax + 1):
            h[i] = C @ X
            X = A @ X
        if kind == "step":
            h = np.cumsum(h, axis=0)
        return h[k]
    # continuous: x(t) = e^{At} B (impulse), step = C A^{-1}(e^{At} - I) B + D
    if n == 0:
        return out if kind == "impulse" else np.broadcast_to(D, out.shape).copy()
    t = np.asarray(t, float)
    steps = np.diff(t)
    uniform = nt > 1 and np.allclose(steps, steps[0], rtol=1e-9, atol=0)
    X = np.zeros((nt, n, B.shape[1]))
    if uniform:
        E1 = sla.expm(A * steps[0])
        Xc = sla.expm(A * t[0]) @ B
        for i in range(nt):  # exact sampling by repeated multiplication with e^{A h}
            X[i] = Xc
            Xc = E1 @ Xc
    else:
        for i, ti in enumerate(t):
            X[i] = sla.expm(A * ti) @ B
    if kind == "impulse":
        return np.einsum("on,tni->toi", C, X)
    return np.einsum("on,tni->toi", C, np.linalg.solve(A[None], X - B[None])) + D[None]


def simulated_l1(ev: ClosedLoopEval, ch: Channel, n: int) -> float:
    t = np.arange(n) * ev.dt
    h = ev.response(ch, "impulse", t)  # (n, no, ni)
    return float(np.max(np.sum(np.abs(h), axis=(0, 2))))
