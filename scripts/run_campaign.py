"""Run a campaign: every ride, the cross-validation against the linear model, the report.

    python scripts/run_campaign.py                      # the paper (campaigns/paper.toml)
    python scripts/run_campaign.py --quick              # smoke test, seconds
    python scripts/run_campaign.py --config my.toml --out out/my --workers 2
    python scripts/run_campaign.py --scheduler tcp://HOST:8786   # on a Dask cluster

Rerunning the same command skips finished cases; killing it loses only the cases in flight.
Writes DIR/results.h5, DIR/summary.csv, DIR/report.html and DIR/figures/.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from porpoise.postproc.studies import format_summary, report_campaign
from porpoise.scripts import _cli
from porpoise.sim import (
    ResultsStore,
    SchedulerError,
    campaign_path,
    check_scheduler_address,
    connect_scheduler,
    default_workers,
    load_campaign,
    run_campaign,
)


def _scheduler_address(text: str) -> str:
    try:
        return check_scheduler_address(text)
    except SchedulerError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _parser() -> _cli.ArgumentParser:
    p = _cli.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--config", type=Path, help="campaign TOML (default campaigns/paper.toml)")
    p.add_argument("--out", type=Path, help="output directory (default out/<campaign name>)")
    p.add_argument(
        "--workers",
        type=_cli.at_least(1),
        default=None,
        help="local worker processes (default: the machine's cores)",
    )
    p.add_argument(
        "--scheduler", type=_scheduler_address, help="Dask scheduler address tcp://HOST:PORT"
    )
    p.add_argument(
        "--scheduler-timeout",
        type=_cli.positive("s"),
        default=10.0,
        help="seconds to wait for the scheduler before giving up (default 10)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="cut-down campaign for smoke tests (campaigns/quick.toml)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    if args.quick and args.config:
        parser.error("argument --quick: not allowed with --config; allowed: one of them")
    source = "quick" if args.quick else args.config
    with _cli.refuse_bad_values(parser, "--config"):
        config = load_campaign(source)
        cases = config.cases()
    for case in cases:  # every road is constructible before anything runs
        with _cli.refuse_bad_values(parser, f"--config {campaign_path(source)} ({case.label})"):
            case.road()
    out = args.out or Path("out") / config.name
    _cli.check_output_dir(parser, "--out", out)
    client = None
    if args.scheduler is not None:
        try:
            client = connect_scheduler(args.scheduler, timeout_s=args.scheduler_timeout)
        except SchedulerError as exc:
            parser.error(f"argument --scheduler: {exc}")
    workers = args.workers if args.workers is not None else default_workers()
    store = ResultsStore(out)
    where = f"Dask scheduler {args.scheduler}" if client else f"{workers} worker(s)"
    print(f"campaign {config.name}: {len(cases)} cases on {where} -> {out}")
    t0 = time.perf_counter()
    try:
        run = run_campaign(
            config, store, workers=workers, client=client, progress=not args.no_progress
        )
    finally:
        if client is not None:
            client.close()
    t_rides = time.perf_counter() - t0
    timings = {
        "cases": run.n_cases,
        "run now": run.n_run,
        "skipped (already stored)": run.n_skipped,
        "rides wall [s]": f"{t_rides:.1f}",
        "parallel speed-up": f"{run.parallel_speedup:.2f}" if run.n_run else "-",
    }
    if run.failures:
        for case, error in run.failures:
            print(f"FAILED {case.label}: {error}", file=sys.stderr)
        print(
            f"{len(run.failures)} case(s) failed; the others are stored in {store.path}. "
            "Fix the cause and rerun: finished cases are skipped.",
            file=sys.stderr,
        )
        return 1
    outputs = report_campaign(store, config, timings=timings, workers=workers)
    print(format_summary(outputs.analysis))
    print(
        f"rides: {run.n_run} run, {run.n_skipped} skipped, {t_rides:.1f} s; total "
        f"{time.perf_counter() - t0:.1f} s"
    )
    print(f"report: {outputs.report}\nsummary: {outputs.summary_csv}\nresults: {store.path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
