"""Bad values on the command line: one line naming the option and value, exit 2, no ride.

Each row of :data:`BAD` runs a script's ``main(argv)`` with the ride, campaign and study
functions replaced by ones that fail the test, so "before any ride" is checked as well; two
rows run again as real subprocesses. A bug (an error that is not the library refusing a
value) keeps its traceback.
"""

import importlib
import os
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from conftest import ROOT

from porpoise.roads import HarmonicRoad
from porpoise.scripts import _cli

# (script, arguments, what the one line must contain). {tmp} is the test's folder with the
# files of _bad_files; {unwritable} a folder nobody here may write to.
BAD = [
    # ride.py: numbers
    ("ride", "--speed 0", ["--speed", "'0'", "allowed: a finite number > 0 m/s"]),
    ("ride", "--speed -3", ["--speed", "'-3'", "allowed"]),
    ("ride", "--speed nan", ["--speed", "'nan'", "allowed"]),
    ("ride", "--speed inf", ["--speed", "'inf'", "allowed"]),
    ("ride", "--speed fast", ["--speed", "'fast'", "allowed"]),
    ("ride", "--duration 0", ["--duration", "'0'", "allowed: a finite number > 0 s"]),
    ("ride", "--duration -1", ["--duration", "'-1'", "allowed"]),
    ("ride", "--duration nan", ["--duration", "'nan'", "allowed"]),
    ("ride", "--duration inf", ["--duration", "'inf'", "allowed"]),
    ("ride", "--duration 0.0005", ["--duration", "0.0005", "allowed: a whole number of time"]),
    ("ride", "--timestep 0", ["--timestep", "'0'", "allowed"]),
    ("ride", "--timestep -0.001", ["--timestep", "'-0.001'", "allowed"]),
    ("ride", "--timestep nan", ["--timestep", "'nan'", "allowed"]),
    ("ride", "--timestep inf", ["--timestep", "'inf'", "allowed"]),
    ("ride", "--output-rate 333", ["--output-rate", "333", "allowed: the step rate"]),
    ("ride", "--output-rate 0", ["--output-rate", "'0'", "allowed"]),
    ("ride", "--timestep 0.0007", ["--output-rate", "1/timestep_s = 1428.57 Hz", "allowed"]),
    ("ride", "--frequency 0", ["--frequency", "'0'", "allowed: a finite number > 0 Hz"]),
    ("ride", "--wavelength -2", ["--wavelength", "'-2'", "allowed"]),
    ("ride", "--amplitude -0.01", ["--amplitude", "-0.01", "allowed: >= 0 m"]),
    ("ride", "--amplitude nan", ["--amplitude", "nan", "allowed"]),
    ("ride", "--road random --seed -1", ["--seed", "'-1'", "allowed: a whole number >= 0"]),
    ("ride", "--integrator RK5", ["--integrator", "'RK5'", "choose from"]),
    ("ride", "--mode fly", ["--mode", "'fly'", "choose from"]),
    ("ride", "--wheel-radius", ["--mode", "'rig'", "--wheel-radius", "allowed: --mode drive"]),
    ("ride", "--frequency 1 --wavelength 2", ["--wavelength", "not allowed with"]),
    # an input the 200 Hz record aliases: nothing to fit (also with a ramped start)
    ("ride", "--frequency 150", ["--frequency", "150.0 Hz", "Nyquist frequency 100 Hz"]),
    ("ride", "--frequency 120 --start ramp", ["--frequency", "120.0 Hz", "allowed: an input"]),
    ("ride", "--wavelength 0.05", ["--wavelength", "0.05 m", "240 Hz", "--output-rate"]),
    # a coasting vehicle leaves the path its road is fed along: a flat road only
    (
        "ride",
        "--mode fiala --driven-axles none",
        ["--driven-axles", "'none'", "HarmonicRoad", "allowed: 'cg', 'front'", "flat road"],
    ),
    ("ride", "--mode fiala --driven-axles none --road random", ["--driven-axles", "RandomRoad"]),
    # beyond the driven tyres' traction the vehicle cannot hold its speed (and its path)
    (
        "ride",
        "--mode fiala --driven-axles rear --drawbar-pull 1e6",
        ["--drawbar-pull", "1000000.0", "at most 40446 N", "allowed: a pull below 40446 N"],
    ),
    # an option of another road is refused, not ignored
    ("ride", "--road random --frequency 1", ["--frequency", "not allowed with --road random"]),
    ("ride", "--road random --amplitude 0.01", ["--amplitude", "allowed: --amplitude, --freq"]),
    ("ride", "--road harmonic --seed 3", ["--seed", "not allowed with --road harmonic"]),
    ("ride", "--bogus 1", ["unrecognized arguments: --bogus 1"]),
    # ride.py: files
    ("ride", "--vehicle truck", ["--vehicle", "'truck'", "bundled vehicles: base"]),
    ("ride", "--vehicle {tmp}/none.toml", ["--vehicle", "none.toml", "not found"]),
    ("ride", "--vehicle {tmp}/folder.toml", ["--vehicle", "folder.toml", "Is a directory"]),
    ("ride", "--vehicle {tmp}/latin1.toml", ["--vehicle", "latin1.toml", "not UTF-8"]),
    ("ride", "--vehicle {tmp}/heavy.toml", ["--vehicle", "heavy.toml", "body.mass_kg", "-5"]),
    ("ride", "--road {tmp}/none.csv", ["--road", "none.csv", "allowed: harmonic, random"]),
    ("ride", "--road {tmp}/folder.toml", ["--road", "folder.toml", "allowed: harmonic"]),
    ("ride", "--road {tmp}/latin1.toml", ["--road", "latin1.toml", "not UTF-8"]),
    ("ride", "--road {tmp}/words.csv", ["--road", "words.csv:3", "'x'", "not a number"]),
    ("ride", "--road {tmp}/short.csv", ["--road", "short.csv", "holds 10 m", "needs 362.98 m"]),
    # ride.py: output paths, refused before the ride
    ("ride", "--out {tmp}/none/x.h5", ["--out", "x.h5", "not an existing folder"]),
    ("ride", "--out {tmp}/file.txt/x.h5", ["--out", "file.txt", "not an existing folder"]),
    ("ride", "--out {tmp}/folder.toml", ["--out", "folder.toml", "is a folder"]),
    ("ride", "--out {unwritable}/x.h5", ["--out", "x.h5", "cannot be written"]),
    ("ride", "--write-mjcf {tmp}/none/x.xml", ["--write-mjcf", "x.xml", "not an existing"]),
    # run_campaign.py
    ("run_campaign", "--workers 0", ["--workers", "'0'", "allowed: a whole number >= 1"]),
    ("run_campaign", "--workers two", ["--workers", "'two'", "allowed"]),
    ("run_campaign", "--quick --scheduler ''", ["--scheduler", "''", "allowed: tcp://HOST:PORT"]),
    ("run_campaign", "--quick --scheduler tcp://", ["--scheduler", "'tcp://'", "no host"]),
    ("run_campaign", "--quick --scheduler localhost:8786", ["--scheduler", "localhost:8786"]),
    (
        "run_campaign",
        "--quick --scheduler tcp://h:port",
        ["--scheduler", "tcp://h:port", "allowed"],
    ),
    ("run_campaign", "--quick --scheduler tcp://h:99999", ["--scheduler", "99999", "1-65535"]),
    ("run_campaign", "--quick --scheduler tcp://h:0", ["--scheduler", "tcp://h:0", "port 0"]),
    ("run_campaign", "--quick --scheduler tcp://[::1", ["--scheduler", "tcp://[::1", "allowed"]),
    ("run_campaign", "--quick --scheduler tcp://h:1/x", ["--scheduler", "more than HOST:PORT"]),
    ("run_campaign", "--quick --scheduler ftp://h:1", ["--scheduler", "'ftp'", "allowed"]),
    ("run_campaign", "--quick --scheduler-timeout -5", ["--scheduler-timeout", "'-5'", "allowed"]),
    ("run_campaign", "--quick --scheduler-timeout nan", ["--scheduler-timeout", "'nan'"]),
    ("run_campaign", "--quick --scheduler-timeout inf", ["--scheduler-timeout", "'inf'"]),
    ("run_campaign", "--quick --scheduler-timeout 0", ["--scheduler-timeout", "'0'", "> 0 s"]),
    (
        "run_campaign",
        "--quick --scheduler tcp://127.0.0.1:9 --scheduler-timeout 1",
        ["--scheduler", "cannot reach", "tcp://127.0.0.1:9", "within 1 s"],
    ),
    ("run_campaign", "--config {tmp}/none.toml", ["--config", "none.toml", "not found"]),
    ("run_campaign", "--config {tmp}/folder.toml", ["--config", "folder.toml", "Is a directory"]),
    ("run_campaign", "--config {tmp}/latin1.toml", ["--config", "latin1.toml", "not UTF-8"]),
    ("run_campaign", "--config {tmp}/campaign.toml", ["--config", "campaign.toml", "speeds_m_s"]),
    ("run_campaign", "--config quick --quick", ["--quick", "not allowed with --config"]),
    ("run_campaign", "--quick --out {tmp}/file.txt", ["--out", "file.txt", "is a file"]),
    ("run_campaign", "--quick --out {tmp}/file.txt/sub", ["--out", "file.txt", "is a file"]),
    ("run_campaign", "--quick --out {unwritable}/o", ["--out", "cannot be written"]),
    # linear_study.py, sensitivity.py
    ("linear_study", "--vehicle truck", ["--vehicle", "'truck'", "bundled vehicles"]),
    ("linear_study", "--vehicle {tmp}/folder.toml", ["--vehicle", "folder.toml", "directory"]),
    ("linear_study", "--vehicle {tmp}/latin1.toml", ["--vehicle", "latin1.toml", "not UTF-8"]),
    ("linear_study", "--out {tmp}/file.txt", ["--out", "file.txt", "is a file"]),
    ("linear_study", "--out {unwritable}/o", ["--out", "cannot be written"]),
    ("sensitivity", "--vehicle truck", ["--vehicle", "'truck'", "bundled vehicles"]),
    ("sensitivity", "--vehicle {tmp}/folder.toml", ["--vehicle", "folder.toml", "directory"]),
    ("sensitivity", "--vehicle {tmp}/latin1.toml", ["--vehicle", "latin1.toml", "not UTF-8"]),
    ("sensitivity", "--vehicle {tmp}/heavy.toml", ["--vehicle", "body.mass_kg", "-5"]),
    ("sensitivity", "--out {tmp}/file.txt/sub", ["--out", "file.txt", "is a file"]),
    # A set of vehicles that cannot be studied (a traceback, or a mix-up with a bundled one).
    ("linear_study", "--vehicle base --vehicle base", ["--vehicle", "listed twice", "'base'"]),
    ("linear_study", "--vehicle {tmp}/slash.toml", ["--vehicle", "'my/truck' is not allowed"]),
    ("linear_study", "--vehicle {tmp}/v1mod.toml", ["--vehicle", "named 'v1' like the bundled"]),
    ("linear_study", "--vehicle {tmp}/undamped.toml", ["--vehicle", "tyre_damping_n_s_m = 0"]),
    ("sensitivity", "--vehicle {tmp}/slash.toml", ["--vehicle", "'my/truck' is not allowed"]),
    ("sensitivity", "--vehicle {tmp}/v1mod.toml", ["--vehicle", "named 'v1' like the bundled"]),
    ("sensitivity", "--vehicle {tmp}/undamped.toml", ["--vehicle", "tyre_damping_n_s_m = 0"]),
    ("sensitivity", "--vehicle {tmp}/a0.toml", ["--vehicle", "front.distance_m = 0.0", "> 0"]),
    ("run_campaign", "--config {tmp}/undamped_campaign.toml", ["vehicles: vehicle undamped"]),
    ("run_campaign", "--config {tmp}/a0_campaign.toml", ["vehicles: vehicle a0", "both > 0"]),
    ("sensitivity", "--out {unwritable}/o", ["--out", "cannot be written"]),
]

