"""The cross-validation report: one self-contained HTML page (figures embedded as base64 PNG).

The page reads at any width from 800 px up without sideways scrolling: text wraps, figures
scale to the column, and a wide table scrolls inside its own box. A table of contents links
every section; the verdict comes first, split into what holds and what fails. Everything
shown is data (:mod:`.report_content`): this module only renders it.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
from pathlib import Path

from porpoise.sim import CampaignConfig

from ..analysis import CampaignAnalysis, Finding, overall_metrics, verdict_findings
from .report_content import (
    Cell,
    FigureBlock,
    Paragraph,
    Section,
    TableBlock,
    anchor_of,
    format_number,
)
from .report_tables import campaign_table, case_table, overall_table, run_table, vehicle_table

__all__ = ["report_sections", "write_report"]

_CSS = """
*,*::before,*::after{box-sizing:border-box}
html{-webkit-text-size-adjust:100%}
body{font-family:system-ui,sans-serif;max-width:1150px;margin:1.5em auto;padding:0 1em;
color:#222;line-height:1.45;overflow-wrap:break-word}
h1{font-size:1.6em;margin-bottom:.3em}
h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.8em}
h3{margin-top:1.4em}
p,li,figcaption,td,th{overflow-wrap:anywhere}
nav.toc{background:#f7f7f7;border:1px solid #ddd;padding:.5em 1em;margin:1em 0}
nav.toc ol{margin:.2em 0;padding-left:1.4em}nav.toc>ol>li{margin:.15em 0}
nav.toc a{text-decoration:none}nav.toc a:hover{text-decoration:underline}
@media (min-width:1000px){nav.toc>ol{columns:2;column-gap:2em}nav.toc>ol>li{break-inside:avoid}}
.scroll{max-width:100%;overflow-x:auto;margin:.6em 0}
table{border-collapse:collapse;font-size:.85em}
caption{caption-side:top;text-align:left;font-size:.95em;color:#444;padding:.2em 0}
td,th{border:1px solid #ccc;padding:2px 6px;text-align:right;white-space:nowrap;
overflow-wrap:normal}
th{background:#f3f3f3}td.l,th.l{text-align:left;white-space:normal;min-width:8em}td.l:first-child{min-width:11em}
tr.lift td{background:#fff1e6}td.out{background:#f6c9c9}
.verdict{border-left:5px solid;padding:.4em 1em;margin:.8em 0}
.verdict h3{margin:.3em 0}.verdict ul{margin:.3em 0;padding-left:1.3em}
.verdict li{margin:.3em 0}
.holds{background:#eef6ee;border-color:#3a8f3a}.holds li::marker{content:"✓  ";color:#3a8f3a}
.fails{background:#fbeeee;border-color:#c0392b}.fails li::marker{content:"✗  ";color:#c0392b}
.notes{background:#f4f4f4;border-color:#999}
img{max-width:100%;height:auto;border:1px solid #ddd;margin:.4em 0;display:block}
figure{margin:1.2em 0}figcaption{font-size:.9em;color:#444}
figcaption .label{font-weight:600}figcaption .data{color:#666}
details>summary{cursor:pointer;color:#225;margin:.4em 0}
"""


def _img(path: Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode()
    return f'<img alt="{html.escape(Path(path).name)}" src="data:image/png;base64,{data}">'


def _csv_files(f: FigureBlock) -> list[Path]:
    """The figure's data files: as given, else ``<stem>.csv`` and ``<stem>_<suffix>.csv``."""
    if f.data is not None:
        return list(f.data)
    png = Path(f.path)
    return list(FigureBlock.named_after(png, png.parent.glob(png.stem + "*.csv")))


def _cell(value, fmt: str, left: bool) -> str:
    mark = ""
    if isinstance(value, Cell):
        mark, value = value.mark, value.value
    text = value if fmt == "text" and isinstance(value, str) else format_number(value, fmt)
    classes = " ".join(c for c in ("l" if left else "", mark) if c)
    cls = f' class="{classes}"' if classes else ""
    return f"<td{cls}>{html.escape(text)}</td>"


def _table(t: TableBlock) -> str:
    head = "".join(
        f"<th{' class=l' if c.fmt == 'text' else ''}>{html.escape(c.label)}</th>" for c in t.columns
    )
    body = []
    for i, row in enumerate(t.rows):
        mark = t.row_marks[i] if t.row_marks else ""
        cls = f' class="{mark}"' if mark else ""
        cells = "".join(
            _cell(x, c.fmt, c.fmt == "text") for x, c in zip(row, t.columns, strict=True)
        )
        body.append(f"<tr{cls}>{cells}</tr>")
    caption = f"<caption>{html.escape(t.caption)}</caption>" if t.caption else ""
    out = (
        f'<div class="scroll"><table>{caption}<thead><tr>{head}</tr></thead>'
        f"<tbody>{''.join(body)}</tbody></table></div>"
    )
    if t.collapsed:
        out = f"<details><summary>{html.escape(t.collapsed)}</summary>{out}</details>"
    return out


def _figure(f: FigureBlock, report_dir: Path) -> str:
    data = []
    for csv in _csv_files(f):
        try:
            href = csv.resolve().relative_to(report_dir.resolve()).as_posix()
        except ValueError:  # not below the report: name it only
            data.append(html.escape(csv.name))
            continue
        data.append(f'<a href="{html.escape(href)}">{html.escape(csv.name)}</a>')
    image = _img(f.path)
    try:  # the embedded image opens the PNG beside the report at full size
        href = Path(f.path).resolve().relative_to(report_dir.resolve()).as_posix()
        image = f'<a href="{html.escape(href)}">{image}</a>'
    except ValueError:
        pass
    label = f'<span class="label">{html.escape(f.label)}.</span> ' if f.label else ""
    files = f' <span class="data">(data: {", ".join(data)})</span>' if data else ""
    return (
        f'<figure id="fig-{html.escape(anchor_of(Path(f.path).stem))}">{image}'
        f"<figcaption>{label}{html.escape(f.caption)}{files}</figcaption></figure>"
    )


def _block(b, report_dir: Path) -> str:
    if isinstance(b, Paragraph):
        return f"<p>{html.escape(b.text)}</p>"
    if isinstance(b, TableBlock):
        return _table(b)
    if isinstance(b, FigureBlock):
        return _figure(b, report_dir)
    raise TypeError(f"a report block is a Paragraph, TableBlock or FigureBlock, not {b!r}")


def _section(s: Section, report_dir: Path, level: int = 2) -> str:
    h = f"h{min(level, 4)}"
    parts = [f'<section id="{html.escape(s.anchor)}"><{h}>{html.escape(s.title)}</{h}>']
    parts += [_block(b, report_dir) for b in s.blocks]
    parts += [_section(sub, report_dir, level + 1) for sub in s.subsections]
    parts.append("</section>")
    return "\n".join(parts)


def _toc(sections: list[Section]) -> str:
    def items(ss) -> str:
        out = []
        for s in ss:
            sub = f"<ol>{items(s.subsections)}</ol>" if s.subsections else ""
            out.append(
                f'<li><a href="#{html.escape(s.anchor)}">{html.escape(s.title)}</a>{sub}</li>'
            )
        return "".join(out)

    return (
        f'<nav class="toc" id="contents"><strong>Contents</strong><ol>{items(sections)}</ol></nav>'
    )


def _verdict(findings: list[Finding]) -> str:
    boxes = []
    for kind, css, title in (
        ("holds", "holds", "What holds"),
        ("fails", "fails", "What fails"),
        ("note", "notes", "Notes"),
    ):
        mine = [f.text for f in findings if f.kind == kind]
        if mine:
            items = "".join(f"<li>{html.escape(t)}</li>" for t in mine)
            boxes.append(f'<div class="verdict {css}"><h3>{title}</h3><ul>{items}</ul></div>')
    return "\n".join(boxes)


def _unique_anchors(sections: list[Section], seen: set | None = None) -> list[Section]:
    """The sections with a distinct anchor each (a repeated title gets -2, -3, ...)."""
    seen = set() if seen is None else seen
    out = []
    for s in sections:
        anchor, k = s.anchor, 2
        while anchor in seen:
            anchor, k = f"{s.anchor}-{k}", k + 1
        seen.add(anchor)
        subs = tuple(_unique_anchors(list(s.subsections), seen))
        out.append(Section(s.title, s.blocks, subs, anchor))
    return out


def report_sections(
    an: CampaignAnalysis, config: CampaignConfig, sections: list[Section], timings: dict | None
) -> list[Section]:
    """The page's sections in order: verdict, vehicles, campaign, overall metrics, the given
    ``sections``, every case."""
    campaign = [campaign_table(config)]
    if timings:
        campaign.append(run_table(timings))
    return [
        Section("Verdict"),
        Section("Vehicles", (vehicle_table(an),)),
        Section("Campaign", tuple(campaign)),
        Section(
            "Overall metrics",
            (overall_table(overall_metrics(an), coexistence_searched=_rides_inputs_twice(an)),),
        ),
        *sections,
        Section("Metrics per case", (case_table(an),)),
    ]


def write_report(
    an: CampaignAnalysis,
    config: CampaignConfig,
    sections: list[Section],
    path,
    *,
    code_version: str = "",
    timings: dict | None = None,
    verdict_extra: list[str] | None = None,
    verdict_lead: str = "",
) -> Path:
    """Write the report to ``path`` and return it.

    Parameters
    ----------
    an : CampaignAnalysis
    config : CampaignConfig
        The campaign: its name, description and settings head the page.
    sections : list of Section
        The campaign's own sections (figures as the paper draws them, lift-off, ablation,
        sensitivity), shown after the overall metrics, in this order.
    path : output HTML path
        Figures are embedded; their CSV files are linked relative to it.
    code_version : str
    timings : dict, optional
        Run figures (cases run/skipped, wall time, speed-up) to show.
    verdict_extra : list of str, optional
        Sentences the verdict gains (a campaign of several models: what each changes),
        shown among its notes.
    verdict_lead : str, optional
        A sentence above the verdict's boxes, what its findings are of (a campaign of several
        models or steps: the first one's).
    """
    path = Path(path)
    all_sections = _unique_anchors(report_sections(an, config, sections, timings))
    findings = verdict_findings(an) + [Finding("note", t) for t in verdict_extra or ()]
    body = []
    for s in all_sections:
        if s.anchor == "verdict":
            lead = f'<p class="lead">{html.escape(verdict_lead)}</p>' if verdict_lead else ""
            body.append(
                f'<section id="verdict"><h2>Verdict</h2>{lead}{_verdict(findings)}</section>'
            )
        else:
            body.append(_section(s, path.parent))
    page = [
        "<!doctype html><html lang='en'><head><meta charset='utf-8'>",
        "<meta name='viewport' content='width=device-width, initial-scale=1'>",
        f"<title>porpoise report: {html.escape(config.name)}</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<header><h1>porpoise cross-validation report: {html.escape(config.name)}</h1>",
        f"<p>{html.escape(config.description)}</p>",
        f"<p>Generated {_dt.datetime.now(_dt.UTC).strftime('%Y-%m-%d %H:%M UTC')} by porpoise "
        f"{html.escape(code_version)}. MuJoCo rigid body on unilateral Kelvin-Voigt tyres "
        "(they leave the road when they would pull) against the paper's linear spectral "
        "transmittance T(jω) = φ/x1. Figures are numbered as in the paper (Figs. 2-8); "
        "porpoise's own figures are named.</p></header>",
        _toc(all_sections),
        *body,
        "</body></html>",
    ]
    path.write_text("\n".join(page))
    return path


def _rides_inputs_twice(an: CampaignAnalysis) -> bool:
    """Some harmonic input is ridden more than one way (a sweep, or several starts), so that
    coexisting steady states could show."""
    h = an.harmonic
    return h is not None and (len(set(h.branch)) > 1 or len(set(h.start)) > 1)
