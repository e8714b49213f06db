"""Local worker processes: tasks run in order, deaths attributed, dying with the parent.

Why not ``concurrent.futures.ProcessPoolExecutor``: when one of its workers dies (kill -9,
the OOM killer) every task in flight fails with ``BrokenProcessPool`` and the pool is dead,
with no way to tell which task killed it; and its workers, the forkserver and the resource
tracker outlive a parent killed with ``kill -9`` or SIGTERM (each worker holds the write end
of its own task queue, so it never sees the parent go).

Here each worker has its own pipe and runs its tasks one at a time, in the order sent (it
holds at most two: the one it runs and the next), so a worker that dies names its task: the
first it had not answered. That task is retried once in a fresh worker (the others it held
are sent again as they were); if it kills that one too it is reported as failed
(:class:`~porpoise.sim.executor.CaseFailure`) and the run goes on.

Each worker watches its parent (the run's main process, not the forkserver it was forked
from) through a pidfd and exits the moment the parent is gone, whatever killed it; with no
worker left, the forkserver and the resource tracker see their last client go and exit too.
Workers ignore SIGINT: Ctrl-C reaches the whole process group, and the main process decides
(it stops the workers and keeps every finished case).
"""

from __future__ import annotations

import functools
import multiprocessing
import os
import select
import signal
import threading
import time
from collections import deque
from multiprocessing.connection import wait

from .runtime import keep_freed_memory

__all__ = ["run_local"]

#: A task is run at most this many times when its worker dies under it (the issue: "retried
#: once in a fresh worker").
MAX_ATTEMPTS = 2
#: How long a stopped worker may take to exit on its own before it is killed [s].
_STOP_GRACE_S = 2.0
#: The longest wait for a worker before the run looks whether it was asked to stop [s].
_LOOK_S = 0.05
#: Tasks sent to a worker at once: the one it runs and the next, so it never waits for the
#: main process to store a result. It runs them in order, so a death is still attributed.
_PER_WORKER = 2


def _watch_parent(parent_pid: int) -> None:
    """Exit this process as soon as ``parent_pid`` ends (a daemon thread)."""
    try:
        fd = os.pidfd_open(parent_pid)
    except ProcessLookupError:
        os._exit(1)
    except (AttributeError, OSError):  # no pidfd (old kernel): poll once a second
        while True:
            try:
                os.kill(parent_pid, 0)
            except ProcessLookupError:
                os._exit(1)
            time.sleep(1.0)
    select.select([fd], [], [])  # readable once the process has exited
    os._exit(1)


def _worker_main(conn, fn, parent_pid: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    keep_freed_memory()  # each ride's arrays reuse the last one's pages (sim/runtime.py)
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True).start()
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        try:
            reply = ("ok", fn(task))
        except Exception as exc:  # noqa: BLE001 - reported per case, the run goes on
            reply = ("err", f"{type(exc).__name__}: {exc}")
        try:
            conn.send(reply)
        except (BrokenPipeError, OSError):
            return
        except Exception as exc:  # noqa: BLE001 - e.g. a result that does not pickle
            conn.send(("err", f"{type(exc).__name__} sending the result: {exc}"))


def _module_of(fn) -> str:
    """The module defining ``fn``, through ``functools.partial`` (whose own ``__module__``
    is "functools": preloading that left every worker to import porpoise, numpy and MuJoCo
    itself, 1.5 s before its first ride)."""
    while isinstance(fn, functools.partial):
        fn = fn.func
    return fn.__module__


def _context(fn):
    """Worker processes forked from a server that has imported ``fn``'s module once.

    "forkserver" avoids forking a parent that may hold threads (the progress bar's) and,
    with the preload, spares each worker the ~1.5 s of importing numpy, scipy and MuJoCo
    that "spawn" costs. Falls back to "spawn" where forkserver does not exist.
    """
    try:
        ctx = multiprocessing.get_context("forkserver")
    except ValueError:  # pragma: no cover - platforms without fork
        return multiprocessing.get_context("spawn")
    ctx.set_forkserver_preload([_module_of(fn)])
    return ctx