#: What each script would run: replaced so that a row reaching it fails.
WORK = {
    "ride": ["run_ride", "write_ride", "build_mjcf"],
    "run_campaign": ["run_campaign", "report_campaign", "ResultsStore"],
    "linear_study": ["run_linear_study"],
    "sensitivity": ["run_sensitivity_study"],
}


def _bad_files(tmp: Path) -> None:
    (tmp / "folder.toml").mkdir()
    (tmp / "latin1.toml").write_bytes('name = "Bj\xf6rn"\n'.encode("latin-1"))
    base = (ROOT / "models" / "vehicles" / "base.toml").read_text()
    (tmp / "heavy.toml").write_text(base.replace("mass_kg = 11053.0", "mass_kg = -5.0"))
    (tmp / "words.csv").write_text("distance_m,height_m\n0,0\nx,0.01\n")
    (tmp / "short.csv").write_text("0,0\n10,0.01\n")
    (tmp / "campaign.toml").write_text('name = "c"\nvehicles = ["base"]\n')
    (tmp / "file.txt").write_text("not a folder\n")
    named = base.replace('name = "base"', 'name = "{}"')
    (tmp / "slash.toml").write_text(named.format("my/truck"))
    (tmp / "undamped.toml").write_text(named.format("undamped").replace("11400.0", "0.0"))
    assert (tmp / "undamped.toml").read_text().count("tyre_damping_n_s_m = 0.0") == 2
    (tmp / "a0.toml").write_text(
        named.format("a0").replace("distance_m = 1.475", "distance_m = 0.0")
    )
    v1 = (ROOT / "models" / "vehicles" / "v1.toml").read_text()
    (tmp / "v1mod.toml").write_text(v1.replace("1620547.0", "1500000.0"))
    for name in ("undamped", "a0"):
        (tmp / f"{name}_campaign.toml").write_text(
            f'name = "c"\nvehicles = ["{tmp / name}.toml"]\nspeeds_m_s = [8.0]\n'
            "[harmonic]\nfrequencies_hz = [1.5]\nsteady_s = 4.0\n"
        )


