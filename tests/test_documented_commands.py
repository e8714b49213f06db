"""Every command shown in README.md and docs/*.md runs here in its --quick form.

The commands are read from the documents themselves: code blocks, indented blocks and inline
code that start like ``python scripts/``, ``python benchmarks/``, ``porpoise-``, ``pip install``
or ``pytest`` (``scripts/ride.py --mode drive`` counts as ``python scripts/ride.py ...``).
:data:`COVERED` names the tests that run each one; a command documented without an entry
there fails :func:`test_every_documented_command_is_covered`, so new documentation needs a
test. Each run checks the files it writes by opening them (HDF5 units, the integrator
recorded, the MJCF compiled by MuJoCo, CSV rows, PNG signatures, the report's sections), not
only that they exist. Python blocks in the docs are executed.

Most commands run in this process through the script's ``main(argv)``; the README's ride
and the quick campaign (tests/conftest.py) run as real ``python scripts/X.py`` subprocesses
from a folder of decoy ``models.py``, ``sim.py`` ... modules.
"""

import contextlib
import csv
import html
import importlib
import importlib.util
import io
import json
import math
import os
import re
import shlex
import subprocess
import sys
import tomllib
from importlib.metadata import entry_points
from pathlib import Path

import h5py
import mujoco
import numpy as np
import pytest
from conftest import ROOT, decoy_folder, run_script

from porpoise.models import load_vehicle
from porpoise.roads import MeasuredRoad, RandomRoad, write_profile_csv
from porpoise.sim import read_ride

DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
COMMAND = re.compile(r"(python (scripts|benchmarks)/|porpoise-|pip install\b|pytest\b)")
BARE_SCRIPT = re.compile(r"(scripts|benchmarks)/\w+\.py\s")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
CI = "ci"  # .ci/run runs it: test_ci_runs_the_install_commands
_SCRIPT_NAMES = ("run_campaign", "ride", "linear_study", "sensitivity")

#: Every documented command -> the tests that run it (or CI).
COVERED = {
    # README: set up and run
    "pip install -e .": (CI,),
    "python scripts/run_campaign.py": ("test_quick_campaign",),
    "pip install -e '.[test]'": (CI,),
    "pytest": (CI,),
    "pytest -n 0": ("test_pytest_in_one_process",),
    "pip install .": (CI,),
    "porpoise-campaign": (CI, "test_console_scripts_are_the_scripts"),
    "porpoise-ride": (CI, "test_console_scripts_are_the_scripts"),
    "porpoise-linear-study": (CI, "test_console_scripts_are_the_scripts"),
    "porpoise-sensitivity": (CI, "test_console_scripts_are_the_scripts"),
    "porpoise-campaign --quick --out DIR": (CI,),
    "python scripts/run_campaign.py --quick --out DIR": ("test_quick_campaign",),
    # README: the main command, the tour
    "python scripts/run_campaign.py [--config F] [--out DIR] [--workers N] "
    "[--scheduler tcp://HOST:PORT] [--scheduler-timeout S] [--quick] [--replace] [--force] "
    "[--no-progress]": (
        "test_quick_campaign",
        "test_ablation_campaign_on_a_dask_cluster",
    ),
    "pip install -e '.[distributed]'": (CI, "test_pip_commands_name_real_extras"),
    "python scripts/linear_study.py [--vehicle NAME_OR_PATH] [--out DIR] [--quick]": (
        "test_linear_study_of_all_vehicles",
        "test_linear_study_of_own_vehicle_file",
    ),
    "python scripts/ride.py --vehicle base --speed 12 --road harmonic --amplitude 0.015 "
    "--frequency 1.79 --duration 30 --out ride.h5": ("test_ride_as_documented",),
    "python scripts/ride.py --mode drive": ("test_drive_ride_with_each_switch",),
    "python scripts/run_campaign.py --config ablation": (
        "test_ablation_campaign_on_a_dask_cluster",
    ),
    "python scripts/run_campaign.py --config liftoff": ("test_liftoff_campaign_cut_down",),
    "python scripts/sensitivity.py [--vehicle base] [--out DIR] [--quick]": ("test_sensitivity",),
    # docs/
    "python scripts/ride.py --mode drive [--wheel-radius] [--horizontal-forces] "
    "[--drive-at-ground]": ("test_drive_ride_with_each_switch",),
    "python scripts/linear_study.py": ("test_linear_study_of_all_vehicles",),
    "python scripts/linear_study.py --vehicle base --vehicle my/truck.toml --out out/mine": (
        "test_linear_study_of_own_vehicle_file",
    ),
    "python scripts/linear_study.py --quick": ("test_linear_study_of_all_vehicles",),
    "python benchmarks/bench_transmittance.py": ("test_benchmark_quick",),
    "python scripts/ride.py --vehicle base --write-mjcf base.xml --quick": ("test_write_mjcf",),
    "python scripts/ride.py --out": ("test_ride_as_documented",),
    "python benchmarks/bench_ride.py": ("test_benchmark_quick",),
    "python benchmarks/bench_roads.py": ("test_benchmark_quick",),
    # README and docs/campaign_runs.md, docs/results_hdf5.md: the faults of a campaign run
    "python benchmarks/fault_injection.py --quick": (CI,),
    "python scripts/sensitivity.py [--vehicle base] [--out out/sensitivity] [--quick]": (
        "test_sensitivity",
    ),
    "python benchmarks/report_screenshots.py --quick --out DIR": ("test_report_screenshots",),
    "python benchmarks/report_screenshots.py --report out/paper/report.html --out docs/figures": (
        "test_report_screenshots",
    ),
    "python scripts/ride.py --mode fiala [--driven-axles front|rear|both|cg|none]": (
        "test_fiala_ride_with_each_drive",
    ),
    "python scripts/ride.py --mode fiala": ("test_fiala_ride_with_each_drive",),
    "python benchmarks/bench_tyre_mechanism.py": ("test_benchmark_quick",),
    "python benchmarks/bench_drive.py": ("test_benchmark_quick",),
    "python benchmarks/bench_band_estimator.py": ("test_band_estimator_benchmark_quick",),
    # docs/campaign_runs.md
    "python benchmarks/bench_campaign.py": ("test_campaign_benchmark_quick",),
}


