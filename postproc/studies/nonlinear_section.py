"""The report's lift-off section: coexisting branches and jumps, non-periodic responses,
time histories of selected rides, and the onset searches of the campaign.

:func:`nonlinear_section` reads what it needs beyond the analysis (time histories, the onset
searches' rides) from the store, writes its figures and returns the section as data
(:class:`.report_content.Section`: paragraphs, tables, figures).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from porpoise.models import static_axle_loads
from porpoise.sim import CampaignConfig, ResultsStore, onset_results

from ..analysis import (
    BRANCH_BOUNCE_RTOL,
    BRANCH_PITCH_RTOL,
    BRANCH_SHARE_ATOL,
    PERIODIC_SPREAD,
    CampaignAnalysis,
    OnsetPoint,
    critical_amplitude_map,
    onset_sentence,
)
from ..figures import onset_map_figure, save_figure, time_history_figure
from .report_content import Column, FigureBlock, Paragraph, Section, TableBlock

__all__ = ["nonlinear_section", "onset_points"]

# The time histories show the last few input periods of a ride.
_HISTORY_PERIODS = 4


def _history(store: ResultsStore, an: CampaignAnalysis, i: int, label: str):
    h = an.harmonic
    ((attrs, series),) = store.read_cases(
        [h.key[i]], names=("t_s", "pitch_rad", "bounce_m", "tyre_force_n")
    )
    t = series["t_s"]
    keep = t >= t[-1] - _HISTORY_PERIODS / h.freq_hz[i]
    loads = static_axle_loads(an.vehicles[h.vehicle[i]])
    return (
        label,
        t[keep],
        series["pitch_rad"][keep],
        series["bounce_m"][keep],
        series["tyre_force_n"][keep],
        np.array([loads.front_n, loads.rear_n]),
    )


def _describe(h, i: int) -> str:
    return (
        f"{h.vehicle[i]} {h.speed_m_s[i]:g} m/s {h.freq_hz[i]:.2f} Hz, {h.branch[i]} "
        f"({h.start[i]} start): pitch {1e3 * h.sim_amplitude_rad[i]:.1f} mrad "
        f"(half peak-to-peak {1e3 * h.sim_half_range_rad[i]:.1f}), bounce "
        f"{1e3 * h.bounce_amplitude_m[i]:.1f} mm, off the road "
        f"{100 * h.share_off_ground[i, 0]:.0f} % front / {100 * h.share_off_ground[i, 1]:.0f} % "
        "rear"
    )


#: How the onset table reads a search's end (``OnsetStatus``).
_ONSET_STATUS = {
    "found": "found",
    "below_range": "lifted at the smallest amplitude",
    "above_range": "on the road at the largest amplitude",
}


def onset_points(store: ResultsStore, config: CampaignConfig) -> list[OnsetPoint]:
    """The results of the campaign's finished onset searches, replayed from the store."""
    return [
        OnsetPoint(
            r.vehicle,
            r.speed_m_s,
            r.freq_hz,
            r.start.value,
            r.status.value,
            r.lo_m,
            r.hi_m,
            r.linear_m,
        )
        for r in onset_results(config, store)
    ]


