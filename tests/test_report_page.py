"""The report as a page: sections as data, numbers for people, a contents list whose anchors
resolve, a verdict split into what holds and what fails, tables instead of preformatted text
(tests/test_report_browser.py renders it in Chromium)."""

import html
import re

import numpy as np
import pytest

from porpoise.postproc import Finding
from porpoise.postproc.studies import (
    Cell,
    Column,
    FigureBlock,
    Paragraph,
    Section,
    TableBlock,
    format_number,
)
from porpoise.postproc.studies.html_report import _section, _table, _unique_anchors

NNBSP = "\u202f"  # the thousands separator


@pytest.mark.parametrize(
    ("value", "fmt", "text"),
    [
        (11053.0, "auto", f"11{NNBSP}053"),  # Tab. 1's mass
        (38412.0, "auto", f"38{NNBSP}412"),
        (1.1e6, "auto", f"1{NNBSP}100{NNBSP}000"),
        (1620547.0, "auto", f"1{NNBSP}620{NNBSP}547"),  # v1's k1, every digit kept
        (1.475, "auto", "1.475"),
        (-0.8591, "auto", "\u22120.8591"),
        (1.55e-4, "auto", "1.55\u00a0×\u00a010⁻⁴"),  # not 0.000155 or 1.55e-04
        (4.208e-5, "percent", "0.0042\u00a0%"),  # not 4.208e-05
        (0.046, "percent", "4.6\u00a0%"),
        (0.179, "percent", "17.9\u00a0%"),
        (1.0, "percent", "100\u00a0%"),
        (1140.4, "int", "1140"),
        (16.03, ".1f", "16.0"),
        (float("nan"), "auto", "–"),
        (None, "auto", "–"),
        (True, "auto", "yes"),
        ("base", "text", "base"),
        (12345.0, "text", f"12{NNBSP}345"),  # a number in a column of words
    ],
)
def test_numbers_for_people(value, fmt, text):
    assert format_number(value, fmt) == text


def test_tables_are_tables_that_scroll_in_their_own_box():
    t = TableBlock(
        (Column("ride", "text"), Column("0.5 Hz", ".3g"), Column("1 Hz", ".3g")),
        (("base 4 m/s", 1.49, Cell(0.668, "out")), ("base 12 m/s", 1.69, 0.647)),
        caption="Band RMS ratio",
        row_marks=("", "lift"),
    )
    page = _table(t)
    assert page.startswith('<div class="scroll"><table><caption>Band RMS ratio</caption>')
    assert '<td class="out">0.668</td>' in page and '<tr class="lift">' in page
    assert '<td class="l">base 4 m/s</td>' in page
    with pytest.raises(ValueError, match="row 0 has 2 cells"):
        TableBlock((Column("a"),), ((1, 2),))


def test_sections_get_distinct_anchors_and_render_their_blocks(tmp_path):
    png = tmp_path / "fig6_amplitude_base.png"
    png.write_bytes(b"\x89PNG\r\n\x1a\n")
    (tmp_path / "fig6_amplitude_base.csv").write_text("a\n1\n")
    s = Section("Lift-off (base)", (Paragraph("a < b"), FigureBlock("Amplitudes.", png, 6)))
    twice = _unique_anchors([s, Section("Lift-off (base)")])
    assert [x.anchor for x in twice] == ["lift-off-base", "lift-off-base-2"]
    page = _section(s, tmp_path)
    assert '<section id="lift-off-base"><h2>Lift-off (base)</h2>' in page
    assert "<p>a &lt; b</p>" in page
    assert '<span class="label">Fig. 6.</span> Amplitudes.' in page
    assert '<a href="fig6_amplitude_base.csv">fig6_amplitude_base.csv</a>' in page
    # The embedded image opens its PNG beside the report at full size.
    assert '<a href="fig6_amplitude_base.png"><img alt="fig6_amplitude_base.png"' in page
    with pytest.raises(ValueError, match="kind = 'maybe'"):
        Finding("maybe", "text")


@pytest.fixture(scope="module")
def page(quick_campaign):
    return (quick_campaign[0] / "report.html").read_text()


def _text(page: str) -> str:
    """The page without its embedded images and markup."""
    return html.unescape(
        re.sub(r"<[^>]+>", " ", re.sub(r"data:image/png;base64,[^\"']+", "", page))
    )


def test_contents_link_every_section_and_every_anchor_resolves(page):
    ids = set(re.findall(r'id="([^"]+)"', page))
    links = re.findall(r'href="#([^"]+)"', page)
    assert links and set(links) <= ids
    sections = re.findall(r'<section id="([^"]+)"><h2>', page)
    assert set(sections) <= set(links)  # the contents name every top-level section
    for title in ("Verdict", "Vehicles", "Campaign", "Figures as the paper draws them"):
        assert f">{title}</a>" in page


def test_verdict_says_what_holds_and_what_fails(page):
    holds = re.search(r'<div class="verdict holds"><h3>What holds</h3><ul>(.*?)</ul>', page)
    fails = re.search(r'<div class="verdict fails"><h3>What fails</h3><ul>(.*?)</ul>', page)
    assert holds and "linear model holds" in holds.group(1)
    assert fails and "It fails where a tyre leaves the road" in fails.group(1)


