"""Campaign speed, end to end: the paper campaign, the rig-only paper campaign, --quick.

    python benchmarks/bench_campaign.py            # all three, on the machine's cores
    python benchmarks/bench_campaign.py --quick    # --quick only (a smoke test)

Each is the real command (``scripts/run_campaign.py``) in a fresh output folder; printed per
campaign: cases, simulated seconds, wall time of the whole command, of its ride phase and of
the rest (post-processing and report), and vehicle-steps per second of the ride phase; then
a rerun with everything stored (resume).

- **paper**: ``campaigns/paper.toml`` as it stands (rig and full Fiala model, up and down
  sweeps at every speed, singles in the coexistence band, the random road).
- **rig-only paper**: the same file with the rig only, no sweeps, every frequency a single
  ride (the paper campaign before the lift-off dynamics and multibody issues: 576 harmonic
  rides and 12 random rides of 150 s).
- **rig paper with sweeps**: the same file with the rig only, sweeps and singles as they stand
  (the paper campaign after the lift-off dynamics issue, before the multibody one: 1260 rides).
- **--quick**: ``--quick`` without ``--workers`` (a small campaign runs in-process).

Targets (issue 13): paper <= 20 s, rig-only paper <= 15 s, --quick <= 5 s on this 2-core
machine; issue 10: the rig paper with sweeps <= 2 minutes; issue 11: the paper campaign with
all its models <= 3 minutes (the tighter 20 s is the one checked). The figures are printed;
the exit code is 1 if a target is missed.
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

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "campaigns" / "paper.toml"
TARGETS_S = {"paper": 20.0, "rig-only paper": 15.0, "rig paper with sweeps": 120.0, "--quick": 5.0}


def rig_only_paper(text: str) -> str:
    """campaigns/paper.toml with the rig only, no sweeps, every frequency a single ride."""
    text = re.sub(r"(?m)^models = .*\n", "", text)  # the default mode: rig
    text = re.sub(r"(?m)^\[drive\][^\[]*", "", text)  # the full model's drive only
    text = re.sub(r'(?m)^sweep = "[a-z-]+"', 'sweep = "none"', text)
    text = re.sub(r"(?m)^singles = \[.*\]\s*$", "", text)
    return text


def rig_paper_with_sweeps(text: str) -> str:
    """campaigns/paper.toml with the rig only (its sweeps and singles as they stand)."""
    text = re.sub(r"(?m)^models = .*\n", "", text)
    return re.sub(r"(?m)^\[drive\][^\[]*", "", text)


def _run(args: list[str], out: Path) -> dict:
    """The command's wall time and what it printed about its rides."""
    cmd = [sys.executable, str(ROOT / "scripts" / "run_campaign.py"), *args]
    t0 = time.perf_counter()
    proc = subprocess.run(
        [*cmd, "--out", str(out), "--no-progress"], capture_output=True, text=True, check=False
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    rides = float(re.search(r"skipped, ([0-9.]+) s;", proc.stdout).group(1))
    where = re.search(r"cases on (.+?) ->", proc.stdout).group(1)
    return {"wall_s": wall, "rides_s": rides, "where": where}


def _simulated(out: Path) -> tuple[int, float, float]:
    """Cases, simulated seconds and vehicle-steps of the stored rides."""
    import json

    n, sim, steps = 0, 0.0, 0.0
    with h5py.File(out / "results.h5", "r") as f:
        for g in f["cases"].values():
            ride = json.loads(g.attrs["ride"])
            stop = json.loads(g.attrs["stop"])
            n += 1
            sim += stop["stopped_s"]
            steps += stop["stopped_s"] / ride["timestep_s"]
    return n, sim, steps


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="--quick only")
    p.add_argument("--only", choices=list(TARGETS_S), help="one campaign only")
    args = p.parse_args(argv)
    ok = True
    with tempfile.TemporaryDirectory() as tmp:
        rig_toml = Path(tmp) / "paper_rig.toml"
        rig_toml.write_text(rig_only_paper(PAPER.read_text()))
        sweeps_toml = Path(tmp) / "paper_rig_sweeps.toml"
        sweeps_toml.write_text(rig_paper_with_sweeps(PAPER.read_text()))
        runs = {"--quick": ["--quick"]}
        if not args.quick:
            runs = {
                "paper": [],
                "rig-only paper": ["--config", str(rig_toml)],
                "rig paper with sweeps": ["--config", str(sweeps_toml)],
            } | runs
        if args.only:
            runs = {args.only: runs[args.only]}
        for name, extra in runs.items():
            out = Path(tmp) / re.sub(r"\W+", "_", name)
            r = _run(extra, out)
            n, sim, steps = _simulated(out)
            again = _run(extra, out)
            target = TARGETS_S[name]
            met = r["wall_s"] <= target
            ok &= met
            print(
                f"{name}: {n} cases, {sim:.0f} s simulated, on {r['where']}: {r['wall_s']:.1f} s "
                f"wall ({r['rides_s']:.1f} s rides, {r['wall_s'] - r['rides_s']:.1f} s start-up, "
                f"post-processing and report); {steps / r['rides_s'] / 1e6:.2f} M "
                f"vehicle-steps/s in the ride phase; rerun with everything stored "
                f"{again['wall_s']:.1f} s; target <= {target:g} s: {'met' if met else 'missed'}"
            )
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
