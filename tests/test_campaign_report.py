"""The main command end to end (--quick): results store layout, summary, figures, report."""

import csv
import dataclasses
import json
import re
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "run_campaign.py"


@pytest.fixture(scope="module")
def quick_run(quick_campaign):
    # python scripts/run_campaign.py --quick, once per session (tests/conftest.py).
    out, proc = quick_campaign
    return out, proc.stdout


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_outputs_exist_and_summary_matches_store(quick_run):
    out, stdout = quick_run
    for name in ("results.h5", "summary.csv", "report.html"):
        assert (out / name).is_file()
    assert "report:" in stdout and "harmonic" in stdout
    rows = _rows(out / "summary.csv")
    with h5py.File(out / "results.h5", "r") as f:
        assert len(rows) == len(f["cases"]) == 8
        assert set(f["summary"]["key"].asstr()[()]) == set(f["cases"])
        overall = json.loads(f["summary"].attrs["overall"])
        assert overall["n_harmonic"] == 6 and overall["n_random"] == 2


def test_store_is_plain_h5py(quick_run):
    # Readable with h5py alone: every dataset is numeric, bool or string; every attribute a
    # number, bool, string or array of them (no object dtype, so no pickles anywhere).
    out, _ = quick_run
    seen = []

    def check(name, obj):
        if isinstance(obj, h5py.Dataset):
            assert obj.dtype.kind in "fiub" or h5py.check_string_dtype(obj.dtype), name
            seen.append(name)
        for key, value in obj.attrs.items():
            arr = np.asarray(value)
            assert arr.dtype.kind in "fiubUSO" and (
                arr.dtype.kind != "O" or isinstance(value, str)
            ), (name, key)

    with h5py.File(out / "results.h5", "r") as f:
        json.loads(f.attrs["campaign"])
        f.visititems(check)
        case = next(iter(f["cases"].values()))
        assert case["pitch_rad"].attrs["units"] == "rad"
        assert json.loads(case.attrs["config"])["vehicle"]["name"] == "base"
    assert any(n.endswith("derived/sim_pitch_rms_rad") for n in seen)


def test_cross_validation_numbers(quick_run):
    out, _ = quick_run
    rows = _rows(out / "summary.csv")
    harm = [r for r in rows if r["kind"] == "harmonic"]
    unlifted = [r for r in harm if r["lifted"] == "False"]
    lifted = [r for r in harm if r["lifted"] == "True"]
    assert unlifted and lifted
    # Without lift-off the simulation equals the linear model to the MuJoCo issue's 0.5 %.
    for r in unlifted:
        assert abs(float(r["ratio"]) - 1.0) < 0.005, r
    # At 12 m/s near the pitch resonance the front tyre leaves the road and the amplitude
    # falls to about a third of the linear one (docs/rides.md: 0.37).
    res = [
        r
        for r in lifted
        if float(r["speed_m_s"]) == 12.0 and abs(float(r["freq_hz"]) - 1.78) < 0.01
    ]
    assert len(res) == 1
    assert 0.3 < float(res[0]["ratio"]) < 0.45
    assert 0.3 < float(res[0]["share_off_front"]) < 0.5