class _Worker:
    def __init__(self, ctx, fn):
        self.conn, child = ctx.Pipe(duplex=True)
        self.process = ctx.Process(
            target=_worker_main, args=(child, fn, os.getpid()), daemon=True, name="porpoise-worker"
        )
        self.process.start()
        child.close()
        self.items: deque = deque()  # (index, task) sent and not answered, in order
        self.broken = False  # a send failed: the worker is gone (its sentinel will say so)

    def give(self, item) -> bool:
        """Send a task; False if the worker is already gone (it died under its last task,
        or idle, between the run's last look and this send): the task was not given."""
        try:
            self.conn.send(item[1])
        except (BrokenPipeError, ConnectionResetError):
            self.broken = True
            return False
        self.items.append(item)
        return True

    def stop(self, kill: bool) -> None:
        if kill and self.process.is_alive():
            self.process.kill()
        else:
            try:
                self.conn.send(None)
            except OSError:
                pass
        self.process.join(_STOP_GRACE_S)
        if self.process.is_alive():
            self.process.kill()
            self.process.join()
        self.conn.close()


def _death(exitcode) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            return f"killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"killed by signal {-exitcode}"
    return f"exit code {exitcode}"


def run_local(fn, queue, on_done, workers: int, report_failure, check_stop=None) -> None:
    """Run the tasks of ``queue`` on ``workers`` local processes (see the module docstring).

    ``queue`` has ``next()`` (an ``(index, task)`` or None) and ``add(tasks)``;
    ``on_done(index, result)`` returns new tasks; ``report_failure(index, text)`` records a
    task that raised or whose worker died twice; ``check_stop()``, called at least every
    :data:`_LOOK_S`, raises to stop the run (the workers are killed).
    """
    ctx = _context(fn)
    pool = [_Worker(ctx, fn) for _ in range(workers)]
    retry: deque = deque()  # tasks of a dead worker that it had not started
    attempts: dict[int, int] = {}
    clean = False
    try:
        while True:
            # One task to every worker first, then the next ones: the two highest-priority
            # tasks (two sweep chains) run on two workers, not one after the other.
            for depth in range(1, _PER_WORKER + 1):
                for w in pool:
                    if len(w.items) < depth and not w.broken:
                        item = retry.popleft() if retry else queue.next()
                        if item is None:
                            break
                        if not w.give(item):  # gone: its death is handled below
                            retry.appendleft(item)
            if not any(w.items for w in pool) and not any(w.broken for w in pool):
                break
            if check_stop is not None:
                check_stop()
            busy = [w.conn for w in pool if w.items]
            ready = wait(busy + [w.process.sentinel for w in pool], _LOOK_S)
            for i, w in enumerate(list(pool)):
                if w.conn not in ready and w.process.sentinel not in ready:
                    continue
                reply = None
                if w.items and w.conn in ready:
                    try:
                        reply = w.conn.recv()
                    except (EOFError, OSError):
                        reply = None
                if reply is None:  # the worker died (busy or idle)
                    w.process.join()
                    pool[i] = fresh = _Worker(ctx, fn)
                    w.conn.close()
                    if not w.items:
                        continue
                    # It runs its tasks in order: the first unanswered one killed it.
                    culprit, *unstarted = w.items
                    retry.extendleft(reversed(unstarted))
                    attempts[culprit[0]] = attempts.get(culprit[0], 0) + 1
                    if attempts[culprit[0]] < MAX_ATTEMPTS:
                        if not fresh.give(culprit):  # retried in a fresh worker
                            retry.appendleft(culprit)
                    else:
                        report_failure(
                            culprit[0],
                            f"WorkerDied: the worker process running it died "
                            f"({_death(w.process.exitcode)}), also when retried in a "
                            "fresh worker",
                        )
                    continue
                index = w.items.popleft()[0]
                status, value = reply
                if status == "ok":
                    queue.add(on_done(index, value))
                else:
                    report_failure(index, value)
        clean = True
    finally:
        for w in pool:
            w.stop(kill=not clean or bool(w.items))