# -- reading the documents -----------------------------------------------------------------
def _code(text: str):
    """(line, kind, code) of each code element of a Markdown text.

    Kinds: "block" (an indented line), "inline" (a backticked span, whitespace joined),
    "fenced" (a fenced block's lines, a list) and "python" (a ```python block's lines).
    """
    kept, fence = [], None
    for number, line in enumerate(text.splitlines(), 1):
        if line.lstrip().startswith("```"):
            if fence is None:
                fence = (line.strip()[3:].strip(), number + 1, [])
            else:
                yield fence[1], "python" if fence[0] == "python" else "fenced", fence[2]
                fence = None
            kept.append("")
        elif fence is not None:
            fence[2].append(line)
            kept.append("")
        else:
            if line.startswith("    "):
                yield number, "block", line.strip()
            kept.append(line)
    body = "\n".join(kept)
    for m in re.finditer(r"`([^`]+)`", body):
        yield body.count("\n", 0, m.start()) + 1, "inline", " ".join(m.group(1).split())


def _commands_in(code: str) -> list[str]:
    out = []
    for part in code.split(" #")[0].split("&&"):
        cmd = " ".join(part.split())
        if BARE_SCRIPT.match(cmd + " ") and " " in cmd:
            cmd = f"python {cmd}"
        if COMMAND.match(cmd):
            out.append(cmd)
    return out


def documented_commands() -> dict[str, list[str]]:
    """Every command in the documents -> where it is shown ("README.md:20")."""
    found: dict[str, list[str]] = {}
    for doc in DOCUMENTS:
        for line, kind, code in _code(doc.read_text()):
            if kind == "python":
                continue
            for text in code if kind == "fenced" else [code]:
                for cmd in _commands_in(text):
                    found.setdefault(cmd, []).append(f"{doc.name}:{line}")
    return found


def documented_snippets() -> list[tuple[str, str]]:
    """(where, source) of every ```python block in the documents."""
    return [
        (f"{doc.name}:{line}", "\n".join(code))
        for doc in DOCUMENTS
        for line, kind, code in _code(doc.read_text())
        if kind == "python"
    ]


def _documented_table(doc: str, first_column: str) -> dict[str, list[str]]:
    """Rows of the Markdown table in ``doc`` whose header starts with ``first_column``."""
    rows, inside = {}, False
    for line in (ROOT / "docs" / doc).read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cells[0] == first_column:
            inside = True
        elif inside and line.startswith("|") and not set(cells[0]) <= set("-"):
            rows[cells[0].strip("`")] = cells[1:]
        elif inside and not line.startswith("|"):
            inside = False
    return rows


