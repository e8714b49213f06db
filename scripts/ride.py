"""Run one ride of the MuJoCo vehicle and write it to HDF5.

Examples::

    python scripts/ride.py --vehicle base --speed 12 --road harmonic --amplitude 0.015 \
        --frequency 1.79 --duration 30 --out ride.h5
    python scripts/ride.py --vehicle base --speed 12 --road random --seed 3 --duration 150
    python scripts/ride.py --vehicle v4 --speed 8 --road measured.csv --duration 60
    python scripts/ride.py --vehicle base --write-mjcf base.xml --quick
    python scripts/ride.py --mode drive --wheel-radius --horizontal-forces --road random
    python scripts/ride.py --mode fiala --driven-axles rear --drawbar-pull 20000 --out f.h5
    python scripts/ride.py --frequency 1.6 --start ramp --ramp-s 20 --duration 45

Prints a one-line summary (pitch RMS, steady amplitude for harmonic input, share of time
each tyre was off the ground). ``--quick`` runs 2 s (the CI smoke test).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

from porpoise.models import (
    DEFAULT_INTEGRATOR,
    DEFAULT_TIMESTEP_S,
    DrivenAxles,
    DriveOptions,
    Integrator,
    Mode,
    build_mjcf,
    load_vehicle,
    static_axle_loads,
)
from porpoise.postproc import summarize_ride
from porpoise.roads import (
    DEFAULT_AMPLITUDE_M,
    DEFAULT_MAX_WAVELENGTH_M,
    HarmonicRoad,
    MeasuredRoad,
    RampedRoad,
    RandomRoad,
    Start,
    ride_length_m,
    started_road,
)
from porpoise.scripts import _cli
from porpoise.sim import (
    DEFAULT_OUTPUT_RATE_HZ,
    DivergenceCause,
    RideConfig,
    RideDivergedError,
    SettingWarning,
    run_ride,
    setting_warnings,
    step_check,
    write_ride,
)

#: Where each field of the ride's dataclasses comes from on the command line.
OPTIONS = {
    "speed_m_s": "--speed",
    "duration_s": "--duration",
    "output_rate_hz": "--output-rate",
    "timestep_s": "--timestep",
    "amplitude_m": "--amplitude",
    "wavelength_m": "--wavelength",
    "freq_hz": "--frequency",
    "seed": "--seed",
    "driven_axles": "--driven-axles",
    "drawbar_pull_n": "--drawbar-pull",
}


def _parser() -> _cli.ArgumentParser:
    p = _cli.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--vehicle", default="base", help="bundled name (base, v1..v5) or .toml path")
    p.add_argument("--speed", type=_cli.positive("m/s"), default=12.0, help="speed V [m/s]")
    p.add_argument("--road", default="harmonic", help="'harmonic', 'random' or a CSV file")
    p.add_argument(
        "--amplitude",
        type=float,
        default=None,
        help="harmonic amplitude [m] (default 0.015)",
    )
    g = p.add_mutually_exclusive_group()
    g.add_argument("--frequency", type=_cli.positive("Hz"), help="harmonic input frequency [Hz]")
    g.add_argument("--wavelength", type=_cli.positive("m"), help="harmonic wavelength [m]")
    p.add_argument("--seed", type=_cli.at_least(0), default=None, help="random road seed (1)")
    p.add_argument("--duration", type=_cli.positive("s"), default=30.0, help="simulated time [s]")
    p.add_argument(
        "--timestep", type=_cli.positive("s"), default=DEFAULT_TIMESTEP_S, help="MuJoCo step [s]"
    )
    p.add_argument(
        "--integrator", choices=[i.name for i in Integrator], default=DEFAULT_INTEGRATOR.name
    )
    p.add_argument(
        "--output-rate",
        type=_cli.positive("Hz"),
        default=DEFAULT_OUTPUT_RATE_HZ,
        help="output sample rate [Hz]; must divide 1/timestep",
    )
    p.add_argument(
        "--mode", choices=[m.value for m in Mode], default="rig", help="rig, drive or fiala"
    )
    p.add_argument(
        "--start",
        choices=[s.value for s in Start],
        default=Start.ABRUPT.value,
        help="harmonic road entered abruptly or faded in over --ramp-s (default abrupt)",
    )
    p.add_argument(
        "--ramp-s", type=_cli.positive("s"), default=20.0, help="ramp duration [s] (default 20)"
    )
    p.add_argument("--wheel-radius", action="store_true", help="drive: rigid-disc contact")
    p.add_argument(
        "--horizontal-forces", action="store_true", help="drive: exact geometry (road normal)"
    )
    p.add_argument("--drive-at-ground", action="store_true", help="drive: speed servo at the road")
    p.add_argument(
        "--driven-axles",
        choices=[d.value for d in DrivenAxles],
        default=DrivenAxles.CG.value,
        help="fiala: speed controller torque at front, rear or both wheels, cg servo, or none",
    )
    p.add_argument(
        "--drawbar-pull", type=_cli.non_negative("N"), default=0.0, help="fiala: drawbar pull [N]"
    )
    p.add_argument(
        "--drawbar-height",
        type=_cli.non_negative("m"),
        default=DriveOptions().drawbar_height_m,
        help="fiala: drawbar height above the road [m]",
    )
    p.add_argument(
        "--rig-tyre-law",
        action="store_true",
        help="fiala: max(0, k d + c d') instead of the touch-only Fiala law",
    )
    p.add_argument("--out", type=Path, help="HDF5 file to write")
    p.add_argument("--write-mjcf", type=Path, help="also write the MJCF model to this file")
    p.add_argument("--quick", action="store_true", help="2 s ride (smoke test)")
    return p


def _road(parser, args, wheelbase_m: float):
    """The road and the front wheel's start distance [m]."""
    # An option of another road is refused, not ignored (--road random --frequency 1 rode the
    # random road and said nothing).
    given = [
        name
        for name, value in (
            ("--amplitude", args.amplitude),
            ("--frequency", args.frequency),
            ("--wavelength", args.wavelength),
        )
        if value is not None
    ]
    if args.road != "harmonic" and given:
        parser.error(
            f"argument {given[0]}: not allowed with --road {args.road}; allowed: "
            "--amplitude, --frequency and --wavelength with --road harmonic"
        )
    if args.road != "random" and args.seed is not None:
        parser.error(
            f"argument --seed: not allowed with --road {args.road}; allowed: --seed with "
            "--road random"
        )
    if args.amplitude is None:
        args.amplitude = DEFAULT_AMPLITUDE_M
    if args.seed is None:
        args.seed = 1
    if args.road == "harmonic":
        if args.wavelength is not None:
            road = HarmonicRoad(args.wavelength, args.amplitude)
        else:
            freq = args.frequency if args.frequency is not None else 1.79
            road = HarmonicRoad.from_frequency(freq, args.speed, args.amplitude)
        return started_road(road, Start(args.start), args.ramp_s, args.speed), 0.0
    if args.start != Start.ABRUPT.value:
        parser.error(
            f"argument --start: {args.start!r} is not allowed with --road {args.road}; "
            "allowed: --start ramp with the harmonic road"
        )
    # Roads on [0, L]: the rear wheel starts at 0, the front (a + b) ahead of it.
    if args.road == "random":
        # Long enough for the ride, and for the default band's longest wavelength.
        length = max(
            ride_length_m(args.speed, args.duration, wheelbase_m), DEFAULT_MAX_WAVELENGTH_M
        )
        return RandomRoad.paper(args.seed, length_m=length), wheelbase_m
    if not Path(args.road).is_file():
        parser.error(
            f"argument --road: {args.road!r} is not a file; allowed: harmonic, random or a "
            "CSV file of distance [m], height [m]"
        )
    road = MeasuredRoad(args.road)
    need = wheelbase_m + args.speed * args.duration
    if road.length_m < need:
        parser.error(
            f"argument --road: {args.road!r} holds {road.length_m:g} m of road; the ride needs "
            f"{need:g} m (wheelbase {wheelbase_m:g} m + --speed {args.speed:g} m/s x "
            f"--duration {args.duration:g} s); allowed: a longer profile, or a shorter ride"
        )
    return road, wheelbase_m


