"""The linear study script in --quick mode: files written, numbers equal to the library's."""

from pathlib import Path

import numpy as np
import pytest

from porpoise.models import load_vehicle
from porpoise.models.linear import transmittance
from porpoise.postproc import peak_table, pitch_psd, predict_band_rms
from porpoise.postproc.studies import StudyGrid, run_linear_study
from porpoise.roads import RoadSpectrum

# CSV numbers are written with 10 significant digits.
RTOL_CSV = 1e-9


def _csv(path: Path) -> tuple[list[str], np.ndarray]:
    header = path.read_text().splitlines()[0].split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


@pytest.fixture(scope="module")
def study(documented_linear_study):
    # The script on base and a vehicle file (a copy of v1's), tests/conftest.py.
    return documented_linear_study


def test_files_written(study):
    for stem in ("amplitude_map", "amplitude_curves", "pitch_psd_map"):
        for name in ("base", "v1"):
            assert (study / f"{stem}_{name}.png").stat().st_size > 10_000
            assert (study / f"{stem}_{name}.csv").exists()
    for name in (
        "table_base.csv",
        "table_v1.csv",
        "band_rms_base.csv",
        "summary.csv",
        "comparison_fig4.png",
        "comparison_fig4_vs_speed.csv",
        "comparison_fig4_at_10_m_s.csv",
    ):
        assert (study / name).exists(), name
    assert not (study / "comparison_fig5.png").exists()  # v3-v5 not studied


def test_tables_equal_library(study):
    v = load_vehicle("base")
    lib = peak_table(v, StudyGrid.quick().table_speed_m_s)
    header, data = _csv(study / "table_base.csv")
    assert header[:3] == ["speed_m_s", "peak_freq_hz", "peak_gain_rad_m"]
    np.testing.assert_allclose(data[:, 0], lib.speed_m_s, rtol=RTOL_CSV)
    np.testing.assert_allclose(data[:, 1], lib.peak_freq_hz, rtol=RTOL_CSV)
    np.testing.assert_allclose(data[:, 2], lib.peak_gain_rad_m, rtol=RTOL_CSV)
    np.testing.assert_allclose(data[:, 4], lib.pitch_hz, rtol=RTOL_CSV)
    lines = (study / "summary.csv").read_text().splitlines()
    assert lines[0].split(",")[:5] == [
        "vehicle",
        "bounce_hz",
        "pitch_hz",
        "coupling_s_1_m_s2",
        "resonance_hz",
    ]
    row = dict(zip(lines[0].split(","), lines[1].split(","), strict=True))
    assert row["vehicle"] == "base"
    assert float(row["resonance_hz"]) == pytest.approx(lib.resonance_hz, rel=RTOL_CSV)
    assert 1.77 < float(row["resonance_hz"]) < 1.79
    assert float(row["coupling_s_1_m_s2"]) == pytest.approx(-0.86, abs=0.005)


def test_maps_and_comparison_equal_library(study):
    v1 = load_vehicle("v1")
    header, rows = _csv(study / "amplitude_map_v1.csv")
    assert header == ["freq_hz", "speed_m_s", "gain_rad_m"]
    grid = StudyGrid.quick()
    assert rows.shape == (grid.freq_hz.size * grid.speed_m_s.size, 3)
    np.testing.assert_allclose(
        rows[:, 2], np.abs(transmittance(v1, rows[:, 0], rows[:, 1])), rtol=RTOL_CSV
    )
    header, rows = _csv(study / "pitch_psd_map_v1.csv")
    road = RoadSpectrum.paper()
    np.testing.assert_allclose(rows[:, 2], pitch_psd(v1, road, rows[:, 0], rows[:, 1]), rtol=1e-8)
    header, rows = _csv(study / "comparison_fig4_vs_speed.csv")
    assert header[0] == "speed_m_s" and header[1].startswith("pitch_psd_rad2_hz_base_at_")
    f_res = peak_table(v1, grid.table_speed_m_s).resonance_hz
    np.testing.assert_allclose(rows[:, 2], pitch_psd(v1, road, f_res, rows[:, 0]), rtol=1e-8)
    _, rows = _csv(study / "band_rms_base.csv")
    pred = predict_band_rms(load_vehicle("base"), road, grid.table_speed_m_s)
    np.testing.assert_allclose(rows[:, 3], pred.pitch_rms_rad.ravel(), rtol=RTOL_CSV)


def test_duplicate_vehicle_names_refused(tmp_path):
    base = load_vehicle("base")
    with pytest.raises(ValueError, match="distinct names"):
        run_linear_study([base, base], tmp_path, StudyGrid.quick())
