"""Sensitivity study: elasticities of the pitch ride, ranking, MuJoCo check, paper verdict.

    python scripts/sensitivity.py                      # base vehicle, out/sensitivity
    python scripts/sensitivity.py --vehicle v4 --out out/sens_v4
    python scripts/sensitivity.py --quick              # coarse speeds, one short ride pair

See docs/sensitivity.md for the method, the files written and the measured numbers.
"""

from __future__ import annotations

import sys
from pathlib import Path

from porpoise.models import load_vehicle
from porpoise.postproc.studies import format_simulation, run_sensitivity_study
from porpoise.scripts import _cli
from porpoise.sim import vehicle_set_problem


def main(argv: list[str] | None = None) -> int:
    parser = _cli.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--vehicle",
        default="base",
        metavar="NAME_OR_PATH",
        help="bundled vehicle name (base, v1 ... v5) or path to a .toml file (default: base)",
    )
    parser.add_argument("--out", type=Path, default=Path("out/sensitivity"), help="output folder")
    parser.add_argument("--quick", action="store_true", help="coarse run in seconds (CI)")
    args = parser.parse_args(argv)
    _cli.check_output_dir(parser, "--out", args.out)
    with _cli.refuse_bad_values(parser, "--vehicle"):
        vehicle = load_vehicle(args.vehicle)
    # Its table holds every bundled vehicle beside this one, by name.
    problem = vehicle_set_problem([vehicle], bundled=True)
    if problem is not None:
        parser.error(f"argument --vehicle: {problem}")
    study = run_sensitivity_study(vehicle, args.out, quick=args.quick)
    print(study.ranking.format(), end="\n\n")
    print(study.table.format(), end="\n\n")
    print(format_simulation(study.simulation), end="\n\n")
    print(study.verdict, end="\n\n")
    print(f"wrote {len(study.files)} files to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