def main(argv=None) -> int:
    parser = _parser()
    with _cli.one_line_warnings(parser):
        return _main(parser, parser.parse_args(argv))


def _check_step(parser, args, vehicle, integrator, mode, road) -> None:
    """Refuse a step the vehicle is unstable at; warn about a questionable one."""
    check = step_check(vehicle, args.timestep, integrator, mode)
    if not check.stable:
        parser.error(
            f"argument --timestep: {args.timestep!r} is unstable for vehicle {vehicle.name} "
            f"with {integrator.name}: {check.describe()}; allowed: --timestep <= "
            f"{check.stable_below_s:.3g}"
        )
    # The harmonic input's frequency, whatever its start (a ramped road is not a HarmonicRoad).
    harmonic = road.road if isinstance(road, RampedRoad) else road
    freq = [args.speed / harmonic.wavelength_m] if isinstance(harmonic, HarmonicRoad) else []
    if freq and args.frequency is not None:
        freq = [args.frequency]  # as given: V / (V / f) lost its last digit (100 Hz -> 99.99...)
    nyquist = 0.5 * args.output_rate
    if freq and freq[0] >= nyquist:  # the recorded series would alias it: nothing to fit
        option = "--wavelength" if args.wavelength is not None else "--frequency"
        given = f"{args.wavelength!r} m (an input of {freq[0]:.6g} Hz at --speed {args.speed:g})"
        if args.wavelength is None:
            given = f"{freq[0]!r} Hz"
        parser.error(
            f"argument {option}: {given} is at or above the Nyquist frequency {nyquist:g} Hz "
            f"of --output-rate {args.output_rate:g}; allowed: an input below {nyquist:g} Hz, "
            "or a higher --output-rate"
        )
    for text in setting_warnings(
        vehicle, args.timestep, integrator, mode, freq, output_rate_hz=args.output_rate
    ):
        warnings.warn(text, SettingWarning, stacklevel=2)


