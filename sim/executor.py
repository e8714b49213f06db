"""Running many cases: serially, on local worker processes, or on a Dask distributed cluster.

The three paths run the same picklable top-level function on the same case objects, so they
give the same numbers bit for bit (tests/test_campaign_run.py checks local against Dask).
A finished task may release new ones (``on_done`` returns them): a frequency sweep is a chain
whose next case starts from the previous case's final state, so chains run one case at a
time while different chains run in parallel.

Faults: a local worker that dies has its case retried once in a fresh worker, then reported
as failed while the rest complete (:mod:`porpoise.sim.workers`; workers also die with their
parent); a Dask scheduler that goes away ends the run within ``timeout_s`` with
:class:`SchedulerLostError` (the cases already handed to ``on_done`` are the caller's).
"""

from __future__ import annotations

import heapq
import math
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from urllib.parse import urlsplit

from .workers import run_local

__all__ = [
    "CaseFailure",
    "RunStopped",
    "SchedulerError",
    "SchedulerLostError",
    "check_scheduler_address",
    "connect_scheduler",
    "default_workers",
    "request_stop",
    "run_cases",
    "stop_requested",
]


class SchedulerError(RuntimeError):
    """The Dask scheduler address is malformed, unreachable, or distributed is missing."""


class SchedulerLostError(RuntimeError):
    """The Dask scheduler went away during a run (the message says what is kept)."""


class RunStopped(BaseException):
    """A stop was requested (:func:`request_stop`, e.g. on SIGTERM): unwinds like Ctrl-C."""


_STOP = threading.Event()


def request_stop(stop: bool = True) -> None:
    """Ask every running :func:`run_cases` to stop at its next look (within 0.05 s between
    cases); safe to call from a signal handler, unlike raising there (an exception raised
    in a handler that interrupts a finalizer is swallowed). ``stop=False`` clears it."""
    if stop:
        _STOP.set()
    else:
        _STOP.clear()


def stop_requested() -> bool:
    return _STOP.is_set()


def _check_stop() -> None:
    if _STOP.is_set():
        raise RunStopped("stop requested")


@dataclass(frozen=True)
class CaseFailure:
    """A case that raised: its index in the input and the error text."""

    index: int
    error: str


