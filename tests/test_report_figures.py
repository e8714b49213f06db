"""Figures as the paper draws them: Figs. 7-8 against speed, the PSD map beside Fig. 3, the
linear onset on the rides' grid, wheelbase lines named for what they are, one colour scale
across versions, and one figure number per paper figure in the report."""

import dataclasses
import re

import numpy as np
import pytest
from matplotlib.collections import LineCollection, QuadMesh
from matplotlib.contour import ContourSet

from porpoise.models import load_vehicle
from porpoise.postproc import FrequencySpeedMap, wheelbase_residual, wheelbase_zeros_are_exact
from porpoise.postproc.figures import (
    amplitude_map_figure,
    band_speed_figure,
    liftoff_map_figure,
    pitch_psd_map_figure,
)
from porpoise.postproc.figures.campaign import _outline
from porpoise.postproc.studies import StudyGrid, analyse_cases, run_linear_study
from porpoise.postproc.studies import linear_study as linear_study_module
from porpoise.sim import ResultsStore, load_campaign

FREQS = np.linspace(0.2, 10.0, 99)


@pytest.fixture(scope="module")
def quick_analysis(quick_campaign):
    """The quick campaign's rides (tests/conftest.py) against the linear model."""
    config = load_campaign("quick")
    store = ResultsStore(quick_campaign[0])
    return analyse_cases(store, config.cases(), config.postproc)


def test_wheelbase_lines_are_zeros_only_for_a_symmetric_vehicle():
    # At f = nV/(a+b) both axles see the same input: T = PHI/X1 + PHI/X2, zero only if the
    # rear axle's pitch response cancels the front one's. A vehicle symmetric about its CG
    # (a = b, k1 = k2, c1 = c2) cancels exactly (to round-off); v1 and v2 (|s| ~ 40) do not.
    base = load_vehicle("base")
    symmetric = dataclasses.replace(base, rear=base.front)
    assert (symmetric.a, symmetric.k2, symmetric.c2) == (symmetric.b, base.k1, base.c1)
    assert wheelbase_residual(symmetric, FREQS) < 1e-12
    exact = {n: wheelbase_zeros_are_exact(load_vehicle(n), FREQS) for n in ("base", "v1", "v2")}
    assert exact == {"base": True, "v1": False, "v2": False}
    gain = FrequencySpeedMap(
        "v1", "pitch gain |T|", "rad/m", FREQS, np.array([2.0, 4.0]), np.ones((99, 2)), 2.98
    )
    labels = [
        t.get_text()
        for t in amplitude_map_figure(gain, 1.44, zeros_exact=False)
        .figure.axes[0]
        .get_legend()
        .get_texts()
    ]
    assert any(t.startswith("wheelbase filter") for t in labels), labels


def test_maps_of_several_versions_share_one_colour_scale(tmp_path, monkeypatch):
    seen = {}

    def spy(name, draw):
        def wrapped(m, *args, **kw):
            seen.setdefault(name, []).append(kw["vmax"])
            return draw(m, *args, **kw)

        monkeypatch.setattr(linear_study_module, name, wrapped)

    spy("amplitude_map_figure", linear_study_module.amplitude_map_figure)
    spy("psd_map_figure", linear_study_module.psd_map_figure)
    vehicles = [load_vehicle(n) for n in ("base", "v4")]
    run_linear_study(vehicles, tmp_path, StudyGrid.quick())
    for name, tops in seen.items():
        assert len(tops) == 2 and tops[0] == tops[1], (name, tops)
    # v4 (J = 64 671 kg m^2) peaks higher than base (5.79 rad/m): its |T| sets the common top.
    assert seen["amplitude_map_figure"][0] > 7.0


def test_band_rms_against_speed(quick_analysis):
    drawn = band_speed_figure(quick_analysis, "base", "pitch")
    cases = [c for c in quick_analysis.random if c.vehicle == "base"]
    (table,) = drawn.tables
    assert table.header[-2:] == ("share_off_ground_front", "share_off_ground_rear")
    assert len(table.rows) == len(cases) * len(cases[0].bands)
    main = drawn.figure.axes[0]
    assert main.get_yscale() == "log" and main.get_xlabel() == ""
    # The lift-off share is written at each speed, not one "lift-off" tag.
    shares = {t.get_text() for t in drawn.figure.axes[1].texts}
    worse = [100 * float(np.max(c.share_off_ground)) for c in cases]
    assert shares == {f"{p:.1f} %" if p < 10 else f"{p:.0f} %" for p in worse}
    assert len(shares) == len(cases) == 2  # 4.6 % and 18 % in the quick campaign