def _unwritable_folder(tmp: Path) -> Path | None:
    """A folder this process cannot create a file in (root ignores modes: try /sys, /proc)."""
    locked = tmp / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    for folder in (locked, Path("/sys"), Path("/proc")):
        try:
            with tempfile.TemporaryFile(dir=folder):
                pass
        except OSError:
            return folder
    return None


@pytest.fixture
def no_work(monkeypatch):
    """Replace what each script runs by a failure: a bad value must stop before it."""

    def ran(*args, **kwargs):
        raise AssertionError("the script got past its checks to the work")

    for script, names in WORK.items():
        module = importlib.import_module(f"porpoise.scripts.{script}")
        for name in names:
            monkeypatch.setattr(module, name, ran)


def _args(text: str, tmp: Path) -> list[str]:
    unwritable = _unwritable_folder(tmp) if "{unwritable}" in text else None
    if "{unwritable}" in text and unwritable is None:
        pytest.skip("no unwritable folder on this machine")
    return shlex.split(text.format(tmp=tmp, unwritable=unwritable))


@pytest.mark.parametrize(("script", "args", "words"), BAD, ids=[f"{s} {a}" for s, a, _ in BAD])
def test_bad_value_is_one_line_exit_2(script, args, words, tmp_path, no_work, capsys):
    _bad_files(tmp_path)
    main = importlib.import_module(f"porpoise.scripts.{script}").main
    t0 = time.perf_counter()
    with pytest.raises(SystemExit) as stop:
        main(_args(args, tmp_path))
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert err.endswith("\n") and len(err.splitlines()) == 1, err
    assert ": error: " in err and "Traceback" not in err
    for word in words:
        assert word in err, (word, err)
    # No hang (a malformed scheduler address cost 6-20 s in distributed).
    assert time.perf_counter() - t0 < 5.0


