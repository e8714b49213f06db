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
from porpoise.sim.campaign import CampaignConfigError, load_campaign
from porpoise.sim.campaign_run import run_campaign
from porpoise.sim.executor import SchedulerError, connect_scheduler, default_workers
from porpoise.sim.store import ResultsStore


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--config", type=Path, help="campaign TOML (default campaigns/paper.toml)")
    p.add_argument("--out", type=Path, help="output directory (default out/<campaign name>)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes (default: the machine's cores)",
    )
    p.add_argument("--scheduler", help="Dask scheduler address tcp://HOST:PORT")
    p.add_argument(
        "--scheduler-timeout",
        type=float,
        default=10.0,
        help="seconds to wait for the scheduler before giving up (default 10)",
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="cut-down campaign for smoke tests (campaigns/quick.toml)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.quick and args.config:
        print("error: give --quick or --config, not both", file=sys.stderr)
        return 2
    if args.workers is not None and args.workers < 1:
        print(f"error: --workers {args.workers} is out of range; allowed: >= 1", file=sys.stderr)
        return 2
    try:
        config = load_campaign("quick" if args.quick else args.config)
        cases = config.cases()
        for case in cases:  # every road is constructible before anything runs
            case.road()
    except (CampaignConfigError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    client = None
    if args.scheduler:
        try:
            client = connect_scheduler(args.scheduler, timeout_s=args.scheduler_timeout)
        except SchedulerError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 2
    workers = args.workers if args.workers is not None else default_workers()
    out = args.out or Path("out") / config.name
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
    outputs = report_campaign(store, config, timings=timings)
    print(format_summary(outputs.analysis))
    print(
        f"rides: {run.n_run} run, {run.n_skipped} skipped, {t_rides:.1f} s; total "
        f"{time.perf_counter() - t0:.1f} s"
    )
    print(f"report: {outputs.report}\nsummary: {outputs.summary_csv}\nresults: {store.path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
