"""Speed of a ride: 150 s in the default mode against a bare ``mj_step`` loop, same model, same run.

Targets (issue 3): the ride takes <= 1.5 s wall on one core, and its steps/s are >= 0.8 of a
bare Python ``mj_step`` loop on the same model (no inputs set, no outputs read). Prints both
and the ratio; exits 1 if a target is missed. ``--quick`` runs 15 s (CI smoke test).

    python benchmarks/bench_ride.py [--quick] [--repeat 3]
"""

from __future__ import annotations

import argparse
import sys
import time

import mujoco

from porpoise.models import load_vehicle
from porpoise.models.mjcf import build_model
from porpoise.roads import HarmonicRoad
from porpoise.sim import RideConfig, run_ride

TARGET_WALL_S = 1.5
TARGET_RATIO = 0.8


def bare_step_rate(model: mujoco.MjModel, n_steps: int) -> float:
    """Steps per second of a plain ``mj_step`` loop [1/s]."""
    data = mujoco.MjData(model)
    t0 = time.perf_counter()
    for _ in range(n_steps):
        mujoco.mj_step(model, data)
    return n_steps / (time.perf_counter() - t0)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="15 s ride instead of 150 s")
    p.add_argument("--repeat", type=int, default=3, help="best of N timings")
    args = p.parse_args(argv)
    duration = 15.0 if args.quick else 150.0
    vehicle = load_vehicle("base")
    # The paper's nonlinear case: 15 mm at the pitch resonance, 12 m/s (lift-off included).
    config = RideConfig(vehicle, HarmonicRoad.from_frequency(1.79, 12.0, 0.015), 12.0, duration)
    model = build_model(vehicle, config.timestep_s, config.integrator)
    run_ride(RideConfig(vehicle, config.road, 12.0, 1.0))  # warm-up (imports, allocation)
    wall, bare = [], []
    for _ in range(max(1, args.repeat)):
        t0 = time.perf_counter()
        run_ride(config)
        wall.append(time.perf_counter() - t0)
        bare.append(bare_step_rate(model, min(config.n_steps, 100_000)))
    best = min(wall)
    ride_rate = config.n_steps / best
    bare_rate = max(bare)
    ratio = ride_rate / bare_rate
    scaled = best * 150.0 / duration
    print(
        f"ride {duration:g} s simulated ({config.n_steps} steps, dt = {config.timestep_s} s, "
        f"{config.integrator.name}): {best:.3f} s wall ({scaled:.3f} s per 150 s), "
        f"{ride_rate / 1e3:.0f} k steps/s; bare mj_step loop {bare_rate / 1e3:.0f} k steps/s; "
        f"ratio {ratio:.2f} (targets: <= {TARGET_WALL_S} s per 150 s, ratio >= {TARGET_RATIO})"
    )
    return 0 if scaled <= TARGET_WALL_S and ratio >= TARGET_RATIO else 1


if __name__ == "__main__":
    sys.exit(main())