# -- running a script ----------------------------------------------------------------------
def _main(script: str):
    """``main`` of ``scripts/<name>.py`` (as installed, porpoise.scripts) or a benchmark."""
    folder, name = script.split("/")
    if folder == "scripts":
        return importlib.import_module(f"porpoise.scripts.{name.removesuffix('.py')}").main
    spec = importlib.util.spec_from_file_location(f"bench_{name[:-3]}", ROOT / script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.main


def run_main(script: str, argv: list[str]) -> tuple[int, str]:
    """Exit status and stdout of ``script``'s ``main(argv)``, in this process."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = _main(script)(argv)
    return status, out.getvalue()


def quick_argv(command: str, values: dict[str, str] | None = None, quick: bool = True):
    """The arguments of a documented command in its quick form.

    Synopsis brackets are dropped (their options kept); each token found in ``values`` is
    replaced by its value (placeholders such as DIR, output files into tmp_path; "" drops
    it); ``--quick`` is added unless ``quick`` is False.
    """
    values = values or {}
    tokens = shlex.split(command.replace("[", " ").replace("]", " "))[2:]
    argv = [values.get(t, t) for t in tokens]
    argv = [a for a in argv if a != ""]
    if quick and "--quick" not in argv:
        argv.append("--quick")
    return argv


def _options(command: str) -> set[str]:
    """The --options a command or synopsis names."""
    return set(re.findall(r"(?<!\S)--[a-z][a-z-]*", re.sub(r"[\[\]]", " ", command)))


def script_options(script: str) -> set[str]:
    """The options that ``script --help`` lists."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit):
        _main(script)(["--help"])
    return set(re.findall(r"--[a-z][a-z-]*", out.getvalue()))


# -- what the files must hold --------------------------------------------------------------
def check_ride_file(path: Path, *, mode: str = "RIG", drive: dict | None = None, **expect):
    """A ride file: every dataset with the units docs/ride_hdf5.md gives, RK4 unless asked
    otherwise, the configuration asked for, a consistent time base and tyre forces."""
    documented = {
        name: row[2] for name, row in _documented_table("ride_hdf5.md", "dataset").items()
    }
    with h5py.File(path, "r") as f:
        units = {name: f[name].attrs.get("units") for name in f}
        assert units == {name: documented[name] for name in f}, path
        assert f.attrs["integrator"] == expect.pop("integrator", "RK4")
    ride = read_ride(path)
    cfg = ride.config
    assert cfg["mode"] == mode
    switches = {
        k: v
        for k, v in cfg["drive_options"].items()
        if k in ("wheel_radius", "horizontal_forces", "drive_at_ground")
    }
    assert switches == (drive or dict.fromkeys(switches, False))
    for key, value in expect.items():
        assert cfg[key] == pytest.approx(value), key
    t = ride.datasets["t_s"]
    rate = cfg["output_rate_hz"]
    assert t.size == round(cfg["duration_s"] * rate)
    np.testing.assert_allclose(np.diff(t), 1.0 / rate, rtol=1e-9)
    force = ride.datasets["tyre_force_n"]
    assert np.all(np.isfinite(force)) and np.all(force >= 0.0)
    np.testing.assert_array_equal(ride.datasets["in_contact"], force > 0.0)
    return ride


def check_pngs_with_csv(folder: Path, expected: set[str] = frozenset()) -> list[Path]:
    """Every PNG in ``folder`` is a PNG image and has its numbers in a CSV beside it."""
    pngs = sorted(folder.glob("*.png"))
    assert expected <= {p.name for p in pngs}, expected - {p.name for p in pngs}
    for png in pngs:
        assert png.read_bytes()[:8] == PNG_SIGNATURE, png
        csvs = [png.with_suffix(".csv"), *png.parent.glob(f"{png.stem}_*.csv")]
        assert any(c.is_file() and c.stat().st_size > 0 for c in csvs), png
    return pngs


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# -- the registry itself -------------------------------------------------------------------
def test_every_documented_command_is_covered():
    found = documented_commands()
    missing = {cmd: where for cmd, where in found.items() if cmd not in COVERED}
    assert not missing, f"documented commands without a test in COVERED: {missing}"
    stale = set(COVERED) - set(found)
    assert not stale, f"COVERED lists commands no document shows any more: {stale}"
    for cmd, tests in COVERED.items():
        for name in tests:
            assert name == CI or callable(globals().get(name)), (cmd, name)


def test_documented_options_exist():
    scripts = {}
    for cmd in documented_commands():
        if cmd.startswith("python "):
            script = cmd.split()[1]
            scripts.setdefault(script, script_options(script))
            unknown = _options(cmd) - scripts[script]
            assert not unknown, (cmd, unknown)
    # Options quoted alone in the prose (`--road random --seed 3`) belong to some script.
    every = set().union(*(script_options(f"scripts/{n}.py") for n in _SCRIPT_NAMES))
    for doc in DOCUMENTS:
        for _, kind, code in _code(doc.read_text()):
            if kind == "inline" and code.startswith("--"):
                assert _options(code) <= every, (doc, code)


def test_pip_commands_name_real_extras():
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]
    for cmd in documented_commands():
        if cmd.startswith("pip install"):
            for names in re.findall(r"\.\[([\w,-]+)\]", cmd):
                assert set(names.split(",")) <= set(extras), cmd


