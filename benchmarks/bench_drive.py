"""Speed of the travelling modes: a 150 s ride in drive and Fiala mode against the rig's.

Targets: drive <= 3x rig wall time (issue 5), the full Fiala model <= 3x rig (issue 11).
Runs the paper's random road (seed 1) at 12 m/s with the drive-mode switches all off and all
on (wheel radius, horizontal forces), and the Fiala mode with both axles driven, best of N.
Prints the walls and ratios; exits 1 if a ratio exceeds its target. ``--quick``: 15 s rides.

    python benchmarks/bench_drive.py [--quick] [--repeat 3]
"""

from __future__ import annotations

import argparse
import math
import sys
import time

from porpoise.models import DrivenAxles, DriveOptions, Mode, load_vehicle
from porpoise.roads import RandomRoad
from porpoise.sim import RideConfig, run_ride

TARGET_RATIO = 3.0


def _best_wall(config: RideConfig, repeat: int) -> float:
    best = math.inf
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        run_ride(config)
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="15 s rides instead of 150 s")
    p.add_argument("--repeat", type=int, default=3, help="best of N timings")
    args = p.parse_args(argv)
    duration, speed = (15.0 if args.quick else 150.0), 12.0
    v = load_vehicle("base")
    road = RandomRoad.paper(1, length_m=math.ceil(speed * duration + v.wheelbase_m + 2.0))
    kw = dict(start_distance_m=v.wheelbase_m)
    rig = RideConfig(v, road, speed, duration, **kw)
    run_ride(RideConfig(v, road, speed, 1.0, **kw))  # warm-up (imports, allocation)
    run_ride(RideConfig(v, road, speed, 1.0, mode=Mode.DRIVE, **kw))
    run_ride(RideConfig(v, road, speed, 1.0, mode=Mode.FIALA, **kw))  # builds the plugin
    wall_rig = _best_wall(rig, args.repeat)
    print(f"rig   {duration:g} s ride: {wall_rig:.3f} s wall")
    ok = True
    for label, mode, opts in (
        ("drive, switches off", Mode.DRIVE, DriveOptions()),
        ("drive, wheel radius + horizontal forces", Mode.DRIVE, DriveOptions(True, True)),
        ("fiala, both axles driven", Mode.FIALA, DriveOptions(driven_axles=DrivenAxles.BOTH)),
    ):
        cfg = RideConfig(v, road, speed, duration, mode=mode, drive=opts, **kw)
        wall = _best_wall(cfg, args.repeat)
        ratio = wall / wall_rig
        ok &= ratio <= TARGET_RATIO
        print(f"{label}: {wall:.3f} s wall, ratio {ratio:.2f} (target <= {TARGET_RATIO})")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
