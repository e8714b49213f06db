"""Campaign speed: the paper campaign on 1 and on 2 workers, wall time, time per case, speed-up.

    python benchmarks/bench_campaign.py            # the full paper campaign, twice
    python benchmarks/bench_campaign.py --quick    # the --quick campaign (CI smoke test)

Targets (issue 4): the full default campaign in <= 120 s wall on this 2-core machine, a
parallel speed-up >= 1.7 on 2 workers, --quick in <= 20 s. The figures are printed; nothing
is asserted here beyond the exit code (1 if a target is missed).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def _run(args: list[str], out: Path) -> tuple[float, float]:
    """Wall time of the whole command and of its ride phase (as the command prints it)."""
    t0 = time.perf_counter()
    cmd = [sys.executable, str(ROOT / "scripts" / "run_campaign.py"), *args]
    proc = subprocess.run(
        [*cmd, "--out", str(out), "--no-progress"], check=True, capture_output=True, text=True
    )
    total = time.perf_counter() - t0
    rides = re.search(r"skipped, ([0-9.]+) s;", proc.stdout)
    return total, float(rides.group(1))


def _case_walls(out: Path) -> np.ndarray:
    with h5py.File(out / "results.h5", "r") as f:
        return np.array([g.attrs["wall_s"] for g in f["cases"].values()])


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true")
    args = p.parse_args(argv)
    extra = ["--quick"] if args.quick else []
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        walls, rides = {}, {}
        for workers in (2, 1):
            out = Path(tmp) / f"w{workers}"
            walls[workers], rides[workers] = _run([*extra, "--workers", str(workers)], out)
            per_case = _case_walls(out)
            print(
                f"{workers} worker(s): {walls[workers]:6.1f} s wall ({rides[workers]:.1f} s "
                f"rides, {walls[workers] - rides[workers]:.1f} s post-processing and report) "
                f"for {per_case.size} cases; ride wall per case mean "
                f"{1e3 * per_case.mean():.1f} ms, max {1e3 * per_case.max():.1f} ms"
            )
        again, _ = _run([*extra, "--workers", "2"], Path(tmp) / "w2")
        print(f"rerun with everything stored (resume): {again:.1f} s")
    speedup = rides[1] / rides[2]
    print(
        f"parallel speed-up of the ride phase on 2 workers: {speedup:.2f} (target >= 1.7); "
        f"whole command {walls[1] / walls[2]:.2f} (post-processing is serial)"
    )
    limit = 20.0 if args.quick else 120.0
    print(f"2-worker wall {walls[2]:.1f} s (target <= {limit:g} s)")
    if walls[2] > limit:
        ok = False
    if not args.quick and speedup < 1.7:
        ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