def test_pytest_in_one_process():
    # The README's way to run the tests without pytest-xdist's worker processes, on a few
    # of them: they run in this one process and pass.
    r = subprocess.run(
        [sys.executable, "-m", "pytest", "-n", "0", "-p", "no:cacheprovider",
         str(ROOT / "tests" / "test_roads.py"), "-k", "harmonic"],
        capture_output=True, text=True, timeout=300, cwd=ROOT,
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    assert re.search(r"\b[1-9]\d* passed", r.stdout), r.stdout
    assert "bringing up nodes" not in r.stdout + r.stderr  # no xdist workers


def test_ci_runs_the_install_commands():
    ci = (ROOT / ".ci" / "run").read_text()
    # The README's test command verbatim, in a fresh venv; then a non-editable install of the
    # wheel (what `pip install .` does) that runs the console scripts from an empty folder.
    assert "pip install -e '.[test]' && pytest" in ci
    for step in (
        "pip wheel",
        "porpoise-campaign --quick --out",
        "porpoise-ride --quick --out",
        "porpoise-linear-study --quick --out",
        "porpoise-sensitivity --quick --out",
        "python benchmarks/fault_injection.py --quick",
    ):
        assert step in ci, step
    assert "pip show -f porpoise-check" in ci
    # The browser for tests/test_report_browser.py is installed before the tests run.
    assert ci.index("apt-get install -y -qq chromium") < ci.index("pip install -e '.[test]'")
    assert "export PORPOISE_REQUIRE_BROWSER=1" in ci


def test_console_scripts_are_the_scripts():
    found = {ep.name: ep for ep in entry_points(group="console_scripts")}
    for command, name in [
        ("porpoise-campaign", "run_campaign"),
        ("porpoise-ride", "ride"),
        ("porpoise-linear-study", "linear_study"),
        ("porpoise-sensitivity", "sensitivity"),
    ]:
        assert found[command].value == f"porpoise.scripts.{name}:main"
        assert found[command].load() is _main(f"scripts/{name}.py")


# -- campaigns -----------------------------------------------------------------------------
def test_quick_campaign(quick_campaign):
    # python scripts/run_campaign.py --quick --out DIR --workers 2, a real subprocess from a
    # folder of decoy modules; test_campaign_report.py checks its numbers and report.
    out, proc = quick_campaign
    assert "Traceback" not in proc.stderr
    summary = _rows(out / "summary.csv")
    text = _documented_table("results_hdf5.md", "path")["/summary/<column>"][1]
    text = re.sub(r"\([^)]*\)", "", text.split("summary.csv`:")[1])
    documented = [c.strip() for c in text.split(",")]
    # docs/results_hdf5.md lists the columns of summary.csv.
    assert list(summary[0]) == documented
    with h5py.File(out / "results.h5", "r") as f:
        assert json.loads(f.attrs["campaign"])["integrator"] == "RK4"
        assert len(f["cases"]) == len(summary) == 8
        for key, case in f["cases"].items():
            assert json.loads(case.attrs["ride"])["integrator"] == "RK4"
            for name, ds in case.items():
                if isinstance(ds, h5py.Dataset):
                    assert ds.attrs["units"], (key, name)
    page = (out / "report.html").read_text()
    assert "<html" in page[:200].lower() and "</html>" in page[-200:].lower()
    # The quick campaign's 6 s windows: its headline difference is of a fit that has not
    # settled, and its random record resolves no band to +-10 %; the verdict says both.
    words = " ".join(html.unescape(re.sub(r"<[^>]+>", " ", page)).split())
    assert re.search(r"its fit has not settled \(the amplitude drifts [0-9.]+ % within", words)
    assert "resolves the band RMS to ±10 % in none of these 17 bands" in words
    # Self-contained: every image inline, nothing fetched from elsewhere.
    assert not re.findall(r'src="(?!data:)', page)
    check_pngs_with_csv(out / "figures")
    # quick: postproc.bundled = false, the campaign's vehicle only (no Figs. 4-5).
    check_pngs_with_csv(out / "linear_study", {"amplitude_map_base.png", "pitch_psd_map_base.png"})


def _cut_down_ablation(tmp_path: Path) -> Path:
    """campaigns/ablation.toml with its vehicle, steps and amplitude, on two harmonic roads
    at one speed (one harmonic frequency and short random rides break the report: issue 9),
    its report without the bundled versions."""
    src = ROOT / "campaigns" / "ablation.toml"
    full = tomllib.loads(src.read_text())
    vehicles = [str((src.parent / v).resolve()) for v in full["vehicles"]]
    path = tmp_path / "ablation_quick.toml"
    path.write_text(
        f'name = "ablation_quick"\nvehicles = {json.dumps(vehicles)}\nspeeds_m_s = [12.0]\n'
        f"output_rate_hz = {full['output_rate_hz']}\ntimestep_s = {full['timestep_s']}\n"
        f'integrator = "{full["integrator"]}"\n'
        f"[harmonic]\namplitude_m = {full['harmonic']['amplitude_m']}\n"
        "frequencies_hz = [1.5, 1.8]\nsettle_s = 2.0\nsteady_s = 4.0\n"
        "[ablation]\n"
        + "".join(f"{k} = {json.dumps(v)}\n" for k, v in full["ablation"].items())
        # The campaign's vehicle only in the linear study (the bundled versions' Figs. 4-5 and
        # sensitivity: tests/test_campaign_report.py).
        + "[postproc]\nbundled = false\n"
    )
    return path


def test_report_of_one_harmonic_frequency():
    # Issue 9 item 4: one harmonic frequency per speed crashed the report (argmax of an empty
    # grid in peak_shift); a single frequency is its own peak.
    from porpoise.postproc.analysis import CampaignAnalysis, HarmonicTable

    one, pair = np.ones(1), np.ones((1, 2))
    table = HarmonicTable(
        key=["k"], vehicle=["base"], start=["abrupt"], branch=["single"], speed_m_s=8.0 * one,
        freq_hz=1.0 * one, amplitude_m=1e-3 * one, sim_amplitude_rad=1e-3 * one,
        sim_phase_rad=0 * one, sim_half_range_rad=1e-3 * one, sim_peak_rad=1e-3 * one,
        bounce_amplitude_m=1e-3 * one, strobe_spread=0 * one, steady=one.astype(bool),
        sim_drift=0 * one, bounce_drift=0 * one, path_lag_wavelengths=0 * one,
        lin_amplitude_rad=1e-3 * one, lin_phase_rad=0 * one, share_off_ground=0 * pair,
        longest_flight_s=0 * pair, min_force_ratio=pair, max_force_ratio=pair,
        lin_force_ratio=0.1 * pair,
    )  # fmt: skip
    analysis = CampaignAnalysis({"base": load_vehicle("base")}, table)
    (peak,) = analysis.peak_shift()
    assert peak.sim_peak_hz == 1.0 and peak.lin_peak_hz == pytest.approx(1.0)
    assert not peak.resolved and math.isinf(peak.grid_step_hz)


def _linear_table(freqs, speed=12.0, amp=1e-3):
    """A HarmonicTable whose rides respond exactly as |T| A (base vehicle)."""
    from porpoise.models import transmittance
    from porpoise.postproc.analysis import HarmonicTable

    f = np.asarray(freqs, dtype=float)
    n = f.size
    one, pair = np.ones(n), np.ones((n, 2))
    lin = np.abs(transmittance(load_vehicle("base"), f, speed)) * amp
    return HarmonicTable(
        key=[f"k{i}" for i in range(n)], vehicle=["base"] * n, start=["abrupt"] * n,
        branch=["single"] * n, speed_m_s=speed * one, freq_hz=f, amplitude_m=amp * one,
        sim_amplitude_rad=lin, sim_phase_rad=0 * one, sim_half_range_rad=lin, sim_peak_rad=lin,
        bounce_amplitude_m=1e-3 * one, strobe_spread=0 * one, steady=one.astype(bool),
        sim_drift=0 * one, bounce_drift=0 * one, path_lag_wavelengths=0 * one,
        lin_amplitude_rad=lin, lin_phase_rad=0 * one,
        share_off_ground=0 * pair, longest_flight_s=0 * pair, min_force_ratio=pair,
        max_force_ratio=pair, lin_force_ratio=0.1 * pair,
    )  # fmt: skip


def test_peak_frequency_only_where_the_grid_resolves_it():
    # --quick's grid (1, 1.78, 3 Hz) put "MuJoCo peak 1.916 Hz, shift +0.13" from a parabola
    # through three points on the flanks of a peak 0.21 Hz wide (12 m/s). With steps no wider
    # than the linear peak's half-power width the parabola places the peak (here 3.3 mHz from
    # |T|'s, the parabola's own error on a 0.1 Hz grid); else the ridden maximum is shown,
    # marked, and the caption says why.
    from porpoise.postproc.analysis import CampaignAnalysis
    from porpoise.postproc.studies.report_tables import peak_shift_table

    vehicles = {"base": load_vehicle("base")}
    (fine,) = CampaignAnalysis(vehicles, _linear_table(np.arange(1.5, 2.11, 0.1))).peak_shift()
    assert fine.resolved and fine.grid_step_hz == pytest.approx(0.1)
    assert 0.2 < fine.lin_bandwidth_hz < 0.22 and abs(fine.shift_hz) < 5e-3
    coarse_an = CampaignAnalysis(vehicles, _linear_table([1.0, 1.78, 3.0]))
    (coarse,) = coarse_an.peak_shift()
    assert not coarse.resolved and coarse.sim_peak_hz == 1.78
    assert coarse.grid_step_hz == pytest.approx(1.22)
    block = peak_shift_table(coarse_an)
    assert block.rows[0][3] == "1.780 (grid)" and "coarser than the linear peak" in block.caption


# Dask's own start-up and shut-down may leave sockets to the garbage collector, and warns if
# the default dashboard port is taken by another process: not the project's warnings.
@pytest.mark.filterwarnings(
    "ignore::ResourceWarning",
    "ignore::pytest.PytestUnraisableExceptionWarning",
    "ignore:Port .* is already in use:UserWarning",
)
@pytest.mark.filterwarnings("default::porpoise.sim.SettingWarning")  # its short settle time
def test_ablation_campaign_on_a_dask_cluster(tmp_path, monkeypatch):
    # Two documented commands in one run: the ablation campaign (cut down to 8 rides) and the
    # main command's --config, --out, --workers and --scheduler options.
    distributed = pytest.importorskip("distributed")
    from porpoise.sim import load_campaign

    monkeypatch.chdir(ROOT)  # the documented path is relative to the repository
    documented = load_campaign("ablation")  # as documented: the bundled name
    ladder_steps = [
        "rig",
        "unsprung_mass",
        "wheel_radius",
        "horizontal_forces",
        "touch_only",
        "rolling_wheels",
        "drive_torque",
        "drawbar_pull",
    ]
    assert list(documented.step_cases()) == ladder_steps
    monkeypatch.chdir(tmp_path)
    config = _cut_down_ablation(tmp_path)
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        scheduler_port=0,
        dashboard_address=":0",
    ) as cluster:
        values = {
            "F": str(config),
            "DIR": "out",
            "N": "1",
            "tcp://HOST:PORT": cluster.scheduler_address,
            "--quick": "",  # not with --config
        }
        argv = quick_argv(
            "python scripts/run_campaign.py [--config F] [--out DIR] [--workers N] "
            "[--scheduler tcp://HOST:PORT] [--quick]",
            values,
            quick=False,
        )
        status, stdout = run_main("scripts/run_campaign.py", [*argv, "--no-progress"])
    assert status == 0
    assert f"Dask scheduler {cluster.scheduler_address}" in stdout
    out = tmp_path / "out"
    with h5py.File(out / "results.h5", "r") as f:
        steps = sorted(
            json.loads(c.attrs["config"]).get("ablation_step") for c in f["cases"].values()
        )
    assert steps == sorted(2 * ladder_steps)
    ladder = _rows(out / "figures" / "ablation_harmonic.csv")
    assert [float(r["freq_hz"]) for r in ladder] == [1.5, 1.8]
    for row in ladder:
        # The steps' shares of the simulation-linear difference add up to all of it, to the
        # CSV's 6 significant digits: each share rounded by at most 5e-6 of itself.
        shares = [float(v) for k, v in row.items() if k.startswith("share_")]
        assert len(shares) == len(ladder_steps)
        rounding = 5e-6 * sum(abs(x) for x in shares)
        assert sum(shares) == pytest.approx(1.0, abs=rounding)
    page = (out / "report.html").read_text()
    assert "Assumption ablation" in page
    # The ladder's two figures share its CSV (ablation_harmonic.csv, checked above).
    ladder_pngs = sorted((out / "figures").glob("ablation_*.png"))
    assert len(ladder_pngs) == 2
    assert all(p.read_bytes()[:8] == PNG_SIGNATURE for p in ladder_pngs)
    for png in ladder_pngs:
        png.unlink()
    check_pngs_with_csv(out / "figures")


