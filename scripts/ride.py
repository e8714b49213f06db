"""Run one ride of the MuJoCo vehicle and write it to HDF5.

Examples::

    python scripts/ride.py --vehicle base --speed 12 --road harmonic --amplitude 0.015 \
        --frequency 1.79 --duration 30 --out ride.h5
    python scripts/ride.py --vehicle base --speed 12 --road random --seed 3 --duration 150
    python scripts/ride.py --vehicle v4 --speed 8 --road measured.csv --duration 60
    python scripts/ride.py --vehicle base --write-mjcf base.xml --quick
    python scripts/ride.py --mode drive --wheel-radius --horizontal-forces --road random

Prints a one-line summary (pitch RMS, steady amplitude for harmonic input, share of time
each tyre was off the ground). ``--quick`` runs 2 s (the CI smoke test).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from porpoise.models import (
    DEFAULT_INTEGRATOR,
    DEFAULT_TIMESTEP_S,
    DriveOptions,
    Integrator,
    Mode,
    build_mjcf,
    load_vehicle,
)
from porpoise.postproc import summarize_ride
from porpoise.roads import DEFAULT_AMPLITUDE_M, HarmonicRoad, MeasuredRoad, RandomRoad
from porpoise.sim import DEFAULT_OUTPUT_RATE_HZ, RideConfig, run_ride, write_ride


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--vehicle", default="base", help="bundled name (base, v1..v5) or .toml path")
    p.add_argument("--speed", type=float, default=12.0, help="speed V [m/s]")
    p.add_argument("--road", default="harmonic", help="'harmonic', 'random' or a CSV file")
    p.add_argument(
        "--amplitude",
        type=float,
        default=DEFAULT_AMPLITUDE_M,
        help="harmonic amplitude [m] (default 0.015)",
    )
    g = p.add_mutually_exclusive_group()
    g.add_argument("--frequency", type=float, help="harmonic input frequency [Hz]")
    g.add_argument("--wavelength", type=float, help="harmonic wavelength [m]")
    p.add_argument("--seed", type=int, default=1, help="random road seed")
    p.add_argument("--duration", type=float, default=30.0, help="simulated time [s]")
    p.add_argument("--timestep", type=float, default=DEFAULT_TIMESTEP_S, help="MuJoCo step [s]")
    p.add_argument(
        "--integrator", choices=[i.name for i in Integrator], default=DEFAULT_INTEGRATOR.name
    )
    p.add_argument(
        "--output-rate",
        type=float,
        default=DEFAULT_OUTPUT_RATE_HZ,
        help="output sample rate [Hz]; must divide 1/timestep",
    )
    p.add_argument("--mode", choices=[m.value for m in Mode], default="rig", help="rig or drive")
    p.add_argument("--wheel-radius", action="store_true", help="drive: rigid-disc contact")
    p.add_argument(
        "--horizontal-forces", action="store_true", help="drive: exact geometry (road normal)"
    )
    p.add_argument("--drive-at-ground", action="store_true", help="drive: speed servo at the road")
    p.add_argument("--out", type=Path, help="HDF5 file to write")
    p.add_argument("--write-mjcf", type=Path, help="also write the MJCF model to this file")
    p.add_argument("--quick", action="store_true", help="2 s ride (smoke test)")
    return p


def _road(args, wheelbase_m: float):
    """The road and the front wheel's start distance [m]."""
    if args.road == "harmonic":
        if args.wavelength is not None:
            return HarmonicRoad(args.wavelength, args.amplitude), 0.0
        freq = args.frequency if args.frequency is not None else 1.79
        return HarmonicRoad.from_frequency(freq, args.speed, args.amplitude), 0.0
    if args.road == "random":
        # Road on [0, L]: the rear wheel starts at 0, the front (a + b) ahead of it.
        length = math.ceil(args.speed * args.duration + wheelbase_m + 1.0)
        return RandomRoad.paper(args.seed, length_m=float(max(length, 31))), wheelbase_m
    return MeasuredRoad(args.road), wheelbase_m


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    if args.quick:
        args.duration = 2.0
    vehicle = load_vehicle(args.vehicle)
    integrator = Integrator[args.integrator]
    mode = Mode(args.mode)
    drive = DriveOptions(
        wheel_radius=args.wheel_radius,
        horizontal_forces=args.horizontal_forces,
        drive_at_ground=args.drive_at_ground,
    )
    if mode is Mode.RIG and drive != DriveOptions():
        raise SystemExit("--wheel-radius, --horizontal-forces, --drive-at-ground need --mode drive")
    if args.write_mjcf:
        xml = build_mjcf(vehicle, args.timestep, integrator, mode=mode, drive=drive)
        args.write_mjcf.write_text(xml)
    road, start = _road(args, vehicle.wheelbase_m)
    config = RideConfig(
        vehicle=vehicle,
        road=road,
        speed_m_s=args.speed,
        duration_s=args.duration,
        output_rate_hz=args.output_rate,
        timestep_s=args.timestep,
        integrator=integrator,
        start_distance_m=start,
        mode=mode,
        drive=drive,
    )
    result = run_ride(config)
    if args.out:
        write_ride(args.out, result)
    print(summarize_ride(result).line())
    return 0


if __name__ == "__main__":
    sys.exit(main())