def test_figures_and_report(quick_run):
    out, _ = quick_run
    # Figs. 2, 3, 6, 7, 8 from the rides, the lift-off map, the time histories of the worst
    # lifted ride, the same-road band ratios, two sensitivity figures; the linear study's
    # Figs. 2-3 in their own folder (quick: postproc.bundled = false, so the base vehicle
    # only, no Figs. 4-5); every PNG with its data as CSV.
    figs = sorted((out / "figures").glob("*.png"))
    assert len(figs) == 10 and (out / "figures" / "time_histories.png").is_file()
    linear = sorted((out / "linear_study").glob("*.png"))
    assert {p.name for p in linear} == {
        "amplitude_map_base.png",
        "amplitude_curves_base.png",
        "pitch_psd_map_base.png",
    }
    for png in figs + linear:
        assert png.with_suffix(".csv").is_file() or list(png.parent.glob(png.stem + "*.csv"))
    page = (out / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 12
    assert "Tyre lift-off as nonlinear dynamics" in page
    assert "Verdict" in page and "linear model holds" in page
    assert "long enough" in page
    assert "Sensitivity of the pitch ride (base, linear model)" in page
    assert "Ranking by peak PSD" in page
    # Issue 12: the same-road ratio per band and speed, and the six-vehicle sensitivity table.
    ratio = (out / "figures" / "band_ratio_same_road_base.csv").read_text().splitlines()
    assert ratio[0] == "speed_m_s,band_hz,ratio" and len(ratio) == 1 + 2 * 17
    assert "Model error alone" in page
    table = (out / "figures" / "sensitivity_table.csv").read_text().splitlines()
    assert table[0] == "vehicle,parameter,mean_abs_elasticity,max_abs_elasticity"
    assert "pitch_inertia_fixed_frequency" in page and "question for the campaign" in page
    assert {r.split(",")[0] for r in table[1:]} == {"base"}


def test_report_with_the_bundled_vehicles(quick_run, tmp_path):
    # postproc.bundled = true (the default of every other campaign): the same stored rides
    # reported with Figs. 4-5 (versions 1-5 against base) and the six vehicles' sensitivity,
    # on two workers (figures rendered in worker processes): the numbers as on one.
    import shutil

    from porpoise.postproc.studies import TableBlock, report_campaign
    from porpoise.sim import ResultsStore, load_campaign

    out, _ = quick_run
    config = load_campaign("quick")
    config = dataclasses.replace(
        config, postproc=dataclasses.replace(config.postproc, bundled=True)
    )
    folder = tmp_path / "bundled"
    shutil.copytree(out, folder, ignore=shutil.ignore_patterns("figures", "linear_study"))
    outputs = report_campaign(ResultsStore(folder), config, workers=2)
    linear = {p.name for p in (folder / "linear_study").glob("*.png")}
    assert {"comparison_fig4.png", "comparison_fig5.png"} <= linear
    page = outputs.report.read_text()
    assert page.count("data:image/png;base64,") == 14 and "every bundled vehicle" in page
    numbers = [int(n) for n in re.findall(r'<span class="label">Fig\. (\d)\.</span>', page)]
    assert numbers == [2, 3, 4, 5, 6, 7, 8]  # the paper's order
    table = (folder / "figures" / "sensitivity_table.csv").read_text().splitlines()
    assert {r.split(",")[0] for r in table[1:]} == {"base", "v1", "v2", "v3", "v4", "v5"}
    # The table of |elasticity| holds elasticities only; each vehicle's s is in its caption
    # (a row of s values sat among them, -0.86 under "base mean").
    blocks = [b for sec in outputs.sections for b in sec.blocks if isinstance(b, TableBlock)]
    (block,) = [b for b in blocks if b.caption.startswith("|elasticity| d ln Q / d ln p of the p")]
    assert [row[0] for row in block.rows] == [
        r.split(",")[1] for r in table[1:] if r.startswith("base,")
    ]
    assert "coupling coefficient s of eq. (7) [1/(m s²)]: base −0.86, v1 " in block.caption
    # The campaign's own outputs do not depend on the vehicles added or the workers.
    for name in ("summary.csv", "figures/fig6_amplitude_base.csv", "figures/liftoff_map_base.csv"):
        assert (folder / name).read_text() == (out / name).read_text(), name


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--config", "no/such.toml"], "not found"),
        (["--workers", "0"], "--workers"),
        (
            ["--quick", "--scheduler", "tcp://127.0.0.1:9", "--scheduler-timeout", "2"],
            "cannot reach",
        ),
    ],
)
def test_bad_invocations_fail_before_any_case(tmp_path, args, words):
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), *args, "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert words in proc.stderr
    assert not (tmp_path / "o" / "results.h5").exists()


