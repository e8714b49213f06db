"""Campaign speed: the paper campaign on 1 and on 2 workers, wall time, time per case, speed-up.

    python benchmarks/bench_campaign.py            # the full paper campaign, twice
    python benchmarks/bench_campaign.py --quick    # the --quick campaign (CI smoke test)

Targets (issue 4): the full default campaign in <= 120 s wall on this 2-core machine, a
parallel speed-up >= 1.7 on 2 workers, --quick in <= 20 s. The figures are printed; nothing
is asserted here beyond the exit code (1 if a target is missed).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def _run(args: list[str], out: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run(
        [
            sys.executable,
            str(ROOT / "scripts" / "run_campaign.py"),
            *args,
            "--out",
            str(out),
            "--no-progress",
        ],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return time.perf_counter() - t0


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
        walls = {}
        for workers in (2, 1):
            out = Path(tmp) / f"w{workers}"
            walls[workers] = _run([*extra, "--workers", str(workers)], out)
            per_case = _case_walls(out)
            print(
                f"{workers} worker(s): {walls[workers]:6.1f} s wall for {per_case.size} "
                f"cases; ride wall per case mean {1e3 * per_case.mean():.1f} ms, "
                f"max {1e3 * per_case.max():.1f} ms, sum {per_case.sum():.1f} s"
            )
        again = _run([*extra, "--workers", "2"], Path(tmp) / "w2")
        print(f"rerun with everything stored (resume): {again:.1f} s")
    speedup = walls[1] / walls[2]
    print(f"parallel speed-up on 2 workers (whole command): {speedup:.2f} (target >= 1.7)")
    limit = 20.0 if args.quick else 120.0
    print(f"2-worker wall {walls[2]:.1f} s (target <= {limit:g} s)")
    if walls[2] > limit:
        ok = False
    if not args.quick and speedup < 1.7:
        ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
