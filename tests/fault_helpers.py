"""Faults to inject into campaign runs (importable by worker processes: a top-level module).

- :func:`arm` and :func:`dying_task`: the executor's task function, except that a worker
  running a group with a case of a chosen label kills itself with SIGKILL (as kill -9 or
  the OOM killer would), every time or only the first time. The choice is a small JSON
  file named by the PID of the run's main process (the workers' grandparent through the
  forkserver), read at each task: the forkserver outlives a run and keeps the environment
  it started with.
- :func:`descendants`, :func:`wait_gone`, :func:`kill_all`: the process tree of a run.
- :func:`which_worker`: a task function that tells which process ran the task.
"""

import hashlib
import json
import os
import signal
import tempfile
import time
from pathlib import Path

from porpoise.sim import simulate_group


def control_path(pid: int) -> Path:
    return Path(tempfile.gettempdir()) / f"porpoise-test-faults-{pid}.json"


def arm(always=(), once=(), marker_dir=None) -> Path:
    """Make the workers of this process's runs die on these labels; returns the file."""
    path = control_path(os.getpid())
    path.write_text(
        json.dumps({"always": list(always), "once": list(once), "marker_dir": str(marker_dir)})
    )
    return path


def _spec() -> dict:
    import psutil

    parent = os.getppid()
    for pid in (parent, psutil.Process(parent).ppid()):
        path = control_path(pid)
        if path.exists():
            return json.loads(path.read_text())
    return {"always": [], "once": []}


def dying_task(task):
    """:func:`porpoise.sim.simulate_group`, except that a worker given a group holding an
    armed label dies (a group of several cases is then run again case by case)."""
    spec = _spec()
    for case, _ in task:
        label = case.label
        if label in spec["always"]:
            os.kill(os.getpid(), signal.SIGKILL)
        if label in spec["once"]:
            marker = Path(spec["marker_dir"]) / hashlib.sha256(label.encode()).hexdigest()[:16]
            if not marker.exists():
                marker.write_text(str(os.getpid()))
                os.kill(os.getpid(), signal.SIGKILL)
    return simulate_group(task)


def descendants(pid: int) -> list:
    """psutil processes below ``pid`` (children, grandchildren, ...)."""
    import psutil

    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def _running(p) -> bool:
    import psutil

    try:
        return p.is_running() and p.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def wait_gone(procs, timeout_s: float) -> list:
    """The processes of ``procs`` still running after ``timeout_s`` [s] (polled)."""
    deadline = time.monotonic() + timeout_s
    alive = list(procs)
    while alive and time.monotonic() < deadline:
        alive = [p for p in alive if _running(p)]
        time.sleep(0.1)
    return [p for p in alive if _running(p)]


def kill_all(procs) -> None:
    """SIGKILL each of ``procs`` still running (cleanup after a failed check)."""
    import psutil

    for p in procs:
        try:
            p.kill()
        except psutil.NoSuchProcess:
            pass


def which_worker(task):
    """The task and the PID of the process that ran it (where the executor placed a task)."""
    return task, os.getpid()
