"""The cross-validation report: one self-contained HTML page (figures embedded as base64 PNG)."""

from __future__ import annotations

import base64
import datetime as _dt
import html
from pathlib import Path

import numpy as np

from porpoise.models import coupling_coefficient, modes
from porpoise.sim import CampaignConfig

from ..analysis import AMPLITUDE_RTOL, CampaignAnalysis, case_metrics, overall_metrics, verdict

__all__ = ["write_report"]

_CSS = """
body{font-family:system-ui,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;
color:#222;line-height:1.45}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:1.8em}
table{border-collapse:collapse;font-size:.85em;margin:.6em 0}
td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#f3f3f3}
td.l,th.l{text-align:left}tr.lift td{background:#fff1e6}td.out{background:#f6c9c9}
.verdict{background:#eef6ee;border-left:4px solid #4a4;padding:.6em 1em}
img{max-width:100%;border:1px solid #ddd;margin:.4em 0}
figure{margin:1em 0}figcaption{font-size:.9em;color:#555}
"""


def _img(path: Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode()
    return f'<img alt="{html.escape(Path(path).name)}" src="data:image/png;base64,{data}">'


def _table(header: list[str], rows: list[list], classes: list[str] | None = None) -> str:
    out = ["<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>"]
    for i, r in enumerate(rows):
        cls = f' class="{classes[i]}"' if classes and classes[i] else ""
        cells = []
        for x in r:
            if isinstance(x, float):
                cells.append(f"<td>{x:.4g}</td>")
            else:
                cells.append(f'<td class="l">{html.escape(str(x))}</td>')
        out.append(f"<tr{cls}>" + "".join(cells) + "</tr>")
    return "\n".join(out) + "</table>"


def _vehicle_section(an: CampaignAnalysis) -> str:
    rows = []
    for v in an.vehicles.values():
        md = modes(v)
        rows.append(
            [
                v.name,
                v.description,
                v.m,
                v.J,
                v.a,
                v.b,
                v.k1,
                v.k2,
                v.c1,
                v.c2,
                coupling_coefficient(v),
                md.frequency_of("bounce"),
                md.frequency_of("pitch"),
            ]
        )
    return _table(
        [
            "name",
            "description",
            "m [kg]",
            "J [kg m²]",
            "a [m]",
            "b [m]",
            "k1 [N/m]",
            "k2 [N/m]",
            "c1 [N s/m]",
            "c2 [N s/m]",
            "s [1/(m s²)]",
            "f bounce [Hz]",
            "f pitch [Hz]",
        ],
        rows,
    )


def _campaign_section(config: CampaignConfig) -> str:
    """The campaign's settings as listed in ``results.h5`` (its post-processing aside)."""
    c = config.to_attrs()
    items = [
        f"<li>{html.escape(k)}: {html.escape(str(v))}</li>"
        for k, v in c.items()
        if k not in ("postproc",)
    ]
    return "<ul>" + "".join(items) + "</ul>"


def _ratio(sim: np.ndarray, lin: np.ndarray) -> np.ndarray:
    """sim / lin, nan where the linear value is 0 (no road content in the band)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lin > 0.0, sim / lin, np.nan)


def _random_tables(an: CampaignAnalysis) -> str:
    """Per band and speed: sim/linear band RMS ratio (outside the interval shaded) and the
    record length needed for +-10 % at the campaign's confidence."""
    cases = sorted(an.random, key=lambda c: (c.vehicle, c.speed_m_s, c.seed))
    labels = cases[0].bands.labels
    head = "".join(f"<th>{html.escape(lab)}</th>" for lab in labels)

    def row(c, values, bad, fmt=".3g"):
        cells = "".join(
            f"<td{' class=out' if b else ''}>{format(x, fmt) if np.isfinite(x) else '–'}</td>"
            for x, b in zip(values, bad, strict=True)
        )
        lift = f" ({100 * float(np.max(c.share_off_ground)):.1f} % off)" if c.lifted else ""
        return (
            f'<tr><td class="l">{html.escape(c.vehicle)} {c.speed_m_s:g} m/s '
            f"seed {c.seed}{lift}</td>{cells}</tr>"
        )

    out = [
        "<h3>Model error alone: band RMS of pitch angle, simulated / linear response to the "
        "same road</h3>",
        "<p>The linear model driven by the very road each ride saw (each axle's input through "
        "its own transfer function), over the same window and through the same band estimator "
        f"({html.escape(cases[0].estimator)}): the chance of the road and of the finite record "
        "is the same on both sides and cancels. Shaded: off by more than "
        f"{100 * AMPLITUDE_RTOL:g} % (the harmonic roads' accuracy target); –: the road holds no "
        "content in the band at this speed.</p>",
        f"<table><tr><th>case \\ band [Hz]</th>{head}</tr>",
    ]
    out += [
        row(
            c,
            c.pitch_ratio_same_road,
            np.abs(c.pitch_ratio_same_road - 1.0) > AMPLITUDE_RTOL,
            ".4f",
        )
        for c in cases
    ]
    out.append("</table>")
    out += [
        "<h3>Band RMS of pitch angle, simulated / linear</h3>",
        f"<p>Shaded: the linear value lies outside the simulated value's "
        f"{100 * an.confidence:g} % interval.</p>",
        f"<table><tr><th>case \\ band [Hz]</th>{head}</tr>",
    ]
    out += [
        row(
            c,
            _ratio(c.sim_pitch_rms_rad, c.lin_pitch_rms_rad),
            ~c.pitch_within_ci & c.has_road_content,
        )
        for c in cases
    ]
    out.append("</table><h3>Band RMS of pitch acceleration, simulated / linear</h3>")
    out.append(f"<table><tr><th>case \\ band [Hz]</th>{head}</tr>")
    out += [
        row(
            c,
            _ratio(c.sim_acc_rms_rad_s2, c.lin_acc_rms_rad_s2),
            ~c.acc_within_ci & c.has_road_content,
        )
        for c in cases
    ]
    out.append(
        "</table><h3>Is the record long enough? Record needed for a ±10 % band RMS "
        f"at {100 * an.confidence:g} % confidence [s]</h3>"
    )
    out.append(
        f"<p>Shaded: longer than the record used ({cases[0].record_s:.0f} s after the "
        "transient). Degrees of freedom from the linear PSD's shape in each band and the "
        f"estimator's taper ({html.escape(cases[0].estimator)}; "
        "docs/random_road_validation.md).</p>"
    )
    out.append(f"<table><tr><th>case \\ band [Hz]</th>{head}</tr>")
    out += [row(c, c.required_record_s, c.required_record_s > c.record_s) for c in cases]
    out.append("</table>")
    return "\n".join(out)


def write_report(
    an: CampaignAnalysis,
    config: CampaignConfig,
    figures: dict[str, Path],
    path,
    *,
    code_version: str = "",
    timings: dict | None = None,
    sections: list | None = None,
    verdict_extra: list[str] | None = None,
) -> Path:
    """Write the report to ``path`` and return it.

    Parameters
    ----------
    an : CampaignAnalysis
    config : CampaignConfig
        The campaign: its name, description and settings head the page.
    figures : dict {caption: PNG path}
        Embedded in this order.
    path : output HTML path
    code_version : str
    timings : dict, optional
        Run figures (wall time, cases run/skipped, speed-up) to show.
    sections : list of (title, preformatted text), optional
        Further sections (e.g. the sensitivity ranking), shown before the figures.
    verdict_extra : list of str, optional
        Sentences the verdict gains (a campaign of several models: what each changes).
    """
    m = overall_metrics(an)
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>porpoise report: {html.escape(config.name)}</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>porpoise cross-validation report: {html.escape(config.name)}</h1>",
        f"<p>{html.escape(config.description)}</p>",
        f"<p>Generated {_dt.datetime.now(_dt.UTC).strftime('%Y-%m-%d %H:%M UTC')} by porpoise "
        f"{html.escape(code_version)}. MuJoCo rigid body on unilateral Kelvin-Voigt tyres "
        "(they leave the road when they would pull) against the paper's linear spectral "
        "transmittance T(jw) = phi/x1.</p>",
        "<h2>Verdict</h2><div class='verdict'>"
        + "".join(f"<p>{html.escape(s)}</p>" for s in [*verdict(an), *(verdict_extra or [])])
        + "</div>",
        "<h2>Vehicle</h2>",
        _vehicle_section(an),
        "<h2>Campaign</h2>",
        _campaign_section(config),
    ]
    if timings:
        parts.append(
            "<p>"
            + ", ".join(f"{html.escape(k)}: {html.escape(str(v))}" for k, v in timings.items())
            + "</p>"
        )
    parts.append("<h2>Overall metrics</h2>")
    parts.append(
        _table(
            ["metric", "value"],
            [
                [k, v if not isinstance(v, list) else ", ".join(v) or "-"]
                for k, v in m.__dict__.items()
            ],
        )
    )
    shifts = an.peak_shift()
    if shifts:
        parts.append("<h3>Peak frequency per speed</h3>")
        parts.append(
            _table(
                [
                    "vehicle",
                    "speed [m/s]",
                    "branch",
                    "sim peak [Hz]",
                    "linear peak [Hz]",
                    "shift [Hz]",
                    "lift-off",
                ],
                [
                    [
                        s.vehicle,
                        s.speed_m_s,
                        s.branch,
                        s.sim_peak_hz,
                        s.lin_peak_hz,
                        s.shift_hz,
                        "yes" if s.lifted else "no",
                    ]
                    for s in shifts
                ],
                ["lift" if s.lifted else "" for s in shifts],
            )
        )
    if an.random:
        parts.append(_random_tables(an))
    for title, text in sections or []:
        parts.append(f"<h2>{html.escape(title)}</h2><pre>{html.escape(text)}</pre>")
    parts.append("<h2>Figures</h2>")
    for caption, p in figures.items():
        parts.append(
            f"<figure>{_img(p)}<figcaption>{html.escape(caption)} "
            f"(data: {html.escape(Path(p).with_suffix('.csv').name)})</figcaption>"
            "</figure>"
        )
    rows = case_metrics(an)
    parts.append(
        "<h2>Metrics per case</h2><p>Rows shaded: a tyre left the road, so the "
        "linear model is not valid there. Ratio: simulated over linear pitch "
        "amplitude (harmonic) or broadband 0.5-20 Hz pitch RMS (random).</p>"
    )
    parts.append("<details><summary>show all cases</summary>")
    parts.append(
        _table(
            [
                "kind",
                "speed [m/s]",
                "f [Hz]",
                "seed",
                "sim [mrad]",
                "linear [mrad]",
                "ratio",
                "phase err [°]",
                "bands in CI",
                "off front",
                "off rear",
                "longest flight [s]",
                "min force / static, front",
                "rear",
                "steady",
            ],
            [
                [
                    r.kind,
                    r.speed_m_s,
                    r.freq_hz,
                    r.seed,
                    1e3 * r.sim_value,
                    1e3 * r.lin_value,
                    r.ratio,
                    r.phase_error_deg,
                    r.bands_within_ci,
                    r.share_off_front,
                    r.share_off_rear,
                    r.longest_flight_s,
                    r.min_force_ratio_front,
                    r.min_force_ratio_rear,
                    "yes" if r.steady else "no",
                ]
                for r in rows
            ],
            ["lift" if r.lifted else "" for r in rows],
        )
    )
    parts.append("</details></body></html>")
    path = Path(path)
    path.write_text("\n".join(parts))
    return path