def test_psd_map_is_a_map_not_curves(quick_analysis):
    drawn = pitch_psd_map_figure(quick_analysis, "base")
    maps = drawn.figure.axes[:2]  # the colour bar's own mesh aside
    meshes = [c for ax in maps for c in ax.collections if isinstance(c, QuadMesh)]
    assert len(meshes) == 2
    lin, sim = meshes
    assert (lin.norm.vmin, lin.norm.vmax) == (sim.norm.vmin, sim.norm.vmax)
    (table,) = drawn.tables
    assert table.header == ("speed_m_s", "freq_hz", "sim_psd_rad2_hz", "lin_psd_rad2_hz")


def test_onset_outline_is_closed_and_on_the_rides_grid():
    inside = np.zeros((4, 5), dtype=bool)
    inside[1:3, 1:4] = True  # a 2 x 3 block: perimeter 2 (2 + 3) = 10 cell edges
    speeds, freqs = np.array([1.0, 2.0, 3.0, 4.0, 5.0]), np.array([1.0, 1.5, 2.0, 2.5])
    segments = _outline(inside, speeds, freqs)
    assert len(segments) == 10
    vertices = {}
    for a, b in segments:
        for p in (a, b):
            vertices[p] = vertices.get(p, 0) + 1
        assert a[0] == b[0] or a[1] == b[1]  # along a cell edge
    # Every vertex joins exactly two edges: one closed curve, no loose ends, no crossings.
    assert set(vertices.values()) == {2}
    assert {p[0] for p in vertices} == {1.5, 4.5} | {1.5, 2.5, 3.5, 4.5}


def test_liftoff_map_outlines_the_linear_onset_without_contours(quick_analysis):
    drawn = liftoff_map_figure(quick_analysis, "base")
    ax = drawn.figure.axes[0]
    assert not [c for c in ax.collections if isinstance(c, ContourSet)]
    (outline,) = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert len(outline.get_segments()) > 0


def test_one_number_per_paper_figure_in_the_papers_order(quick_campaign):
    page = (quick_campaign[0] / "report.html").read_text()
    numbers = [int(n) for n in re.findall(r'<span class="label">Fig\. (\d)\.</span>', page)]
    # quick: postproc.bundled = false, so no Figs. 4-5 (versions 1-5 against base; their
    # place in the order: tests/test_campaign_report.py, the bundled report).
    assert numbers == [2, 3, 6, 7, 8]
    captions = re.findall(r"<figcaption>(.*?)</figcaption>", page)
    assert len(captions) == page.count("data:image/png;base64,")
    # The others are named, not numbered.
    assert sum(c.startswith('<span class="label">Fig. ') for c in captions) == 5


@pytest.mark.parametrize(
    ("vehicles", "bundled", "captions"),
    [
        (("base", "v1"), False, ["Version 1 against base (coupling"]),
        (("base", "v2", "v3", "v5"), False, ["Version 2 against", "Versions 3, 5 against"]),
        (("base",), True, ["Versions 1-2 against base (coupling", "Versions 3-5 against base"]),
    ],
)
def test_comparison_captions_name_the_versions_drawn(vehicles, bundled, captions, tmp_path):
    # "Versions 1-2 against base" stood under a Fig. 4 that drew v1 alone.
    from porpoise.models import load_vehicle
    from porpoise.postproc.analysis import CampaignAnalysis
    from porpoise.postproc.studies.campaign_report import _linear_study
    from porpoise.sim import parse_campaign

    config = parse_campaign(
        {
            "name": "c",
            "vehicles": list(vehicles),
            "speeds_m_s": [8.0],
            "harmonic": {"frequencies_hz": [1.0], "steady_s": 4.0},
            "postproc": {"bundled": bundled},
        }
    )
    an = CampaignAnalysis(vehicles={n: load_vehicle(n) for n in vehicles}, harmonic=None)
    names = [f"{kind}_{n}.png" for n in vehicles for kind in ("amplitude_map", "pitch_psd_map")]
    drawn = set(vehicles) | ({"v1", "v2", "v3", "v4", "v5"} if bundled else set())
    figs = [
        f"comparison_fig{n}.png"
        for n, vs in ((4, "v1 v2"), (5, "v3 v4 v5"))
        if drawn & set(vs.split())
    ]
    files = [tmp_path / n for n in names + figs]
    blocks = _linear_study(an, config, files)
    got = [b.caption for b in blocks if b.number in (4, 5)]
    assert len(got) == len(captions)
    for caption, start in zip(got, captions, strict=True):
        assert caption.startswith(start), caption
    # Fig. 3 names the road: the paper's, the campaign having no random road.
    fig3 = [b.caption for b in blocks if b.number == 3]
    assert fig3[0].startswith("Pitch PSD against speed and frequency on the paper's random road")