def default_workers() -> int:
    """The machine's cores available to this process."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


class _Queue:
    """Tasks waiting to run, numbered in the order they were given or released; the next is
    the one of highest ``priority(task)`` (None: all equal), the lowest number among equals.
    """

    def __init__(self, tasks, priority: Callable | None = None):
        self.tasks: list = []
        self.waiting: list = []  # heap of (-priority, number, task)
        self.priority = priority
        self.add(tasks)

    def add(self, tasks) -> None:
        for task in tasks or ():
            p = 0.0 if self.priority is None else float(self.priority(task))
            heapq.heappush(self.waiting, (-p, len(self.tasks), task))
            self.tasks.append(task)

    def next(self):
        if not self.waiting:
            return None
        _, i, task = heapq.heappop(self.waiting)
        return i, task


#: How often the Dask path looks at its futures and the client's connection [s]: small
#: against a ride (0.1-2 s), large against the cost of a look (microseconds).
_POLL_S = 0.05


def _lost(address, why: str) -> SchedulerLostError:
    return SchedulerLostError(
        f"lost the Dask scheduler{f' at {address}' if address else ''} ({why}): the run "
        "stops; every case finished before is stored, the cases in flight are not; rerun the "
        "same command (with a live --scheduler, or without it for local workers): stored "
        "cases are skipped"
    )


def _run_on_client(fn, queue: _Queue, on_done, fail, client, max_in_flight, timeout_s):
    from concurrent.futures import CancelledError

    from distributed import as_completed

    address = getattr(client, "scheduler", None) and client.scheduler.address
    limit = max_in_flight or 4 * max(1, sum(client.nthreads().values()))
    index, futures = {}, {}
    pending = as_completed([], loop=client.loop)

    def fill():
        while pending.count() < limit and client.status == "running":
            item = queue.next()
            if item is None:
                return
            fut = client.submit(fn, item[1], pure=False)
            index[fut.key], futures[fut.key] = item[0], fut
            pending.add(fut)

    fill()
    lost_since = None
    try:
        while not pending.is_empty():
            _check_stop()
            batch = pending.next_batch(block=False)
            if not batch:
                status = client.status
                if status == "running":
                    lost_since = None
                else:
                    lost_since = lost_since or time.monotonic()
                    if status in ("closing", "closed"):
                        raise _lost(address, f"the client is {status}")
                    if time.monotonic() - lost_since > timeout_s:
                        raise _lost(address, f"no connection for {timeout_s:g} s ({status})")
                time.sleep(_POLL_S)
                continue
            for fut in batch:
                i = index.pop(fut.key)
                futures.pop(fut.key)
                try:
                    result = fut.result(timeout=timeout_s)
                except CancelledError:  # the client cancels every future on a lost link
                    raise _lost(
                        address, "the connection broke; its futures were cancelled"
                    ) from None
                except TimeoutError:
                    raise _lost(
                        address, f"a finished result did not arrive within {timeout_s:g} s"
                    ) from None
                except Exception as exc:  # noqa: BLE001 - reported per case, the run goes on
                    fail(i, f"{type(exc).__name__}: {exc}")
                else:
                    queue.add(on_done(i, result))
            fill()
    except BaseException:
        try:
            client.cancel(list(futures.values()), force=True)  # best effort
        except Exception:  # noqa: BLE001 - the client may be gone already
            pass
        raise


#: Schemes of a Dask scheduler address that take HOST:PORT.
_NETWORK_SCHEMES = ("tcp", "tls", "ws", "wss")


def check_scheduler_address(address: str) -> str:
    """``address`` if it is a Dask scheduler address, else ``SchedulerError`` saying why.

    ``tcp://``, ``tls://``, ``ws://`` and ``wss://`` need a host and a port 1-65535 and nothing
    else; ``inproc://`` (a scheduler in this process) is passed on as it is. Checked before
    distributed sees it: it answers a malformed address with a traceback and a hang.
    """

    def bad(why: str) -> SchedulerError:
        return SchedulerError(
            f"scheduler address {address!r} {why}; allowed: tcp://HOST:PORT (or tls://, ws://, "
            "wss://) with PORT 1-65535"
        )

    scheme, sep, _ = address.partition("://")
    if not sep:
        raise bad("has no scheme")
    if scheme == "inproc":
        return address
    if scheme not in _NETWORK_SCHEMES:
        raise bad(f"has the unknown scheme {scheme!r}")
    try:
        parts = urlsplit(address)
        port = parts.port
    except ValueError as exc:
        raise bad(f"is malformed ({exc})") from None
    if not parts.hostname:
        raise bad("has no host")
    if not port:
        raise bad("has no port" if port is None else "has port 0")
    if parts.path not in ("", "/") or parts.query or parts.fragment:
        raise bad("has more than HOST:PORT")
    return address


def connect_scheduler(address: str, timeout_s: float = 10.0):
    """Connect to an existing Dask distributed scheduler, or fail at once with the reason.

    ``address`` as :func:`check_scheduler_address` accepts; ``timeout_s`` [s] finite, > 0.
    """
    check_scheduler_address(address)
    if not (isinstance(timeout_s, int | float) and math.isfinite(timeout_s) and timeout_s > 0):
        raise SchedulerError(
            f"scheduler timeout_s = {timeout_s!r} is out of range; allowed: finite and > 0 s"
        )
    try:
        from distributed import Client
    except ImportError as exc:
        raise SchedulerError(
            "--scheduler needs Dask distributed: pip install -e '.[distributed]'"
        ) from exc
    try:
        return Client(address, timeout=f"{timeout_s}s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise SchedulerError(
            f"cannot reach the Dask scheduler at {address} within {timeout_s:g} s: {exc}"
        ) from exc


def run_cases(
    fn: Callable,
    cases: list,
    on_done: Callable[[int, object], list | None],
    *,
    workers: int = 1,
    client=None,
    max_in_flight: int | None = None,
    scheduler_timeout_s: float = 10.0,
    on_fail: Callable[[int, str], list | None] | None = None,
    priority: Callable | None = None,
) -> list[CaseFailure]:
    """Run ``fn(case)`` for every case and hand each result to ``on_done(index, result)``.

    Results are handed over in the main process as they finish (in completion order), so the
    caller can store each at once: a crash loses only the cases in flight.

    Parameters
    ----------
    fn : callable
        A top-level (picklable) function of one case.
    cases : list
    on_done : callable(int, result) -> list or None
        Stores a result; the tasks it returns are run too (numbered on from ``len(cases)``
        in the order released: the next case of a sweep chain).
    workers : int
        Local worker processes (1 runs in this process); ignored with ``client``.
    client : distributed.Client, optional
        Run on this Dask cluster instead.
    max_in_flight : int, optional
        Dask: at most this many cases submitted and unfinished at once (default 4 per
        worker thread), so a lost scheduler loses little. Local workers run one case each.
    scheduler_timeout_s : float
        Dask: how long [s] the client may be without its scheduler before the run stops.
    on_fail : callable(int, str) -> list or None, optional
        Called with a task that raised or whose worker died twice, and the error text; the
        tasks it returns are run instead (numbered on like released ones: a group of cases
        run again one by one), and if it returns none the task is reported as failed.
    priority : callable(task) -> float, optional
        Of the tasks waiting, the one of highest priority runs next (ties and the default: in
        the order given or released). A campaign gives the remaining work of a task's sweep
        chains, so the longest chain never waits behind independent tasks or shorter chains.

    Returns
    -------
    list of CaseFailure
        The tasks that raised or whose worker died twice (by number) and were not replaced
        by ``on_fail``; every other task was handed to ``on_done``.

    Raises
    ------
    SchedulerLostError
        If the Dask scheduler goes away; an exception of ``on_done`` (a full disk) stops the
        run and its workers and is raised as it is.
    """
    if workers < 1:
        raise ValueError(f"workers = {workers!r} is out of range; allowed: >= 1")
    failures: list[CaseFailure] = []
    queue = _Queue(cases, priority)

    def fail(i: int, text: str) -> None:
        instead = on_fail(i, text) if on_fail is not None else None
        if instead:
            queue.add(instead)
        else:
            failures.append(CaseFailure(i, text))

    if client is not None:
        _run_on_client(fn, queue, on_done, fail, client, max_in_flight, scheduler_timeout_s)
        failures.sort(key=lambda f: f.index)
        return failures
    _check_stop()
    if workers == 1:
        while (item := queue.next()) is not None:
            _check_stop()
            i, case = item
            try:
                result = fn(case)
            except Exception as exc:  # noqa: BLE001 - reported per case, run goes on
                fail(i, f"{type(exc).__name__}: {exc}")
                continue
            queue.add(on_done(i, result))
        return failures
    run_local(fn, queue, on_done, workers, fail)
    failures.sort(key=lambda f: f.index)
    return failures
