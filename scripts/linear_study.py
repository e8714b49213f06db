"""The linear study (section 3 of the paper): gain and PSD maps, comparisons, tables.

    python scripts/linear_study.py                        # all bundled vehicles
    python scripts/linear_study.py --vehicle base --vehicle my/truck.toml --out out/mine
    python scripts/linear_study.py --quick                # coarse grid, seconds

See docs/linear_study.md for the files written.
"""

from __future__ import annotations

import sys
from pathlib import Path

from porpoise.models import bundled_vehicle_names, load_vehicle
from porpoise.postproc.studies import StudyGrid, format_table, run_linear_study
from porpoise.scripts import _cli
from porpoise.sim import vehicle_set_problem


def main(argv: list[str] | None = None) -> int:
    parser = _cli.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--vehicle",
        action="append",
        metavar="NAME_OR_PATH",
        help="bundled vehicle name (base, v1 ... v5) or path to a .toml file; repeatable "
        "(default: all bundled vehicles)",
    )
    parser.add_argument("--out", type=Path, default=Path("out/linear_study"), help="output folder")
    parser.add_argument("--quick", action="store_true", help="coarse grid that runs in seconds")
    args = parser.parse_args(argv)
    _cli.check_output_dir(parser, "--out", args.out)
    with _cli.refuse_bad_values(parser, "--vehicle"):
        vehicles = [load_vehicle(v) for v in (args.vehicle or bundled_vehicle_names())]
    # Figs. 4-5 take the bundled versions by name: a vehicle of such a name must be it.
    problem = vehicle_set_problem(vehicles, bundled=True, sensitivity=False)
    if problem is not None:
        parser.error(f"argument --vehicle: {problem}")
    grid = StudyGrid.quick() if args.quick else StudyGrid.full()
    result = run_linear_study(vehicles, args.out, grid)
    for table in result.tables:
        print(format_table(table), end="\n\n")
    print(f"wrote {len(result.files)} files to {result.out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
