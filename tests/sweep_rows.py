"""Row functions for the sweep-runner tests (imported by name in the workers' sandbox processes)."""

import os
import signal
import time
from pathlib import Path


def square(task):
    return {"y": task.options["x"] ** 2}


def sleep(task):
    time.sleep(task.options["seconds"])
    return {"slept": task.options["seconds"]}


def counted(task):
    """Leaves one line in the file ``log`` per call, so a test can count the computations."""
    with open(task.options["log"], "a") as fh:
        fh.write(f"{task.plant}\n")
    return {"x2": 2 * task.options["x"]}


def raises(task):
    raise ValueError(f"bad input for {task.plant}")


def die_once(task):
    """Kills the process running it the first time (``marker`` absent), returns the second time."""
    marker = Path(task.options["marker"])
    if not marker.exists():
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)
    return {"survived": True}


def kill_worker_once(task):
    """The first time, kills the Dask worker process whose sandbox runs it (the sandbox's parent)."""
    marker = Path(task.options["marker"])
    if not marker.exists():
        marker.touch()
        os.kill(os.getppid(), signal.SIGKILL)
        time.sleep(30)
    return {"survived": True}


def always_die(task):
    os.kill(os.getpid(), signal.SIGKILL)