def nonlinear_section(
    store: ResultsStore, config: CampaignConfig, an: CampaignAnalysis, fig_dir: Path
) -> tuple[Section | None, list[str]]:
    """The lift-off section, its figures written into ``fig_dir`` (None if the campaign has
    neither harmonic rides nor onset searches), and the verdict's sentence on the onset
    searches (none without them)."""
    blocks: list = []
    verdict: list[str] = []
    h = an.harmonic
    if h is not None and len(h):
        coex, periodic = h.coexisting, h.periodic
        # Coexistence is seen only where an input is ridden more than one way.
        tested = any(len(rows) > 1 for rows in h.input_groups().values())
        blocks.append(
            Paragraph(
                f"{int(coex.sum())} of {len(h)} harmonic rides sit on one of several "
                f"coexisting steady states (another start or the sweep from the other side "
                f"settled elsewhere: pitch amplitude differing by > {100 * BRANCH_PITCH_RTOL:g} "
                f"%, bounce by > {100 * BRANCH_BOUNCE_RTOL:g} % (both widened by the larger "
                "fit's drift over its window where a ride has not settled), a tyre's "
                f"time off the road by > {100 * BRANCH_SHARE_ATOL:g} points, or a tyre lifting "
                "in one and not the other)."
                if tested
                else "Coexisting steady states are not looked for: every input is ridden one "
                'way only (one start, no sweeps; harmonic.start = ["abrupt", "ramp"] or '
                "a sweep rides each input from two sides)."
            )
        )
        blocks.append(
            Paragraph(
                f"{int((~periodic).sum())} of {len(periodic)} "
                f"{'is' if int((~periodic).sum()) == 1 else 'are'} not periodic at the input "
                "frequency (samples "
                f"once per period spread over more than {100 * PERIODIC_SPREAD:g} % of the "
                "amplitude): their first-harmonic fit describes a modulated or sub-harmonic "
                "motion."
            )
        )
        under = h.lifted & (h.sim_half_range_rad > 1.1 * h.sim_amplitude_rad)
        blocks.append(
            Paragraph(
                f"Under lift-off the first harmonic understates the motion: half the pitch "
                f"range is more than 10 % above the fitted amplitude in {int(under.sum())} of "
                f"{int(h.lifted.sum())} lifted rides."
            )
        )
        spans = [c for c in h.coexistence() if c.intervals_hz]
        if spans:

            def hz(pairs) -> str:
                text = [
                    f"{a:.2f}" if f"{a:.2f}" == f"{b:.2f}" else f"{a:.2f}-{b:.2f}" for a, b in pairs
                ]
                return ", ".join(text) or "–"

            blocks.append(
                TableBlock(
                    (
                        Column("vehicle", "text"),
                        Column("speed [m/s]"),
                        Column("branches coexist [Hz]", "text"),
                        Column("up sweep leaves its branch [Hz]", "text"),
                        Column("down sweep leaves its branch [Hz]", "text"),
                    ),
                    tuple(
                        (
                            c.vehicle,
                            c.speed_m_s,
                            hz(c.intervals_hz),
                            hz(c.up_jumps_hz),
                            hz(c.down_jumps_hz),
                        )
                        for c in spans
                    ),
                    caption="Coexisting steady states and the jumps of the sweeps, per speed.",
                )
            )
        rides = []
        lifted = h.lifted
        if lifted.any():
            worst = int(np.argmax(np.where(lifted, h.lin_amplitude_rad - h.sim_amplitude_rad, -1)))
            rides.append(_history(store, an, worst, "worst lifted ride: " + _describe(h, worst)))
        pairs = [rows for rows in h.input_groups().values() if coex[rows[0]] and len(rows) > 1]
        if pairs:
            # The input whose branches differ most in pitch amplitude.
            rows = max(pairs, key=lambda r: np.ptp(h.sim_amplitude_rad[r]))
            a = max(rows, key=lambda i: h.sim_amplitude_rad[i])
            b = min(rows, key=lambda i: h.sim_amplitude_rad[i])
            rides += [
                _history(store, an, a, "coexisting pair, upper: " + _describe(h, a)),
                _history(store, an, b, "coexisting pair, lower: " + _describe(h, b)),
            ]
        if rides:
            written = save_figure(
                time_history_figure(rides, "Time histories of selected harmonic rides"),
                fig_dir / "time_histories",
            )
            what = "the worst lifted ride" + (" and a coexisting pair" if pairs else "")
            blocks.append(
                FigureBlock.of(
                    f"Time histories of selected rides: {what} (last {_HISTORY_PERIODS} input "
                    "periods; pitch, bounce, tyre forces over their static loads).",
                    written,
                )
            )
    points = onset_points(store, config) if config.onset is not None else []
    if points:
        sentence = onset_sentence(points)
        blocks.append(Paragraph(sentence))
        verdict.append(sentence)
        blocks.append(
            TableBlock(
                (
                    Column("vehicle", "text"),
                    Column("speed [m/s]"),
                    Column("f [Hz]", ".2f"),
                    Column("start", "text"),
                    Column("status", "text"),
                    Column("simulated onset, from [mm]", ".2f"),
                    Column("to [mm]", ".2f"),
                    Column("linear A_crit [mm]", ".2f"),
                    Column("linear model", "text"),
                ),
                tuple(
                    (
                        p.vehicle,
                        p.speed_m_s,
                        p.freq_hz,
                        p.start,
                        _ONSET_STATUS.get(p.status, p.status),
                        1e3 * p.lo_m,
                        1e3 * p.hi_m,
                        1e3 * p.linear_m,
                        "agrees" if p.agrees else "differs",
                    )
                    for p in points
                ),
                caption="The onset searches: the road amplitude at which a tyre first leaves "
                "the road, simulated (bisection interval: from = the largest amplitude ridden "
                "without lift-off, to = the smallest with) and linear. The linear model "
                "agrees where A_crit lies within one bisection step of the interval, "
                "from / (to / from) <= A_crit <= to x (to / from); an abrupt start's "
                "transient can lift a tyre below A_crit where a ramped start does not.",
            )
        )
        for vehicle in config.vehicles:
            name = vehicle.name
            mine = [p for p in points if p.vehicle == name]
            freqs = np.linspace(0.3, 5.0, 189)
            lo, hi = min(config.speeds_m_s), max(config.speeds_m_s)
            if hi - lo < 1.0:  # one speed (or close ones): a map of +-2 m/s around them
                lo, hi = max(0.5, lo - 2.0), hi + 2.0
            speeds = np.linspace(lo, hi, 60)
            amap = critical_amplitude_map(vehicle, freqs, speeds)
            written = save_figure(onset_map_figure(amap, mine), fig_dir / f"onset_map_{name}")
            blocks.append(
                FigureBlock.of(
                    f"Lift-off onset: the linear critical amplitude A_crit and the simulated "
                    f"onset ({name}).",
                    written,
                )
            )
    if not blocks:
        return None, verdict
    return Section("Tyre lift-off as nonlinear dynamics", tuple(blocks)), verdict