def test_bad_config_file_fails_at_once(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(
        'vehicles = ["base"]\nspeeds_m_s = [5.0]\n[harmonic]\n'
        "frequencies_hz = [1.0]\namplitude_mm = 15\n"
    )
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--config", str(cfg), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert "harmonic.amplitude_mm" in proc.stderr


def test_report_on_one_process_equals_the_pool(quick_run, tmp_path):
    # The rides are read and compared on the report's pool in chunks (start_analysis), in
    # one process here: every table the report writes is the same, to the last digit.
    import shutil

    from porpoise.postproc.studies import report_campaign
    from porpoise.sim import ResultsStore, load_campaign

    out, _ = quick_run
    folder = tmp_path / "serial"
    shutil.copytree(out, folder, ignore=shutil.ignore_patterns("figures", "linear_study"))
    # CSV files an earlier run left beside the figures (a resumed folder whose campaign
    # changed: a sweep's lift-off maps, more time histories) are not the figures' data.
    stale = ["liftoff_map_base_up_abrupt.csv", "time_histories_7.csv", "fig6_amplitude_base_x.csv"]
    for name in stale:
        (folder / "figures").mkdir(exist_ok=True)
        (folder / "figures" / name).write_text("stale\n")
    (folder / "linear_study").mkdir()
    (folder / "linear_study" / "amplitude_map_base_old.csv").write_text("stale\n")
    outputs = report_campaign(ResultsStore(folder), load_campaign("quick"), workers=1)
    page = outputs.report.read_text()
    for name in [*stale, "amplitude_map_base_old.csv"]:
        assert name not in page, name
    assert "fig6_amplitude_base.csv" in page and "time_histories_0.csv" in page
    tables = sorted(p.relative_to(out) for p in [out / "summary.csv", *out.glob("figures/*.csv")])
    assert len(tables) > 5
    for name in tables:
        assert (folder / name).read_text() == (out / name).read_text(), name


def test_a_report_prunes_what_its_predecessor_wrote_and_it_did_not(tmp_path):
    # Figures of a vehicle or section the campaign no longer has stayed in figures/ for
    # ever; files no report wrote (a user's notes) must survive every report.
    import json
    import os
    import time

    from porpoise.postproc.studies.campaign_report import WRITTEN_MANIFEST, prune_stale_outputs

    folder = tmp_path / "figures"
    folder.mkdir()
    old = time.time_ns() - 3_600_000_000_000  # an hour ago
    for name in ("fig6_amplitude_v1.png", "fig6_amplitude_v1.csv", "notes.txt"):
        (folder / name).write_text("x")
        os.utime(folder / name, ns=(old, old))
    (folder / WRITTEN_MANIFEST).write_text(
        json.dumps(["fig6_amplitude_v1.png", "fig6_amplitude_v1.csv", "fig6_amplitude_base.png"])
    )
    began = time.time_ns()
    (folder / "fig6_amplitude_base.png").write_text("new")  # this report's
    gone = prune_stale_outputs(folder, began)
    assert sorted(p.name for p in gone) == ["fig6_amplitude_v1.csv", "fig6_amplitude_v1.png"]
    assert sorted(p.name for p in folder.iterdir()) == sorted(
        [WRITTEN_MANIFEST, "fig6_amplitude_base.png", "notes.txt"]
    )
    assert json.loads((folder / WRITTEN_MANIFEST).read_text()) == ["fig6_amplitude_base.png"]
    # A report that rewrites nothing new deletes nothing it did not list (no manifest yet:
    # the folder of an older porpoise keeps its files).
    (folder / WRITTEN_MANIFEST).unlink()
    assert prune_stale_outputs(folder, time.time_ns()) == []
    assert (folder / "notes.txt").exists()
