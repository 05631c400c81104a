"""The bytes a sweep's sandbox and its child process exchange: JSON, with arrays and systems tagged.

Nothing on the pipe is unpickled.  A message is built from what tasks and rows hold — ``None``,
booleans, numbers (complex too, NaN and ±∞ included), strings, lists, tuples, string-keyed dicts,
NumPy arrays of numbers (dtype, shape and raw bytes in base64, so exactly), ``control.StateSpace``
systems (A, B, C, D, dt) and :class:`~cases.sweep.task.Task` — and anything else is refused with
a ``TypeError`` naming it.
"""

from __future__ import annotations

import base64
import json
import sys
from collections.abc import Mapping
from typing import Any

import numpy as np

from .task import Task

__all__ = ["encode", "decode"]

_TASK_FIELDS = ("fn", "plant", "problem", "method", "solver", "settings", "data", "data_digest")


def _pack(x: Any) -> Any:
    if x is None or isinstance(x, (bool, str)):
        return x
    if isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, (float, np.floating)):
        return float(x)
    if isinstance(x, (complex, np.complexfloating)):
        return {"~c": [x.real, x.imag]}
    if isinstance(x, np.ndarray):
        if x.dtype.hasobject:
            return {"~l": [_pack(v) for v in x.tolist()]}
        a = np.ascontiguousarray(x)
        return {"~a": [a.dtype.str, list(a.shape), base64.b64encode(a.tobytes()).decode("ascii")]}
    if isinstance(x, Task):
        return {"~task": {f: _pack(getattr(x, f)) for f in _TASK_FIELDS}}
    ctl = sys.modules.get("control")
    if ctl is not None and isinstance(x, ctl.StateSpace):
        return {"~ss": [_pack(np.asarray(m, float)) for m in (x.A, x.B, x.C, x.D)] + [float(x.dt or 0)]}
    if isinstance(x, tuple):
        return {"~t": [_pack(v) for v in x]}
    if isinstance(x, list):
        return [_pack(v) for v in x]
    if isinstance(x, Mapping):
        bad = [k for k in x if not isinstance(k, str)]
        if bad:
            raise TypeError(f"sweep message: dict keys must be strings, got {bad[:3]!r}")
        return {("~" + k if k.startswith("~") else k): _pack(v) for k, v in x.items()}
    raise TypeError(f"sweep message: cannot send a {type(x).__name__} to a sandbox (use numbers, strings, "
                    "lists, tuples, dicts, arrays, state-space systems or tasks)")


def _unpack(x: Any) -> Any:
    if isinstance(x, list):
        return [_unpack(v) for v in x]
    if not isinstance(x, dict):
        return x
    if len(x) == 1:
        (tag, v), = x.items()
        if tag == "~c":
            return complex(*v)
        if tag == "~l":
            return np.array([_unpack(e) for e in v], dtype=object)
        if tag == "~a":
            dtype, shape, b64 = v
            return np.frombuffer(base64.b64decode(b64), dtype=np.dtype(dtype)).reshape(shape).copy()
        if tag == "~t":
            return tuple(_unpack(e) for e in v)
        if tag == "~ss":
            from synthesis.lti import ss_from_matrices  # also a system without states

            return ss_from_matrices(*(_unpack(m) for m in v[:4]), v[4])
        if tag == "~task":
            return Task(**{f: _unpack(v[f]) for f in _TASK_FIELDS})
    return {(k[1:] if k.startswith("~~") else k): _unpack(v) for k, v in x.items()}


def encode(msg: Any) -> bytes:
    """``msg`` as UTF-8 JSON bytes (see the module docstring for what it may hold)."""
    return json.dumps(_pack(msg), separators=(",", ":")).encode()


def decode(payload: bytes) -> Any:
    """The message :func:`encode` wrote."""
    return _unpack(json.loads(payload.decode()))
