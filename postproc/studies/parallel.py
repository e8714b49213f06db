"""Post-processing on several cores: figures rendered and independent analyses run by worker
processes while the report goes on.

:func:`post_pool` gives a :class:`PostPool` of ``workers`` processes (forked from the caller,
so they start with everything imported). Inside it every
:func:`~porpoise.postproc.figures.save_figure` hands its PNG to the pool
(:func:`~porpoise.postproc.figures.rendering_with`: the PNG is most of a figure's cost), and
:meth:`PostPool.map` runs independent pieces of analysis (one per vehicle, say) in order.
Leaving the block waits for every PNG: an error in a worker (or a worker that died) is raised
there, naming the file. With ``workers = 1`` everything runs in the caller, as before.

The numbers do not depend on the number of workers: the same functions run on the same
inputs; only where they run changes (tests compare the report's CSV files of 1 and 2
workers).
"""

from __future__ import annotations

import importlib
import multiprocessing
import signal
from concurrent.futures import Future, ProcessPoolExecutor
from contextlib import contextmanager

from porpoise.postproc.figures import render_png, rendering_with

__all__ = ["ANALYSIS_MODULES", "PostPool", "post_pool", "preload_analysis_modules"]


class PostPool:
    """Where post-processing runs: the caller (``executor`` None) or worker processes."""

    def __init__(self, executor: ProcessPoolExecutor | None):
        self.executor = executor
        self.pending: list = []

    @property
    def workers(self) -> int:
        return 1 if self.executor is None else self.executor._max_workers

    def map(self, fn, items) -> list:
        """``[fn(x) for x in items]``, on the workers (``fn`` a module-level function)."""
        items = list(items)
        if self.executor is None or len(items) < 2:
            return [fn(x) for x in items]
        return list(self.executor.map(fn, items))

    def submit(self, fn, *args) -> Future:
        """``fn(*args)`` started on a worker (``fn`` a module-level function); with no
        workers run here, now. A future of its result (or of what it raised)."""
        if self.executor is not None:
            return self.executor.submit(fn, *args)
        done: Future = Future()
        try:
            done.set_result(fn(*args))
        except Exception as exc:  # noqa: BLE001 - raised by result(), as from a worker
            done.set_exception(exc)
        return done

    def _render(self, figure_bytes: bytes, png: str, dpi: float) -> None:
        self.pending.append((png, self.executor.submit(render_png, figure_bytes, png, dpi)))

    def wait(self) -> None:
        """Every PNG handed over so far is written (or the first failure is raised)."""
        pending, self.pending = self.pending, []
        for png, future in pending:
            try:
                future.result()
            except Exception as exc:
                raise RuntimeError(f"rendering {png} failed in a worker: {exc}") from exc


#: scipy's submodules that the analyses import where they use them (each of them takes up
#: to a second to import, so that ``--help``, a bad argument or a ride does not pay for them).
ANALYSIS_MODULES = (
    "scipy.integrate",
    "scipy.interpolate",
    "scipy.optimize",
    "scipy.signal",
    "scipy.stats",
)


def preload_analysis_modules() -> None:
    """Import :data:`ANALYSIS_MODULES` into this process, before it forks workers: imported
    in each worker instead, they would cost every worker the same seconds."""
    for name in ANALYSIS_MODULES:
        importlib.import_module(name)


def _context():
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if "fork" in methods else "spawn")


@contextmanager
def post_pool(workers: int = 1):
    """A :class:`PostPool` of ``workers`` processes for the block (1: the caller itself)."""
    if workers <= 1:
        yield PostPool(None)
        return
    preload_analysis_modules()  # once, here: the forked workers inherit them
    with ProcessPoolExecutor(
        workers, mp_context=_context(), initializer=_ignore_sigint
    ) as executor:
        pool = PostPool(executor)
        with rendering_with(pool._render):
            try:
                yield pool
            except BaseException:
                # Ctrl-C, SIGTERM or a failure in the block: the tasks not yet started (PNGs,
                # analyses) are dropped; leaving the executor still waits for the ones running.
                executor.shutdown(wait=False, cancel_futures=True)
                raise
            pool.wait()


def _ignore_sigint() -> None:
    """A worker's start: Ctrl-C reaches the whole process group, and the caller decides (as
    the ride workers do, porpoise.sim.workers); a worker's own KeyboardInterrupt would print
    its traceback. SIGTERM ends a worker plainly: a handler of the caller's, inherited through
    the fork (run_campaign.py raises on it), would raise inside the worker's task."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
