"""Run a campaign: every ride, the cross-validation against the linear model, the report.

    python scripts/run_campaign.py                      # the paper (campaigns/paper.toml)
    python scripts/run_campaign.py --quick              # smoke test, seconds
    python scripts/run_campaign.py --config my.toml --out out/my --workers 2
    python scripts/run_campaign.py --scheduler tcp://HOST:8786   # on a Dask cluster

Rerunning the same command skips finished cases; killing it loses only the cases in flight.
Writes DIR/results.h5, DIR/summary.csv, DIR/report.html and DIR/figures/.

Exit status: 0 done; 1 some cases failed, the disk is full or the Dask scheduler was lost
(every finished case is kept: rerun); 2 a bad value, refused before any ride; 130 / 143
stopped by Ctrl-C / SIGTERM (finished cases kept).
"""

from __future__ import annotations

import argparse
import logging
import shutil
import signal
import sys
import threading
import time
import warnings
from contextlib import contextmanager
from pathlib import Path

from porpoise.postproc.studies import check_postprocessing, format_summary, report_campaign
from porpoise.scripts import _cli
from porpoise.sim import (
    DISK_FULL_ERRNOS,
    BudgetError,
    FolderBusyError,
    OtherCampaignError,
    ResultsStore,
    RunStopped,
    SchedulerError,
    SchedulerLostError,
    SettingWarning,
    StoreFullError,
    campaign_keys,
    campaign_path,
    campaign_warnings,
    check_scheduler_address,
    connect_scheduler,
    default_workers,
    estimate_budget,
    keep_freed_memory,
    load_campaign,
    request_stop,
    run_campaign,
    stop_requested,
)


def _scheduler_address(text: str) -> str:
    try:
        return check_scheduler_address(text)
    except SchedulerError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


#: Without --workers, a campaign whose rides are estimated (batched, in one process) under
#: this [s] runs in this process: worker processes take 1.5-3.6 s to start (measured, the
#: forkserver importing numpy, scipy and MuJoCo), more than two workers save on such rides.
_IN_PROCESS_BELOW_S = 4.0


