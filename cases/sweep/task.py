"""One task of a sweep: (plant, problem, method, solver, settings) and the function that maps it to a row.

A task is named by what it computes, never by where or when: its :attr:`Task.key` is a hash of the
row function's name, the five descriptive fields and a digest of the data it carries, so the same
task in a later run (or on another machine) has the same key and a finished row can be reused.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import json
import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

__all__ = ["Task", "digest", "jsonable", "canonical_json"]


def jsonable(x: Any) -> Any:
    """``x`` with NumPy scalars and arrays turned into Python numbers and lists (for a JSON row).

    Raises ``TypeError`` for anything else that JSON cannot hold (a system, an object), naming it.
    """
    if isinstance(x, (str, bool, type(None))):
        return x
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x)
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, np.ndarray):
        return [jsonable(v) for v in x.tolist()] if x.dtype != object else [jsonable(v) for v in x]
    if isinstance(x, Mapping):
        bad = [k for k in x if not isinstance(k, str)]
        if bad:
            raise TypeError(f"row keys must be strings, got {bad[:3]!r}")
        return {k: jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    raise TypeError(f"a row value must be a number, string, bool, None, list or dict; got {type(x).__name__}")


def canonical_json(x: Any) -> str:
    """One spelling of ``x`` as JSON (sorted keys, no spaces; floats by ``repr``, so exact)."""
    return json.dumps(jsonable(x), sort_keys=True, separators=(",", ":"), ensure_ascii=False)


def _is_lti(x: Any) -> bool:
    # python-control is looked up, not imported: a process that never imported it holds no system,
    # and the sandbox's child process starts faster without it
    ctl = sys.modules.get("control")
    return ctl is not None and isinstance(x, (ctl.StateSpace, ctl.TransferFunction))


def _feed(h, x: Any) -> None:
    """Feed ``x`` into hash ``h`` by value, each item tagged with its type, so that ``1`` and
    ``1.0`` or ``[1, 2]`` and ``"[1, 2]"`` differ and equal data always gives equal bytes."""
    if x is None or isinstance(x, (bool, np.bool_)):
        h.update(f"<{x!r}>".encode())
    elif isinstance(x, (int, np.integer)):
        h.update(f"<i{int(x)}>".encode())
    elif isinstance(x, (float, np.floating)):
        h.update(f"<f{float(x)!r}>".encode())
    elif isinstance(x, (complex, np.complexfloating)):
        h.update(f"<c{complex(x)!r}>".encode())
    elif isinstance(x, str):
        h.update(f"<s{len(x)}>".encode() + x.encode())
    elif isinstance(x, np.ndarray):
        a = np.ascontiguousarray(x)
        if a.dtype == object:
            h.update(f"<o{a.shape}>".encode())
            for v in a.ravel():
                _feed(h, v)
        else:
            h.update(f"<a{a.dtype.str}{a.shape}>".encode() + a.tobytes())
    elif _is_lti(x):
        if not isinstance(x, sys.modules["control"].StateSpace):
            x = sys.modules["control"].ss(x)
        h.update(b"<ss>")
        for m in (x.A, x.B, x.C, x.D):
            _feed(h, np.asarray(m, float))
        _feed(h, float(x.dt or 0))
    elif dataclasses.is_dataclass(x) and not isinstance(x, type):
        h.update(f"<d{type(x).__qualname__}>".encode())
        for f in dataclasses.fields(x):
            _feed(h, f.name)
            _feed(h, getattr(x, f.name))
    elif isinstance(x, Mapping):
        h.update(f"<m{len(x)}>".encode())
        for k in sorted(x, key=repr):
            _feed(h, k)
            _feed(h, x[k])
    elif isinstance(x, (list, tuple)):
        h.update(f"<l{len(x)}>".encode())
        for v in x:
            _feed(h, v)
    else:
        raise TypeError(f"digest: cannot hash a {type(x).__name__} by value (use arrays, systems, "
                        "dataclasses, dicts, lists, numbers or strings)")


def digest(x: Any) -> str:
    """A 16-hex-digit SHA-256 digest of ``x`` by value: arrays by dtype, shape and bytes; systems by
    (A, B, C, D, dt); dataclasses field by field; mappings in sorted key order.  Equal data gives the
    same digest in every process and run (unlike ``hash`` or pickle bytes)."""
    h = hashlib.sha256()
    _feed(h, x)
    return h.hexdigest()[:16]


def _settings_tuple(settings) -> tuple[tuple[str, Any], ...]:
    if isinstance(settings, Mapping):
        items = settings.items()
    else:
        items = tuple(settings)
    out = []
    for item in items:
        k, v = item
        if not isinstance(k, str):
            raise TypeError(f"setting names must be strings, got {k!r}")
        v = jsonable(v)
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"setting {k!r} must be finite, got {v}")
        out.append((k, tuple(v) if isinstance(v, list) else v))
    return tuple(sorted(out))


@dataclass(frozen=True)
class Task:
    """One cell of a sweep.

    Attributes
    ----------
    fn : str
        The row function, ``"package.module:function"``; it is imported in the worker and called as
        ``fn(task)``, returning a mapping of JSON values (the row).
    plant, problem, method, solver : str
        What the row is about (e.g. ``"HE6"``, ``"hinf"``, ``"lmi"``, ``"CLARABEL"``).
    settings : mapping of str to JSON scalars/lists
        Everything else that changes the row (tolerances, ε, seeds); stored as sorted pairs.
    data : object, optional
        Inputs too large or too structured for ``settings`` (a plant, a model set), shipped to the
        worker with the task and hashed by value (:func:`digest`) into the key; not stored in the
        results file.
    """

    fn: str
    plant: str
    problem: str = ""
    method: str = ""
    solver: str = ""
    settings: Any = ()
    data: Any = field(default=None, compare=False, repr=False)
    data_digest: str = ""

    def __post_init__(self):
        mod, sep, name = self.fn.partition(":")
        if not (sep and mod and name.isidentifier()):
            raise ValueError(f"Task.fn must be 'package.module:function', got {self.fn!r}")
        for nm in ("plant", "problem", "method", "solver"):
            if not isinstance(getattr(self, nm), str):
                raise TypeError(f"Task.{nm} must be a string, got {getattr(self, nm)!r}")
        object.__setattr__(self, "settings", _settings_tuple(self.settings))
        if self.data is not None and not self.data_digest:
            object.__setattr__(self, "data_digest", digest(self.data))

    @property
    def options(self) -> dict[str, Any]:
        """The settings as a dict."""
        return dict(self.settings)

    def describe(self) -> dict[str, Any]:
        """The task as JSON (what the results file stores next to the row; ``data`` by its digest)."""
        return {"fn": self.fn, "plant": self.plant, "problem": self.problem, "method": self.method,
                "solver": self.solver, "settings": self.options, "data_digest": self.data_digest}

    @property
    def key(self) -> str:
        """Hash of everything that determines the row (20 hex digits of SHA-256)."""
        return hashlib.sha256(canonical_json(self.describe()).encode()).hexdigest()[:20]

    @property
    def label(self) -> str:
        """A short human name: ``plant/problem/method/solver`` without the empty parts."""
        return "/".join(p for p in (self.plant, self.problem, self.method, self.solver) if p)

    def function(self) -> Callable[["Task"], Mapping]:
        """Import and return the row function named by :attr:`fn`."""
        mod, _, name = self.fn.partition(":")
        return getattr(importlib.import_module(mod), name)

    def run(self) -> dict[str, Any]:
        """Compute the row in this process (no time limit); raises what the row function raises."""
        row = self.function()(self)
        if not isinstance(row, Mapping):
            raise TypeError(f"row function {self.fn} returned {type(row).__name__}, expected a mapping")
        return jsonable(row)
