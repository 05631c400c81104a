"""The child process of a :class:`~cases.sweep.sandbox.Sandbox`, and the message framing both ends use.

Run as ``python -m cases.sweep.child FD_IN FD_OUT PARENT_PID``: it reads requests from ``FD_IN`` and answers
on ``FD_OUT`` (dedicated pipes, so whatever a row function prints cannot corrupt the protocol),
one at a time, until the pipe closes:

``("import", module)``  → ``("ready",)``: import the row function's module before the clock starts;
``("run", task)``       → ``("ok", row, seconds)`` or ``("error", reason, traceback, seconds)``.

A message is an 8-byte big-endian length followed by JSON (:mod:`cases.sweep.wire`: arrays,
systems and tasks tagged; nothing is unpickled).  The child ignores SIGINT (the parent decides
what a Ctrl-C stops) and dies with its parent — by the kernel's parent-death signal on Linux, which reaches it even inside a C routine that
never returns to Python, and by a watchdog thread elsewhere — so a killed worker leaves no solver
running behind it.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import importlib
import os
import signal
import struct
import sys
import threading
import time
import traceback

# imported before the first request is answered, so that decoding a task (numpy) is not charged
# to the first task's time limit
from cases.sweep.wire import decode, encode

__all__ = ["send", "recv", "main"]

_HEADER = struct.Struct(">Q")


def send(fh, msg) -> None:
    """Write one framed message to the binary file ``fh`` and flush it."""
    payload = encode(msg)
    fh.write(_HEADER.pack(len(payload)) + payload)
    fh.flush()


def _read_exactly(fh, n: int) -> bytes:
    buf = fh.read(n)
    if buf is None or len(buf) < n:
        raise EOFError("the other end closed the pipe")
    return buf


def recv(fh):
    """Read one framed message from ``fh``; ``EOFError`` when the other end is gone."""
    (n,) = _HEADER.unpack(_read_exactly(fh, _HEADER.size))
    return decode(_read_exactly(fh, n))


def _watch_parent(ppid: int) -> None:
    # a parent that died (e.g. a worker killed by its nanny) is replaced by init as our parent
    while True:
        time.sleep(1.0)
        if os.getppid() != ppid:
            os._exit(3)


def _die_with_parent(ppid: int) -> None:
    """SIGKILL this process when the thread that started it ends (Linux ``PR_SET_PDEATHSIG``); a
    watchdog thread where that is not available."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
        PR_SET_PDEATHSIG = 1
        if libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
            if os.getppid() != ppid:      # the parent died before the signal was armed
                os._exit(3)
            return
    threading.Thread(target=_watch_parent, args=(ppid,), daemon=True).start()


def main(argv: list[str]) -> int:
    fd_in, fd_out, ppid = int(argv[0]), int(argv[1]), int(argv[2])
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent(ppid)
    rfile, wfile = os.fdopen(fd_in, "rb"), os.fdopen(fd_out, "wb")
    while True:
        try:
            msg = recv(rfile)
        except EOFError:
            return 0
        t0 = time.perf_counter()
        try:
            if msg[0] == "import":
                importlib.import_module(msg[1])
                reply = ("ready",)
            else:
                reply = ("ok", msg[1].run(), time.perf_counter() - t0)
        except Exception as exc:  # the task's own error is a result for the parent, not a crash here
            reply = ("error", f"{type(exc).__name__}: {exc}", traceback.format_exc(limit=-6),
                     time.perf_counter() - t0)
        send(wfile, reply)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