def _parser() -> _cli.ArgumentParser:
    p = _cli.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--config", type=Path, help="campaign TOML (default campaigns/paper.toml)")
    p.add_argument("--out", type=Path, help="output directory (default out/<campaign name>)")
    p.add_argument(
        "--workers",
        type=_cli.at_least(1),
        default=None,
        help="local worker processes (default: the machine's cores, or 1 for a campaign "
        f"whose rides are estimated under {_IN_PROCESS_BELOW_S:g} s in one process)",
    )
    p.add_argument(
        "--scheduler", type=_scheduler_address, help="Dask scheduler address tcp://HOST:PORT"
    )
    p.add_argument(
        "--scheduler-timeout",
        type=_cli.positive("s"),
        default=10.0,
        help="seconds to wait for the scheduler, at the start and when it goes away (default 10)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="cut-down campaign for smoke tests (campaigns/quick.toml)",
    )
    p.add_argument(
        "--replace",
        action="store_true",
        help="--out holds another campaign's results: move them into DIR/replaced/ and run",
    )
    p.add_argument(
        "--force", action="store_true", help="run a campaign over the budget limits anyway"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


class _Stopped(BaseException):
    """SIGTERM outside the rides (the report): unwinds like Ctrl-C."""


_IN_RIDES = [False]


@contextmanager
def _sigterm_unwinds():
    """SIGTERM stops the run like Ctrl-C: during the rides through the executor's stop flag
    (its loop looks every 50 ms; finished cases are consolidated, workers stopped), else by
    raising."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        request_stop()
        if not _IN_RIDES[0]:
            raise _Stopped()

    old = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)
        request_stop(False)


@contextmanager
def _holding(parser, store: ResultsStore):
    """The folder's lock, or one line naming the run that holds it (exit 2)."""
    lock = store.locked()
    try:
        lock.__enter__()
    except FolderBusyError as exc:
        parser.error(f"argument --out: {exc}")
    try:
        yield
    finally:
        lock.__exit__(None, None, None)


def _fail(parser, text: str, status: int = 1) -> int:
    print(f"{parser.prog}: error: {' '.join(text.split())}", file=sys.stderr)
    return status


def main(argv=None) -> int:
    parser = _parser()
    keep_freed_memory()  # the report reads the whole campaign back (porpoise.sim.runtime)
    with _cli.one_line_warnings(parser), _sigterm_unwinds():
        return _main(parser, parser.parse_args(argv))


def _main(parser, args) -> int:
    if args.quick and args.config:
        parser.error("argument --quick: not allowed with --config; allowed: one of them")
    source = "quick" if args.quick else args.config
    with _cli.refuse_bad_values(parser, "--config"):
        config = load_campaign(source)
        check_postprocessing(config)
    for text in campaign_warnings(config):
        warnings.warn(text, SettingWarning, stacklevel=2)
    out = args.out or Path("out") / config.name  # a safe file name (sim.preflight)
    _cli.check_output_dir(parser, "--out", out)
    client = None
    if args.scheduler is not None:
        try:
            client = connect_scheduler(args.scheduler, timeout_s=args.scheduler_timeout)
        except SchedulerError as exc:
            parser.error(f"argument --scheduler: {exc}")
    with _one_line_dask_logs(parser, client is not None):
        try:
            return _with_client(parser, args, config, source, out, client)
        finally:
            if client is not None:
                client.close()


class _OneLineLog(logging.Formatter):
    """A log record of Dask as one line: level, message and the exception's last line."""

    def __init__(self, prog: str):
        super().__init__()
        self.prog = prog

    def format(self, record: logging.LogRecord) -> str:
        text = record.getMessage()
        if record.exc_info and record.exc_info[1] is not None:
            exc = record.exc_info[1]
            text = f"{text} ({type(exc).__name__}: {exc})"
        return f"{self.prog}: dask {record.levelname.lower()}: {' '.join(text.split())}"


@contextmanager
def _one_line_dask_logs(parser, active: bool):
    """Dask's own log lines (a lost connection logs tracebacks) one line each, while on."""
    if not active:
        yield
        return
    formatter = _OneLineLog(parser.prog)
    saved = []
    for name in ["distributed", *logging.root.manager.loggerDict]:
        if name.split(".")[0] != "distributed":
            continue
        for handler in logging.getLogger(name).handlers:
            saved.append((handler, handler.formatter))
            handler.setFormatter(formatter)
    try:
        yield
    finally:
        for handler, old in saved:
            handler.setFormatter(old)


def _with_client(parser, args, config, source, out, client) -> int:
    workers = args.workers if args.workers is not None else default_workers()
    # The report's figures and analyses run on processes forked from this one (no imports to
    # repeat): as many as there are workers, also when the rides run in this process.
    report_workers = workers
    parallel = sum(client.nthreads().values()) if client is not None else workers
    budget = estimate_budget(config, parallel, local=client is None)
    if args.workers is None and client is None and budget.batched_wall_s < _IN_PROCESS_BELOW_S:
        workers = parallel = 1  # small: starting workers would cost more than they save
        budget = estimate_budget(config, parallel)
    try:
        budget.check(str(campaign_path(source)), force=args.force)
    except BudgetError as exc:
        parser.error(f"argument --config: {exc}")
    print(budget.line())
    cases = config.cases()
    for case in cases:  # every road is constructible before anything runs
        with _cli.refuse_bad_values(parser, f"--config {campaign_path(source)} ({case.label})"):
            case.road()
    store = ResultsStore(out)
    free = shutil.disk_usage(store.out_dir).free
    if budget.stored_bytes > free:
        warnings.warn(
            f"--out {out}: the results may need up to {budget.stored_bytes / 2**20:.3g} MiB "
            f"and {free / 2**20:.3g} MiB are free; a full disk stops the run (resumable)",
            SettingWarning,
            stacklevel=2,
        )
    with _holding(parser, store):
        return _run(parser, args, config, store, workers, client, len(cases), report_workers)


def _run(parser, args, config, store, workers, client, n_cases, report_workers) -> int:
    where = f"Dask scheduler {args.scheduler}" if client else f"{workers} worker(s)"
    searches = len(config.onset_searches())
    also = f" and {searches} lift-off onset searches" if searches else ""
    print(f"campaign {config.name}: {n_cases} cases{also} on {where} -> {store.out_dir}")
    t0 = time.perf_counter()
    _IN_RIDES[0] = True
    try:
        run = run_campaign(
            config,
            store,
            workers=workers,
            client=client,
            progress=not args.no_progress,
            replace=args.replace,
            scheduler_timeout_s=args.scheduler_timeout,
            consolidate=False,  # the report writes results.h5, once
        )
    except OtherCampaignError as exc:
        parser.error(f"argument --out: {exc.text('--replace')}")
    except StoreFullError as exc:
        return _fail(parser, str(exc))
    except SchedulerLostError as exc:
        # The client's reconnection attempts go on logging as it closes: the line says it.
        for name in ["distributed", *logging.root.manager.loggerDict]:
            if name.split(".")[0] == "distributed":
                logging.getLogger(name).setLevel(logging.CRITICAL)
        return _fail(parser, str(exc))
    except KeyboardInterrupt:
        return _fail(parser, _stopped(store, "Ctrl-C"), 130)
    except (_Stopped, RunStopped):
        return _fail(parser, _stopped(store, "SIGTERM"), 143)
    finally:
        _IN_RIDES[0] = False
    if stop_requested():  # arrived as the last ride was stored
        _fold(store, config)
        return _fail(parser, _stopped(store, "SIGTERM"), 143)
    if run.replaced is not None:
        print(f"the other campaign's results were moved to {run.replaced}")
    t_rides = time.perf_counter() - t0
    timings = {
        "cases": run.n_cases,
        "run now": run.n_run,
        "skipped (already stored)": run.n_skipped,
        "rides wall [s]": f"{t_rides:.1f}",
    }
    # The rides' own stepping time over the phase's wall: with one worker the share of it
    # spent stepping (0.85 for --quick: the rest stores the cases), else the parallel speed-up.
    share = f"{run.parallel_speedup:.2f}" if run.n_run else "-"
    if client is None and workers == 1:
        timings["time stepping / rides wall (one worker)"] = share
    else:
        timings["parallel speed-up (time stepping / rides wall)"] = share
    if run.failures:
        _fold(store, config)
        for case, error in run.failures:
            print(f"FAILED {case.label}: {' '.join(error.split())}", file=sys.stderr)
        print(
            f"{len(run.failures)} case(s) failed; the others are stored in {store.out_dir}. "
            "Fix the cause and rerun: finished cases are skipped.",
            file=sys.stderr,
        )
        return 1
    try:
        outputs = report_campaign(store, config, timings=timings, workers=report_workers)
    except _Stopped:
        _fold(store, config)
        return _fail(parser, _stopped(store, "SIGTERM"), 143)
    except KeyboardInterrupt:  # as during the rides: one line, every ride kept
        _fold(store, config)
        return _fail(parser, _stopped(store, "Ctrl-C"), 130)
    except OSError as exc:
        if exc.errno not in DISK_FULL_ERRNOS:
            _report_failed(parser, store, config)
            raise
        return _fail(
            parser,
            f"no space left on the disk of {store.out_dir} writing the report "
            f"({exc.filename or exc.strerror}): every ride is stored; free space and rerun "
            "the same command: the rides are skipped and the report is written",
        )
    except Exception:  # a bug in the report: keep what the rides made, then its traceback
        _report_failed(parser, store, config)
        raise
    print(format_summary(outputs.analysis))
    print(
        f"rides: {run.n_run} run, {run.n_skipped} skipped, {t_rides:.1f} s; total "
        f"{time.perf_counter() - t0:.1f} s"
    )
    print(f"report: {outputs.report}\nsummary: {outputs.summary_csv}\nresults: {store.path}")
    return 0


def _report_failed(parser, store: ResultsStore, config) -> None:
    """After every ride, the report raised what no check foresaw: results.h5 is written
    without the derived results (what a rerun needs is in the shards either way) and the
    line says so before the traceback."""
    _fold(store, config)
    print(
        f"{parser.prog}: error: the report failed after every ride was stored; "
        f"{store.path} holds the rides (without derived results); a rerun skips them. The "
        "traceback below is a bug: please report it.",
        file=sys.stderr,
    )


def _fold(store: ResultsStore, config) -> None:
    """Write results.h5 on the way out after the rides (the report would have written it)."""
    try:
        store.consolidate(config.to_attrs(), keep_keys=campaign_keys(config, store))
    except OSError as exc:
        if exc.errno not in DISK_FULL_ERRNOS:
            raise  # a full disk: the shards hold every case, the next run writes it


def _stopped(store: ResultsStore, how: str) -> str:
    n = len(store.pending_keys())
    return (
        f"stopped by {how}: {n} finished case(s) are stored in {store.out_dir}; rerun the "
        "same command to go on (stored cases are skipped)"
    )


if __name__ == "__main__":
    sys.exit(main())
