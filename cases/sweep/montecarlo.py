"""Monte-Carlo check of a worst-case performance bound as a sweep: random members of a model set.

The skewed-μ upper bound of :func:`uncertainty.worst_case_performance` claims, per frequency,
``σ̄(W T(P, C) V)(jω) ≤ upper(ω)`` for every member ``P = F_u(H, W_γ Δ̄)`` with ``‖Δ̄‖∞ ≤ 1``.
:func:`monte_carlo_tasks` turns "sample N members" into a sweep of batches, each evaluated on a
worker by :func:`cases.sweep.members.monte_carlo_row` (independently of the map the bound is
computed on); :func:`monte_carlo_summary` compares the samples with the bound: any sample above it
is a counterexample, and the best sample is a lower bound on the true worst case that should
approach the μ lower bound.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synthesis.lti import freqresp
from uncertainty.performance import WorstCasePerformance, performance_weights, weight_response
from uncertainty.sets import ModelSet

from .task import Task

__all__ = ["monte_carlo_tasks", "MonteCarloBound", "monte_carlo_summary"]


def _batch_sizes(samples: int, batches: int) -> list[int]:
    base, extra = divmod(samples, batches)
    return [base + (i < extra) for i in range(batches)]


def monte_carlo_tasks(model_set: ModelSet, C, omega, *, weights=None, samples: int = 10_000, batches: int = 20,
                      seed: int = 0, label: str = "model set") -> list[Task]:
    """The sweep that samples ``samples`` members of ``model_set`` in ``batches`` tasks and evaluates
    ``σ̄(W T(P, C) V)(jω)`` of each on ``omega`` (rad/s).  ``weights``: as for
    :func:`uncertainty.worst_case_performance` (``None``: the set's own for kind ``"rcr"``).

    The frequency data the members need (``H(jω)``, ``W_γ(jω)``, ``C(jω)``, the weights) is
    computed here once and travels with each task; its digest is part of the task keys.
    """
    if not isinstance(model_set, ModelSet):
        raise TypeError(f"model_set must be an uncertainty ModelSet, got {type(model_set).__name__}")
    if not (isinstance(samples, int) and isinstance(batches, int) and 1 <= batches <= samples):
        raise ValueError(f"need integers 1 <= batches <= samples, got samples={samples!r}, batches={batches!r}")
    omega = np.asarray(omega, float).ravel()
    ms = model_set
    W, V = performance_weights(ms, weights)
    wg = freqresp(ms.bound, omega)[:, 0, 0] if ms.is_dynamic else np.full(omega.size, ms.static_bound, complex)
    data = {"H": ms.H_response(omega), "wg": wg, "C": freqresp(C, omega),
            "W": weight_response(W, ms.ny, ms.nu, omega, ms.dt, "W"),
            "V": weight_response(V, ms.ny, ms.nu, omega, ms.dt, "V"),
            "omega": omega, "dt": ms.dt, "blocks": tuple((b.kind, b.rows, b.cols) for b in ms.blocks.blocks)}
    return [Task("cases.sweep.members:monte_carlo_row", label, "worst-case performance", "monte-carlo",
                 settings={"seed": seed, "batch": i, "samples": n_i}, data=data)
            for i, n_i in enumerate(_batch_sizes(samples, batches))]


@dataclass(frozen=True)
class MonteCarloBound:
    """Sampled members against a :class:`uncertainty.WorstCasePerformance`.

    ``samples``: members evaluated; ``sampled_peak``: the largest ``σ̄(W T V)`` of any member on the
    grid (a lower bound on ``J_WC``), at ``peak_omega`` (rad/s); ``J_wc``, ``J_wc_lower``: the bound's
    upper and lower peaks; ``violations``: frequencies where a member exceeds the per-frequency
    upper bound by more than ``rtol`` (a correct bound has none); ``max_excess``: the largest
    ``sampled / upper − 1`` over the grid (≤ 0 when the bound holds); ``holds``: no violations;
    ``sampled``: the per-frequency maximum over the members, shape (n_freq,).
    """

    samples: int
    sampled_peak: float
    peak_omega: float
    J_wc: float
    J_wc_lower: float
    violations: int
    max_excess: float
    rtol: float
    sampled: np.ndarray

    @property
    def holds(self) -> bool:
        return self.violations == 0

    @property
    def fraction_of_bound(self) -> float:
        """``sampled_peak / J_wc``: how much of the bound sampling reaches."""
        return self.sampled_peak / self.J_wc


def monte_carlo_summary(rows: list[dict], bound: WorstCasePerformance, rtol: float = 1e-6) -> MonteCarloBound:
    """Combine the rows of a Monte-Carlo sweep and compare them with ``bound`` (same grid)."""
    if not rows:
        raise ValueError("no Monte-Carlo rows to summarise")
    best = np.max([r["max_per_frequency"] for r in rows], axis=0)
    if best.shape != bound.upper.shape:
        raise ValueError(f"rows are on {best.size} frequencies, the bound on {bound.upper.size}")
    excess = best / bound.upper - 1
    k = int(np.argmax(best))
    return MonteCarloBound(samples=int(sum(r["samples"] for r in rows)), sampled_peak=float(best[k]),
                           peak_omega=float(bound.omega[k]), J_wc=bound.J_wc, J_wc_lower=bound.J_wc_lower,
                           violations=int(np.sum(excess > rtol)), max_excess=float(np.max(excess)), rtol=rtol,
                           sampled=best)