# -- rides ---------------------------------------------------------------------------------
README_RIDE = (
    "python scripts/ride.py --vehicle base --speed 12 --road harmonic --amplitude 0.015 "
    "--frequency 1.79 --duration 30 --out ride.h5"
)


def test_ride_as_documented(tmp_path):
    # A real subprocess from a folder of decoy modules; no --integrator given: RK4 recorded
    # (the script defaulted to Euler before issue 8).
    cwd = decoy_folder(tmp_path)
    proc = run_script("scripts/ride.py", quick_argv(README_RIDE), cwd, timeout_s=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert re.fullmatch(r"pitch RMS [0-9.]+ mrad; steady pitch amplitude .*\n", proc.stdout)
    ride = check_ride_file(
        cwd / "ride.h5", speed_m_s=12.0, duration_s=2.0, timestep_s=1e-3, output_rate_hz=200.0
    )
    road = ride.config["road"]
    assert road["kind"] == "harmonic" and road["amplitude_m"] == 0.015
    assert road["wavelength_m"] == pytest.approx(12.0 / 1.79)


def test_ride_prints_what_the_readme_quotes(tmp_path):
    # README: the documented ride's printed line, and the same ride over 150 s, word for word
    # (a 30 s and a 150 s rig ride: 0.5 s together).
    text = " ".join((ROOT / "README.md").read_text().split())
    quoted = re.search(r'for this one "(pitch RMS [^"]+)"', text).group(1)
    head, tail = quoted.split(" ... ")
    argv = quick_argv(README_RIDE, {"ride.h5": str(tmp_path / "ride.h5")}, quick=False)
    status, stdout = run_main("scripts/ride.py", argv)
    assert status == 0 and stdout.startswith(head) and stdout.rstrip().endswith(tail), stdout
    long = re.search(r"`--duration 150` gives ([0-9.]+) mrad \(drift ([0-9.]+) %\), front tyre "
                     r"off ([0-9.]+) %", text)  # fmt: skip
    status, stdout = run_main("scripts/ride.py", [*argv[:-2], "--duration", "150"])
    assert status == 0
    assert f"steady pitch amplitude {long[1]} mrad at 1.79 Hz (drift {long[2]} %)" in stdout
    assert f"front {long[3]} %" in stdout


@pytest.mark.parametrize(
    "switches",
    [
        [],
        ["--wheel-radius"],
        ["--horizontal-forces"],
        ["--drive-at-ground"],
        ["--wheel-radius", "--horizontal-forces", "--drive-at-ground"],
    ],
)
def test_drive_ride_with_each_switch(tmp_path, switches):
    # Any switch crashed after the ride before issue 8 (KeyError: 'position_m' in the writer).
    out = tmp_path / "drive.h5"
    argv = ["--mode", "drive", *switches, "--road", "random", "--out", str(out), "--quick"]
    status, stdout = run_main("scripts/ride.py", argv)
    assert status == 0 and stdout.startswith("pitch RMS")
    names = ("wheel_radius", "horizontal_forces", "drive_at_ground")
    drive = {n: f"--{n.replace('_', '-')}" in switches for n in names}
    ride = check_ride_file(out, mode="DRIVE", drive=drive, speed_m_s=12.0)
    # The servo holds the nominal path x0 + V t: the travel x within microns (measured 25 um
    # on this road with both geometry switches, 4e-13 m without), or with drive_at_ground the
    # ground point h below the centre of gravity, x + h phi (measured 2.2 mm: the vehicle
    # pitches about it, docs/drive_mode.md).
    t, x, phi = (ride.datasets[n] for n in ("t_s", "position_m", "pitch_rad"))
    if drive["drive_at_ground"]:
        x = x + load_vehicle("base").cg_height_m * phi
    atol = 5e-3 if drive["drive_at_ground"] else 1e-4
    np.testing.assert_allclose(x - x[0], 12.0 * t, rtol=0, atol=atol)
    if not drive["horizontal_forces"]:
        assert not np.any(ride.datasets["tyre_fx_n"])


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["--driven-axles", "rear"],
        ["--driven-axles", "both", "--drawbar-pull", "20000", "--drawbar-height", "0.6"],
        ["--driven-axles", "none", "--rig-tyre-law", "--amplitude", "0"],
    ],
    ids=["cg", "rear", "both_drawbar", "coast_rig_law"],
)
def test_fiala_ride_with_each_drive(tmp_path, argv):
    # docs/fiala_mode.md: the full model's ride, each drive; the file records the switches.
    out = tmp_path / "fiala.h5"
    status, stdout = run_main(
        "scripts/ride.py", ["--mode", "fiala", *argv, "--out", str(out), "--quick"]
    )
    assert status == 0 and stdout.startswith("pitch RMS")
    ride = check_ride_file(out, mode="FIALA", speed_m_s=12.0)
    opts = ride.config["drive_options"]
    axles = argv[argv.index("--driven-axles") + 1] if "--driven-axles" in argv else "cg"
    assert opts["driven_axles"] == axles and opts["touch_only"] is ("--rig-tyre-law" not in argv)
    spin, slip = ride.datasets["wheel_spin_rad_s"], ride.datasets["tyre_slip"]
    if axles in ("cg", "none"):
        # Free wheels roll at V / R on average (12 / 0.8 = 15 rad/s; coasting slows by f g,
        # 0.4 m/s in the 2 s); lifted wheels and their landings spin them up and down.
        assert np.all(np.abs(spin.mean(axis=0) / 15.0 - 1.0) < 0.05)
    else:
        # Driven wheels slip forward (traction); in the air the torque spins them up (the
        # power hop: 34 rad/s and a slip of 1.4 on landing with the 20 kN drawbar).
        driven = [0, 1] if axles == "both" else [1]
        assert np.all(slip[:, driven].mean(axis=0) > 0.0)
    if "--drawbar-pull" in argv:
        assert opts["drawbar_pull_n"] == 20000.0 and opts["drawbar_height_m"] == 0.6


