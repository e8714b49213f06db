"""The report in a real browser: headless Chromium renders it at 800 and 1400 px.

benchmarks/report_screenshots.py drives Chromium over the DevTools protocol on a pipe and
checks that every image decodes, that nothing reaches past the page's width (wide tables
scroll inside their own box) and that every anchor and every linked CSV file resolves. The
test skips only where no Chromium is installed; .ci/run installs Debian's ``chromium`` and
sets PORPOISE_REQUIRE_BROWSER=1, so in CI a missing browser fails instead.
"""

import importlib.util
import os
import struct

import pytest
from conftest import ROOT

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _tool():
    spec = importlib.util.spec_from_file_location(
        "report_screenshots", ROOT / "benchmarks" / "report_screenshots.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def tool():
    module = _tool()
    if module.find_browser() is None:
        message = (
            "no Chromium on this machine (apt-get install -y chromium, as .ci/run does; or "
            "PORPOISE_BROWSER=/path/to/chrome): the report is not checked in a browser"
        )
        if os.environ.get("PORPOISE_REQUIRE_BROWSER"):
            pytest.fail(message + ", though PORPOISE_REQUIRE_BROWSER is set")
        pytest.skip(message)
    return module


def _png_size(path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, path
    return struct.unpack(">II", data[16:24])


def test_quick_report_reads_at_800_and_1400_px(tool, quick_campaign, tmp_path):
    # The quick campaign's report (tests/conftest.py) at both widths, with screenshots.
    report = quick_campaign[0] / "report.html"
    checks = tool.check_report(report, shots_dir=tmp_path)
    assert [c.width_px for c in checks] == [800, 1400]
    for c in checks:
        assert not c.problems, (c.width_px, c.problems)
        f = c.found
        assert f["width"] == c.width_px and f["scroll_width"] <= c.width_px
        # Every figure of the page is an image that decoded; the contents link every
        # section; the figures' CSV files are linked and exist.
        assert f["images"] == report.read_text().count("data:image/png;base64,") >= 10
        assert f["anchors"] >= 8
        assert any(h.startswith("figures/") and h.endswith(".csv") for h in f["local_links"])
        assert _png_size(tmp_path / f"report_{c.width_px}px.png") == (
            c.width_px,
            tool.SCREEN_HEIGHT_PX,
        )


def test_the_checks_catch_a_broken_page(tool, tmp_path):
    # A control: a page that scrolls sideways, an image that does not decode, a link to no
    # anchor and one to a missing file are each reported; a box that scrolls inside is not.
    page = tmp_path / "bad.html"
    page.write_text(
        "<!doctype html><html><body><a href='#nowhere'>x</a><a href='#here'>y</a>"
        "<h2 id='here'>here</h2><img alt='broken' src='data:image/png;base64,AAAA'>"
        f"<table><tr><td style='white-space:nowrap'>{'W' * 200}</td></tr></table>"
        "<div style='overflow-x:auto'><div style='width:3000px'>scrolls inside</div></div>"
        "<a href='missing.csv'>data</a></body></html>"
    )
    (check,) = tool.check_report(page, widths_px=(800,))
    problems = "\n".join(check.problems)
    assert "scrolls sideways" in problems and "td" in problems
    assert "broken" in problems and "#nowhere" in problems and "missing.csv" in problems
    assert "3000" not in problems and "#here" not in problems
