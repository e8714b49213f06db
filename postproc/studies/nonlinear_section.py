"""The report's lift-off section: coexisting branches and jumps, non-periodic responses,
time histories of selected rides, and the onset searches of the campaign.

:func:`nonlinear_section` reads what it needs beyond the analysis (time histories, the onset
searches' rides) from the store and returns the section text, writing its figures.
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
    onset_agreement,
)
from ..figures import onset_map_figure, save_figure, time_history_figure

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
    store: ResultsStore, config: CampaignConfig, an: CampaignAnalysis, fig_dir: Path, figures: dict
) -> tuple[str, str] | None:
    """(title, text) of the lift-off section; its figures go into ``figures`` (None if the
    campaign has neither harmonic lift-off nor onset searches)."""
    lines = []
    h = an.harmonic
    if h is not None and len(h):
        coex, periodic = h.coexisting, h.periodic
        lines.append(
            f"{int(coex.sum())} of {len(h)} harmonic rides sit on one of several coexisting "
            f"steady states (another start or the sweep from the other side settled "
            f"elsewhere: pitch amplitude differing by > {100 * BRANCH_PITCH_RTOL:g} %, bounce "
            f"by > {100 * BRANCH_BOUNCE_RTOL:g} %, a tyre's time off the road by > "
            f"{100 * BRANCH_SHARE_ATOL:g} points, or a tyre lifting in one and not the other)."
        )
        lines.append(
            f"{int((~periodic).sum())} are not periodic at the input frequency (samples once "
            f"per period spread over more than {100 * PERIODIC_SPREAD:g} % of the amplitude): "
            "their first-harmonic fit describes a modulated or sub-harmonic motion."
        )
        under = h.lifted & (h.sim_half_range_rad > 1.1 * h.sim_amplitude_rad)
        lines.append(
            f"Under lift-off the first harmonic understates the motion: half the pitch range "
            f"is more than 10 % above the fitted amplitude in {int(under.sum())} of "
            f"{int(h.lifted.sum())} lifted rides."
        )
        for c in h.coexistence():
            if not c.intervals_hz:
                continue
            spans = ", ".join(f"{lo:.2f}-{hi:.2f} Hz" for lo, hi in c.intervals_hz)
            up = ", ".join(f"{a:.2f}-{b:.2f}" for a, b in c.up_jumps_hz) or "-"
            down = ", ".join(f"{a:.2f}-{b:.2f}" for a, b in c.down_jumps_hz) or "-"
            lines.append(
                f"{c.vehicle} at {c.speed_m_s:g} m/s: branches coexist at {spans}; the up sweep "
                f"leaves its branch between {up} Hz, the down sweep between {down} Hz."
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
            png = save_figure(
                time_history_figure(rides, "Time histories of selected harmonic rides"),
                fig_dir / "time_histories",
            )[0]
            figures["Time histories: the worst lifted ride and a coexisting pair"] = png
    points = onset_points(store, config) if config.onset is not None else []
    if points:
        agree, found = onset_agreement(points)
        lines.append(
            f"Onset of lift-off: {len(points)} bisection searches; where an onset was found "
            f"({found}), the linear critical amplitude lies within one bisection step of the "
            f"simulated one in {agree}."
        )
        for p in points:
            verdict = "agrees" if p.agrees else "differs"
            lines.append(
                f"  {p.vehicle} {p.speed_m_s:g} m/s {p.freq_hz:.2f} Hz {p.start:6s} "
                f"{p.status:11s} simulated [{1e3 * p.lo_m:.2f}, {1e3 * p.hi_m:.2f}] mm, "
                f"linear {1e3 * p.linear_m:.2f} mm: {verdict}"
            )
        for vehicle in config.vehicles:
            name = vehicle.name
            mine = [p for p in points if p.vehicle == name]
            freqs = np.linspace(0.3, 5.0, 189)
            speeds = np.linspace(min(config.speeds_m_s), max(config.speeds_m_s), 60)
            amap = critical_amplitude_map(vehicle, freqs, speeds)
            png = save_figure(onset_map_figure(amap, mine), fig_dir / f"onset_map_{name}")[0]
            figures[f"Lift-off onset: linear A_crit and the simulated onset ({name})"] = png
    if not lines:
        return None
    return ("Tyre lift-off as nonlinear dynamics", "\n".join(lines))