def _main(parser, args) -> int:
    if args.quick:
        args.duration = 2.0
    mode = Mode(args.mode)
    with _cli.refuse_bad_values(
        parser, drawbar_pull_n="--drawbar-pull", drawbar_height_m="--drawbar-height"
    ):
        drive = DriveOptions(
            wheel_radius=args.wheel_radius,
            horizontal_forces=args.horizontal_forces,
            drive_at_ground=args.drive_at_ground,
            driven_axles=DrivenAxles(args.driven_axles),
            touch_only=not args.rig_tyre_law,
            drawbar_pull_n=args.drawbar_pull,
            drawbar_height_m=args.drawbar_height,
        )
    drive_switches = not drive.drive_defaults()
    fiala_switches = not drive.fiala_defaults() or args.drawbar_height != drive.drawbar_height_m
    if mode is not Mode.DRIVE and drive_switches:
        parser.error(
            f"argument --mode: {mode.value!r} does not take --wheel-radius, --horizontal-forces "
            "or --drive-at-ground; allowed: --mode drive with them"
        )
    if mode is not Mode.FIALA and fiala_switches:
        parser.error(
            f"argument --mode: {mode.value!r} does not take --driven-axles, --drawbar-pull or "
            "--rig-tyre-law; allowed: --mode fiala with them"
        )
    for option, path in (("--out", args.out), ("--write-mjcf", args.write_mjcf)):
        if path is not None:
            _cli.check_output_file(parser, option, path)
    with _cli.refuse_bad_values(parser, "--vehicle"):
        vehicle = load_vehicle(args.vehicle)
    integrator = Integrator[args.integrator]
    with _cli.refuse_bad_values(parser, "--road", **OPTIONS):
        road, start = _road(parser, args, vehicle.wheelbase_m)
    with _cli.refuse_bad_values(parser, **OPTIONS):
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
    _check_step(parser, args, vehicle, integrator, mode, road)
    if args.write_mjcf:
        xml = build_mjcf(vehicle, args.timestep, integrator, mode=mode, drive=drive)
        args.write_mjcf.write_text(xml)
    try:
        result = run_ride(config)
    except RideDivergedError as exc:
        if exc.cause is DivergenceCause.STEP:
            parser.error(f"argument --timestep: {exc}")
        if drive.drawbar_pull_n > 0.0:  # the pull's moment about the CG pitches the body too
            moment = drive.drawbar_pull_n * (vehicle.cg_height_m - drive.drawbar_height_m)
            parser.error(
                f"argument --drawbar-pull: {exc}; and the drawbar pull of "
                f"{drive.drawbar_pull_n:g} N at {drive.drawbar_height_m:g} m above the road, "
                f"whose moment about the centre of gravity is {moment:.4g} N m (the static "
                f"axle loads are {static_axle_loads(vehicle).front_n:.4g} and "
                f"{static_axle_loads(vehicle).rear_n:.4g} N)"
            )
        parser.error(f"argument --road: {exc}")
    if args.out:
        write_ride(args.out, result)
    print(summarize_ride(result).line())
    return 0


if __name__ == "__main__":
    sys.exit(main())