def test_no_preformatted_text_dicts_or_machine_numbers(page, quick_campaign):
    text = _text(page)
    assert "<pre" not in page
    assert "{'" not in text and "':" not in text  # no Python dict dumps
    assert str(quick_campaign[0]) not in page and "/work/" not in page and "/tmp/" not in page
    # No Python float exponents (1.105e+04, 4.208e-05) outside the figures. Python always
    # signs them; unsigned, the commit hash of the version line (0.1.0+gc5e76b1) matched.
    assert not re.findall(r"\d[eE][+-]\d\d", text), re.findall(r"\S*\d[eE][+-]\d\d\S*", text)
    assert f"11{NNBSP}053" in text  # the base vehicle's mass, Tab. 1
    assert "ISO 8608 class E" in text
    # The sections that were <pre> text are tables now.
    for caption in ("Mean |elasticity|", "The parameters as the paper varied them"):
        assert re.search(r"<caption>" + re.escape(html.escape(caption)), page), caption


@pytest.mark.parametrize(
    ("extra", "row"),
    [
        ({}, ("mode", "rig (each tyre driven from below by its road input)")),
        # A drive-mode campaign showed "touch only" (a Fiala switch), the Fiala one not its
        # driven axles, a models campaign "rig" alone, an ablation "rig" for every step.
        (
            {"mode": "drive", "drive": {"wheel_radius": True}},
            ("mode", "drive (the vehicle travels over the road): wheel radius"),
        ),
        (
            {"mode": "fiala", "drive": {"driven_axles": "both"}},
            (
                "mode",
                "fiala (the full multibody model, Fiala tyres): driven axles both, Fiala "
                "normal force",
            ),
        ),
        (
            {"models": ["rig", "fiala"]},
            (
                "models",
                "rig (each tyre driven from below by its road input); fiala (the full "
                "multibody model, Fiala tyres): driven axles cg, Fiala normal force",
            ),
        ),
        (
            {"ablation": {"steps": ["rig", "wheel_radius", "drawbar_pull"], "drawbar_pull_n": 2e4}},
            (
                "ablation steps",
                "rig (rig; no unsprung masses) → wheel_radius (drive: wheel radius) → "
                "drawbar_pull (fiala: driven axles both, Fiala normal force, drawbar pull 20 "
                "kN at 0.5 m)",
            ),
        ),
    ],
)
def test_campaign_table_names_the_models_that_ran(extra, row):
    from porpoise.postproc.studies.report_tables import campaign_table
    from porpoise.sim import parse_campaign

    config = parse_campaign(
        {
            "name": "m",
            "vehicles": ["base"],
            "speeds_m_s": [8.0],
            "harmonic": {"frequencies_hz": [1.0], "steady_s": 4.0},
        }
        | extra
    )
    rows = dict(campaign_table(config).rows)
    assert (row[0], rows[row[0]]) == row
    assert len({"mode", "models", "ablation steps"} & set(rows)) == 1


def test_campaign_table_names_a_measured_profile(tmp_path):
    # A measured road was described as a generated one ("ISO 8608 class E ...; seeds 1").
    from porpoise.postproc.studies.report_tables import campaign_table
    from porpoise.sim import parse_campaign

    x = np.arange(0.0, 400.0, 0.05)
    np.savetxt(tmp_path / "road.csv", np.column_stack([x, 0.01 * np.sin(x)]), delimiter=",")
    base = {"name": "p", "vehicles": ["base"], "speeds_m_s": [4.0]}
    measured = parse_campaign(
        base | {"random": {"profile": str(tmp_path / "road.csv"), "duration_s": 25.0}}
    )
    row = dict(campaign_table(measured).rows)["random road"]
    assert row.startswith("the measured profile road.csv, the same at every speed (linear ")
    assert "seeds" not in row and row.endswith("; 25 s per ride")
    generated = parse_campaign(base | {"random": {"duration_s": 25.0, "seeds": [1, 2]}})
    row = dict(campaign_table(generated).rows)["random road"]
    assert row.startswith("G_d(Ω0) = ") and row.endswith("; seeds 1, 2; 25 s per ride")


def test_campaign_table_states_the_onset_bisection():
    # It read "amplitude 1-50 mm in 6 bisection steps": six halvings of 1-50 mm are not
    # the 1.2 % intervals the searches end with (they halve [A_crit / 1.5, 1.4 A_crit]).
    from porpoise.postproc.studies.report_tables import campaign_table
    from porpoise.sim import load_campaign

    row = dict(campaign_table(load_campaign("liftoff")).rows)["lift-off onset searches"]
    assert "the bracket [A_crit / 1.5, 1.4 A_crit] around the linear critical amplitude " in row
    assert (
        "halved 6 times (a final interval 1.2 % wide), within the amplitude limits 1-50 mm" in row
    )


def test_metrics_per_case_show_periodicity(page):
    # The verdict counts rides that are not periodic; the per-case table had no such column
    # (only "steady", a different test: the ablation page's 23 against 12 "no").
    assert "<th class=l>steady</th><th class=l>periodic</th>" in page


def test_ablation_steps_of_one_model_are_told_apart():
    # touch_only and rolling_wheels read alike ("fiala: driven axles cg, Fiala normal force"):
    # they differ in the wheels, which the row now says.
    from porpoise.postproc.studies.report_tables import campaign_table
    from porpoise.sim import load_campaign

    row = dict(campaign_table(load_campaign("ablation")).rows)["ablation steps"]
    assert (
        "touch_only (fiala: driven axles cg, Fiala normal force; the drive mode's wheels: light "
        "spins, 10x slip stiffness, no rolling resistance) → rolling_wheels (fiala: driven axles "
        "cg, Fiala normal force) → "
    ) in row