@pytest.mark.parametrize(
    ("script", "args", "word"),
    [
        ("scripts/ride.py", ["--speed", "0"], "argument --speed: '0' is out of range"),
        (
            "scripts/run_campaign.py",
            ["--quick", "--scheduler", ""],
            "argument --scheduler: scheduler address ''",
        ),
    ],
)
def test_bad_value_in_a_real_process(tmp_path, script, args, word):
    proc = subprocess.run(
        [sys.executable, str(ROOT / script), *args, "--out", str(tmp_path / "o")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and word in proc.stderr, proc.stderr
    assert proc.stdout == "" and os.listdir(tmp_path) == []


def test_a_bug_keeps_its_traceback(monkeypatch):
    # A ValueError that is not the library refusing a value (no __post_init__, not a file
    # error) is a bug: it propagates, and Python prints its traceback.
    from porpoise.scripts import ride

    def broken(name):
        raise ValueError("a bug, not a bad value")

    monkeypatch.setattr(ride, "load_vehicle", broken)
    with pytest.raises(ValueError, match="a bug"):
        ride.main(["--quick"])
    monkeypatch.undo()

    def crash(config):
        raise KeyError("position_m")

    monkeypatch.setattr(ride, "run_ride", crash)
    with pytest.raises(KeyError):
        ride.main(["--quick"])


def test_validation_errors_are_told_from_bugs():
    with pytest.raises(ValueError) as refused:
        HarmonicRoad(wavelength_m=-1.0)
    assert _cli.is_validation_error(refused.value)
    with pytest.raises(ValueError) as bug:
        int("x")
    assert not _cli.is_validation_error(bug.value)
    assert not _cli.is_validation_error(KeyError("x"))


def test_diverging_ride_is_one_line_naming_the_time_step(tmp_path, capsys):
    # Tyres of 1e9 N/m: a 68 Hz mode, unstable for RK4 at 10 ms (limit about 6.7 ms): refused
    # before the ride (sim.step_check), naming the mode.
    from porpoise.scripts import ride

    base = (ROOT / "models" / "vehicles" / "base.toml").read_text()
    stiff = tmp_path / "stiff.toml"
    stiff.write_text(base.replace("tyre_stiffness_n_m = 1.1e6", "tyre_stiffness_n_m = 1.0e9"))
    argv = ["--vehicle", str(stiff), "--timestep", "0.01", "--output-rate", "100", "--quick"]
    with pytest.raises(SystemExit) as stop:
        ride.main([*argv, "--out", str(tmp_path / "x.h5")])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "argument --timestep: 0.01 is unstable" in err
    assert "67.71 Hz" in err and "allowed: --timestep <= 0.00666" in err
    assert not (tmp_path / "x.h5").exists()