def test_ride_on_random_road(tmp_path):
    # README: `--road random --seed 3`; the rear wheel is on the road from t = 0.
    out = tmp_path / "random.h5"
    status, _ = run_main(
        "scripts/ride.py", ["--road", "random", "--seed", "3", "--out", str(out), "--quick"]
    )
    assert status == 0
    ride = check_ride_file(out, start_distance_m=load_vehicle("base").wheelbase_m)
    road = ride.config["road"]
    assert road["kind"] == "random" and road["seed"] == 3
    assert road["length_m"] >= ride.config["start_distance_m"] + 12.0 * 2.0


def test_ride_on_csv_road(tmp_path):
    # README: `--road profile.csv`, here 60 m of a random road written as a CSV profile.
    road = RandomRoad.paper(5, length_m=60.0)
    s, h = road.samples()
    profile = tmp_path / "profile.csv"
    write_profile_csv(profile, s, h)
    out = tmp_path / "csv.h5"
    status, _ = run_main("scripts/ride.py", ["--road", str(profile), "--out", str(out), "--quick"])
    assert status == 0
    ride = check_ride_file(out)
    assert ride.config["road"]["kind"] == "measured"
    # The road under the wheels is the profile's at s0 + V t and s0 + V t - (a + b), the
    # front wheel starting at s0 = a + b.
    t = ride.datasets["t_s"]
    s0, wheelbase = ride.config["start_distance_m"], load_vehicle("base").wheelbase_m
    assert s0 == wheelbase
    s = np.column_stack([s0 + 12.0 * t, s0 + 12.0 * t - wheelbase])
    np.testing.assert_allclose(
        ride.datasets["road_m"], MeasuredRoad(profile).height_m(s), atol=1e-12
    )


