"""The records a Q design is written in: closed-loop channels, specifications and objectives."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Channel:
    """A closed-loop channel: rows ``outputs`` of ``z`` and columns ``inputs`` of ``w``."""

    outputs: tuple[int, ...]
    inputs: tuple[int, ...]
    name: str = ""

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.outputs), len(self.inputs)

    @property
    def label(self) -> str:
        return self.name or f"T[{','.join(map(str, self.outputs))}←{','.join(map(str, self.inputs))}]"


@dataclass(frozen=True)
class Spec:
    """A specification: ``build(slack)`` returns cvxpy constraints (``slack`` = 0 for the design,
    a nonnegative variable for the infeasibility diagnosis, in units of the normalised bound);
    ``check(ev)`` returns the independent :class:`Check` on the actual closed loop."""

    name: str
    build: Callable
    check: Callable


@dataclass(frozen=True)
class Objective:
    """A scalar objective: ``expr`` (cvxpy, minimised) with its epigraph ``constraints`` and an
    independent ``evaluate(ev) -> float`` of the achieved value on the actual closed loop."""

    name: str
    expr: object
    constraints: tuple = ()
    evaluate: Callable | None = None
