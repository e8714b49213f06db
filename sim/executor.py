"""Running many cases: serially, on local worker processes, or on a Dask distributed cluster.

The three paths run the same picklable top-level function on the same case objects, so they
give the same numbers bit for bit (tests/test_campaign_run.py checks local against Dask).
A finished task may release new ones (``on_done`` returns them): a frequency sweep is a chain
whose next case starts from the previous case's final state, so chains run one case at a
time while different chains run in parallel.
"""

from __future__ import annotations

import math
import multiprocessing
import os
from collections import deque
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from urllib.parse import urlsplit

__all__ = [
    "CaseFailure",
    "SchedulerError",
    "check_scheduler_address",
    "connect_scheduler",
    "default_workers",
    "run_cases",
]


class SchedulerError(RuntimeError):
    """The Dask scheduler address is malformed, unreachable, or distributed is missing."""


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


def _worker_context(fn):
    """Worker processes forked from a server that has imported ``fn``'s module once.

    "forkserver" avoids forking a parent that may hold threads (the progress bar's) and,
    with the preload, spares each worker the ~1.5 s of importing numpy, scipy and MuJoCo
    that "spawn" costs. Falls back to "spawn" where forkserver does not exist.
    """
    try:
        ctx = multiprocessing.get_context("forkserver")
    except ValueError:  # pragma: no cover - platforms without fork
        return multiprocessing.get_context("spawn")
    ctx.set_forkserver_preload([fn.__module__])
    return ctx


class _Queue:
    """Tasks waiting to run, numbered in the order they were given or released."""

    def __init__(self, tasks):
        self.tasks: list = []
        self.waiting: deque = deque()
        self.add(tasks)

    def add(self, tasks) -> None:
        for task in tasks or ():
            self.waiting.append((len(self.tasks), task))
            self.tasks.append(task)

    def next(self):
        return self.waiting.popleft() if self.waiting else None


def _hand_over(fut, index: int, on_done, failures: list, queue: _Queue) -> None:
    try:
        result = fut.result()
    except Exception as exc:  # noqa: BLE001 - reported per case, the run goes on
        failures.append(CaseFailure(index, f"{type(exc).__name__}: {exc}"))
        return
    queue.add(on_done(index, result))


def _run_on_client(fn, queue: _Queue, on_done, client, max_in_flight) -> list[CaseFailure]:
    from distributed import as_completed

    failures: list[CaseFailure] = []
    limit = max_in_flight or 4 * max(1, sum(client.nthreads().values()))
    index = {}

    def submit(item):
        fut = client.submit(fn, item[1], pure=False)
        index[fut.key] = item[0]
        return fut

    first = []
    while len(first) < limit and (item := queue.next()) is not None:
        first.append(submit(item))
    if not first:
        return failures
    # as_completed takes the futures' own client (there may be no default client).
    pending = as_completed(first, loop=client.loop)
    for fut in pending:
        _hand_over(fut, index.pop(fut.key), on_done, failures, queue)
        while pending.count() < limit and (item := queue.next()) is not None:
            pending.add(submit(item))
    return failures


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
        At most this many cases submitted and unfinished at once (default 4 per worker), so
        a kill loses little and memory stays bounded.

    Returns
    -------
    list of CaseFailure
        The tasks that raised (by number); every other task was handed to ``on_done``.
    """
    if workers < 1:
        raise ValueError(f"workers = {workers!r} is out of range; allowed: >= 1")
    failures: list[CaseFailure] = []
    queue = _Queue(cases)
    if client is None and workers == 1:
        while (item := queue.next()) is not None:
            i, case = item
            try:
                result = fn(case)
            except Exception as exc:  # noqa: BLE001 - reported per case, run goes on
                failures.append(CaseFailure(i, f"{type(exc).__name__}: {exc}"))
                continue
            queue.add(on_done(i, result))
        return failures

    if client is not None:
        return _run_on_client(fn, queue, on_done, client, max_in_flight)
    limit = max_in_flight or 4 * workers
    in_flight: dict = {}
    with ProcessPoolExecutor(workers, mp_context=_worker_context(fn)) as pool:
        try:
            while True:
                while len(in_flight) < limit and (item := queue.next()) is not None:
                    in_flight[pool.submit(fn, item[1])] = item[0]
                if not in_flight:
                    break
                done, _ = wait(list(in_flight), return_when=FIRST_COMPLETED)
                for fut in done:
                    _hand_over(fut, in_flight.pop(fut), on_done, failures, queue)
        finally:
            for fut in in_flight:
                fut.cancel()
    return failures