@pytest.mark.parametrize("mode", ["rig", "drive"])
def test_write_mjcf(tmp_path, monkeypatch, mode):
    monkeypatch.chdir(tmp_path)
    extra = [] if mode == "rig" else ["--mode", "drive", "--horizontal-forces"]
    argv = quick_argv("python scripts/ride.py --vehicle base --write-mjcf base.xml --quick")
    status, _ = run_main("scripts/ride.py", argv + extra)
    assert status == 0
    model = mujoco.MjModel.from_xml_string((tmp_path / "base.xml").read_text())
    assert model.opt.timestep == 1e-3
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    joints = {model.joint(i).name for i in range(model.njnt)}
    assert {"bounce", "pitch"} <= joints and (("drive" in joints) == (mode == "drive"))
    assert {model.actuator(i).name for i in range(model.nu)} >= {"front_tyre", "rear_tyre"}
    sensors = {model.sensor(i).name for i in range(model.nsensor)}
    assert {"bounce_m", "pitch_rad", "front_tyre_force_n", "rear_tyre_force_n"} <= sensors
    # Mass and pitch inertia as the vehicle file says (docs/mjcf_model.md).
    v = load_vehicle("base")
    assert model.body_subtreemass[model.body("chassis").id] == pytest.approx(v.m, rel=1e-12)


# -- studies and benchmarks ----------------------------------------------------------------
def test_linear_study_of_all_vehicles(tmp_path):
    status, stdout = run_main("scripts/linear_study.py", ["--quick", "--out", str(tmp_path)])
    assert status == 0 and f"to {tmp_path}" in stdout
    summary = _rows(tmp_path / "summary.csv")
    assert [r["vehicle"] for r in summary] == ["base", "v1", "v2", "v3", "v4", "v5"]
    base = summary[0]
    # docs/linear_study.md: base pitch resonance 1.788 Hz, s = -0.86 (quick grid: 0.02 Hz).
    assert float(base["resonance_hz"]) == pytest.approx(1.788, abs=0.02)
    assert float(base["coupling_s_1_m_s2"]) == pytest.approx(-0.86, abs=0.005)
    stems = ("amplitude_map", "amplitude_curves", "pitch_psd_map")
    expected = {f"{s}_{r['vehicle']}.png" for s in stems for r in summary}
    check_pngs_with_csv(tmp_path, expected | {"comparison_fig4.png", "comparison_fig5.png"})


def test_linear_study_of_own_vehicle_file(documented_linear_study):
    # docs/linear_study.md's `--vehicle base --vehicle my/truck.toml --out out/mine`, --quick
    # (tests/conftest.py; test_linear_study.py checks its numbers against the library).
    out = documented_linear_study
    assert out.parts[-2:] == ("out", "mine")
    assert [r["vehicle"] for r in _rows(out / "summary.csv")] == ["base", "v1"]
    check_pngs_with_csv(out, {"amplitude_map_v1.png", "comparison_fig4.png"})


def test_sensitivity(tmp_path):
    argv = quick_argv(
        "python scripts/sensitivity.py [--vehicle base] [--out DIR] [--quick]",
        {"DIR": str(tmp_path)},
    )
    status, stdout = run_main("scripts/sensitivity.py", argv)
    assert status == 0
    for name in (
        "elasticity_table_base.csv",
        "band_elasticities_base.csv",
        "simulation_check_base.csv",
        "verdict_base.txt",
    ):
        assert (tmp_path / name).stat().st_size > 0, name
    check_pngs_with_csv(tmp_path, {"elasticities_base.png", "ranking_base.png"})
    ranking = {r["parameter"]: r for r in _rows(tmp_path / "ranking_base.csv")}
    # The paper's conclusion (docs/sensitivity.md): J matters far more than s and m.
    peak = {p: float(r["mean_abs_elasticity_peak_psd"]) for p, r in ranking.items()}
    assert peak["J"] > 5 * peak["s"] > 5 * peak["m"]
    assert "J" in (tmp_path / "verdict_base.txt").read_text()
    # --quick rides one seed: no standard error, said so (it printed "+- nan"), left blank.
    assert not re.search(r"\bnan\b", stdout.lower()) and "(one seed)" in stdout
    assert "'same road' is the linear model on that very road" in stdout  # the labels
    for row in _rows(tmp_path / "simulation_check_base.csv"):
        assert row["n_seeds"] == "1" and row["broadband_simulated_standard_error"] == ""
        assert "nan" not in {v.lower() for v in row.values()}


@pytest.mark.parametrize(
    ("script", "expected"),
    [
        ("benchmarks/bench_transmittance.py", r"transmittance on 200 x 200 .* best [0-9.]+ ms"),
        ("benchmarks/bench_ride.py", r"ride 15 s simulated .* ratio [0-9.]+"),
        ("benchmarks/bench_roads.py", r"random road 180 m .* generation [0-9.]+ ms"),
        ("benchmarks/bench_drive.py", r"fiala, both axles driven: [0-9.]+ s wall, ratio [0-9.]+"),
        ("benchmarks/bench_tyre_mechanism.py", r"callback +1\.000 +[-+0-9.e]+"),
    ],
)
def test_benchmark_quick(script, expected):
    # Exit status 1 means a speed target was missed (a loaded machine), not a failure.
    status, stdout = run_main(script, ["--quick", "--repeat", "1"])
    assert status in (0, 1)
    assert re.search(expected, stdout), stdout


def test_campaign_benchmark_quick():
    # Its --quick form: the real --quick command in a fresh folder, then again with
    # everything stored (exit 1 only if the 5 s target was missed on a loaded machine).
    status, stdout = run_main("benchmarks/bench_campaign.py", ["--quick"])
    assert status in (0, 1)
    assert re.search(
        r"--quick: 8 cases, [0-9]+ s simulated, on 1 worker\(s\): [0-9.]+ s wall \([0-9.]+ s "
        r"rides, .*rerun with everything stored [0-9.]+ s; target <= 5 s: (met|missed)",
        stdout,
    ), stdout


def test_report_screenshots(quick_campaign, tmp_path):
    # Both documented forms: --report on a campaign's report (the quick one's, for
    # out/paper/report.html) and --quick (runs the quick campaign first). Exit 0: every check
    # passed at 800 and 1400 px (tests/test_report_browser.py checks them in detail).
    script = "benchmarks/report_screenshots.py"
    if _main(script).__globals__["find_browser"]() is None:
        if os.environ.get("PORPOISE_REQUIRE_BROWSER"):
            pytest.fail("no Chromium, though PORPOISE_REQUIRE_BROWSER is set (.ci/run)")
        pytest.skip("no Chromium on this machine (apt-get install -y chromium, as .ci/run does)")
    report = quick_campaign[0] / "report.html"
    for argv in (["--report", str(report), "--out", str(tmp_path / "a")], ["--quick"]):
        out = tmp_path / ("a" if "--report" in argv else "b")
        status, stdout = run_main(script, [*argv, "--out", str(out)] if "--quick" in argv else argv)
        assert status == 0, stdout
        assert "800 px:" in stdout and "1400 px:" in stdout and "FAIL" not in stdout
        for width in (800, 1400):
            assert (out / f"report_{width}px.png").read_bytes()[:8] == PNG_SIGNATURE


def test_band_estimator_benchmark_quick():
    # docs/random_road_validation.md: the estimator choice. Three seeds at one speed only run
    # it through (coverage over 3 seeds says nothing; the docs quote 120 seeds x 12 speeds).
    status, stdout = run_main("benchmarks/bench_band_estimator.py", ["--quick", "--seeds", "3"])
    assert status == 0
    assert re.search(r"smallest largest \|bias\| .*: \S+", stdout), stdout
    assert re.search(r"hann: exact bias of pitch band mean square", stdout), stdout


# -- Python in the docs --------------------------------------------------------------------
@pytest.mark.parametrize(
    ("where", "source"), documented_snippets(), ids=[w for w, _ in documented_snippets()]
)
def test_documented_python_runs(where, source, quick_campaign, tmp_path, monkeypatch):
    # Run where a user would: out/paper/ holds a campaign's results (the quick one's).
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "paper").symlink_to(quick_campaign[0], target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    exec(compile(source, where, "exec"), {"__name__": "__doc_snippet__"})  # noqa: S102


def test_liftoff_campaign_cut_down(tmp_path, monkeypatch):
    # campaigns/liftoff.toml with its vehicle, starts and amplitude range, at one speed and
    # one frequency, 2 halvings: 2 searches of 4 rides, and the onset table in the report.
    monkeypatch.chdir(ROOT)
    full = tomllib.loads((ROOT / "campaigns" / "liftoff.toml").read_text())
    onset = full["onset"] | {"frequencies_hz": [1.8], "steps": 2, "steady_s": 4.0}
    path = tmp_path / "liftoff_quick.toml"
    path.write_text(
        f'name = "liftoff_quick"\nvehicles = {json.dumps(full["vehicles"])}\n'
        "speeds_m_s = [12.0]\n[onset]\n"
        + "".join(f"{k} = {json.dumps(v)}\n" for k, v in onset.items())
        # The campaign's vehicle only, as the ablation's: a campaign of onset searches only
        # has no cases to name its vehicles, and its report took them from the cases (the
        # sensitivity table of no vehicle crashed after the rides).
        + "[postproc]\nbundled = false\n"
    )
    argv = ["--config", str(path), "--out", str(tmp_path / "out"), "--no-progress"]
    status, stdout = run_main("scripts/run_campaign.py", argv)
    assert status == 0, stdout
    assert "0 cases and 2 lift-off onset searches" in stdout
    assert "rides: 8 run" in stdout
    page = (tmp_path / "out" / "report.html").read_text()
    assert "Onset of lift-off: 2 bisection searches; where an onset was found (2)" in page
    # The campaign's vehicle in the vehicle table, its Figs. 2-3 and its sensitivity.
    assert '<td class="l">base</td>' in page and "Base vehicle, Tab. 1" in page
    assert "Amplitude characteristic |T| against speed and frequency" in page
    # No random road in the campaign: Fig. 3 says whose road it is drawn on.
    assert "Pitch PSD against speed and frequency on the paper's random road G_d" in (
        html.unescape(page)
    )
    assert "(the campaign has none), linear model (base)" in page
    assert "Sensitivity of the pitch ride (base, linear model)" in page
    # No case to compare: the verdict carries the searches, summary.csv its header alone
    # (it was empty, the verdict a heading alone), the printed table says why it is empty.
    verdict = page[page.index('id="verdict"') : page.index('id="vehicles"')]
    assert "Onset of lift-off: 2 bisection searches" in verdict
    summary = (tmp_path / "out" / "summary.csv").read_text().splitlines()
    assert len(summary) == 1 and summary[0].startswith("key,kind,vehicle,speed_m_s,freq_hz")
    assert "no harmonic or random cases to compare" in stdout
