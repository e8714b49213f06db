"""Figures of a campaign's cross-validation: simulation and linear model together (Figs. 6-8
and porpoise's own maps beside Figs. 2-3).

Each function takes a :class:`~porpoise.postproc.analysis.CampaignAnalysis` and a vehicle
name and returns a :class:`~porpoise.postproc.figures.DataFigure`: the figure and the table
of what it draws.
"""

from __future__ import annotations

import numpy as np
from matplotlib import colormaps
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import BoundaryNorm, ListedColormap, LogNorm
from matplotlib.figure import Figure

from porpoise.models import dynamic_force_ratio, transmittance

from ..analysis import CampaignAnalysis, wheelbase_zeros_are_exact
from ._files import DataFigure, Table, panel_grid, wheelbase_lines

__all__ = [
    "sim_amplitude_figure",
    "time_history_figure",
    "amplitude_ratio_map_figure",
    "band_speed_figure",
    "liftoff_map_figure",
    "onset_map_figure",
    "pitch_psd_map_figure",
]

_DPI = 110


#: Marker of each way a harmonic ride was started, in legend order.
_BRANCH_MARKERS = {
    ("single", "abrupt"): ("o", "single ride, abrupt start"),
    ("single", "ramp"): ("s", "single ride, ramped start"),
    ("up", "abrupt"): ("^", "sweep up"),
    ("up", "ramp"): ("^", "sweep up"),
    ("down", "abrupt"): ("v", "sweep down"),
    ("down", "ramp"): ("v", "sweep down"),
}


def _branch_keys(h, sel) -> list[tuple[str, str]]:
    present = {(h.branch[i], h.start[i]) for i in np.flatnonzero(sel)}
    return [k for k in _BRANCH_MARKERS if k in present]


def _shade_coexistence(ax, intervals_hz, grid_step_hz: float, **kw) -> None:
    """Shade each coexistence interval, half a grid step beyond its end points."""
    for lo, hi in intervals_hz:
        ax.axvspan(lo - 0.5 * grid_step_hz, hi + 0.5 * grid_step_hz, **kw)


def sim_amplitude_figure(an: CampaignAnalysis, vehicle: str) -> DataFigure:
    """Fig. 6: steady pitch amplitude vs input frequency, one panel per speed, |T| A overlaid.

    Every branch is drawn with its own marker (single rides by start, sweeps up and down),
    filled while both tyres stay on the road and red where a tyre lifted off; the frequency
    intervals where branches coexist are shaded.
    """
    h = an.harmonic
    v = an.vehicles[vehicle]
    sel_v = np.array(h.vehicle) == vehicle
    speeds = np.unique(h.speed_m_s[sel_v])
    fig, axes = panel_grid(speeds.size, (3.4, 2.6), sharex=True, sharey=True)
    rows = []
    amp = float(h.amplitude_m[sel_v][0])
    coexisting = h.coexisting
    coex = {(c.vehicle, c.speed_m_s): c for c in h.coexistence()}
    keys = _branch_keys(h, sel_v)
    for ax, speed in zip(axes.flat, speeds, strict=False):
        sel = sel_v & (h.speed_m_s == speed)
        f_all = np.unique(h.freq_hz[sel])
        step = float(np.min(np.diff(f_all))) if f_all.size > 1 else 0.1
        c = coex.get((vehicle, float(speed)))
        if c is not None:
            _shade_coexistence(ax, c.intervals_hz, step, color="0.85", lw=0)
        fine = np.linspace(f_all.min(), f_all.max(), 600)
        ax.plot(fine, 1e3 * np.abs(transmittance(v, fine, speed)) * amp, "k-", lw=1)
        for branch, start in keys:
            marker, _ = _BRANCH_MARKERS[(branch, start)]
            b = sel & (np.array(h.branch) == branch) & (np.array(h.start) == start)
            order = np.argsort(h.freq_hz[b])
            f, sim, lifted = h.freq_hz[b][order], h.sim_amplitude_rad[b][order], h.lifted[b][order]
            ax.plot(f[~lifted], 1e3 * sim[~lifted], marker, ms=3, color="tab:blue", mfc="none")
            ax.plot(f[lifted], 1e3 * sim[lifted], marker, ms=3.5, color="tab:red", mfc="none")
        ax.set_title(f"{speed:g} m/s", fontsize=9)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
        for i in np.flatnonzero(sel)[np.argsort(h.freq_hz[sel], kind="stable")]:
            rows.append(
                (
                    float(speed),
                    float(h.freq_hz[i]),
                    h.branch[i],
                    h.start[i],
                    float(h.sim_amplitude_rad[i]),
                    float(h.sim_half_range_rad[i]),
                    float(h.lin_amplitude_rad[i]),
                    bool(h.lifted[i]),
                    bool(coexisting[i]),
                )
            )
    handles = [
        axes[0, 0].plot([], [], "k-", lw=1, label="linear |T| A")[0],
        axes[0, 0].plot([], [], "o", color="tab:blue", mfc="none", ms=3, label="on the road")[0],
        axes[0, 0].plot([], [], "o", color="tab:red", mfc="none", ms=3, label="tyre lifted off")[0],
    ]
    labels = dict.fromkeys(_BRANCH_MARKERS[k][1] for k in keys)
    for k in keys:
        marker, label = _BRANCH_MARKERS[k]
        if label in labels and labels[label] is None:
            handles.append(axes[0, 0].plot([], [], marker, color="0.3", mfc="none", label=label)[0])
            labels[label] = True
    handles.append(axes[0, 0].fill_between([], [], color="0.85", label="branches coexist"))
    axes[0, 0].legend(handles=handles, fontsize=6)
    fig.supxlabel("input frequency [Hz]")
    fig.supylabel("pitch amplitude (first harmonic) [mrad]")
    fig.suptitle(
        f"{vehicle}: steady pitch amplitude on harmonic roads of {1e3 * amp:g} mm", fontsize=10
    )
    header = (
        "speed_m_s",
        "freq_hz",
        "branch",
        "start",
        "sim_amplitude_rad",
        "sim_half_peak_to_peak_rad",
        "lin_amplitude_rad",
        "lifted",
        "coexisting",
    )
    fig.tight_layout()
    return DataFigure(fig, (Table(header, tuple(rows)),), dpi=_DPI)


def time_history_figure(rides, title: str) -> DataFigure:
    """Time histories of selected rides: pitch, bounce, both tyre forces and contact.

    Parameters
    ----------
    rides : sequence of (label, t_s, pitch_rad, bounce_m, tyre_force_n, static_n)
        ``t_s``, ``pitch_rad``, ``bounce_m`` (n,), ``tyre_force_n`` (n, 2) of each ride (the
        last few input periods), ``static_n`` (2,) the static tyre loads [N].
    title : str
    """
    fig = Figure(figsize=(10, 2.2 + 2.0 * len(rides)))
    axes = fig.subplots(len(rides), 3, squeeze=False, sharex="row")
    tables = []
    for row, (label, t, pitch, bounce, force, static) in zip(axes, rides, strict=True):
        row[0].plot(t, 1e3 * pitch, "k-", lw=0.8)
        row[0].set_ylabel("pitch [mrad]", fontsize=8)
        row[1].plot(t, 1e3 * bounce, "k-", lw=0.8)
        row[1].set_ylabel("bounce [mm]", fontsize=8)
        for j, (name, colour) in enumerate((("front", "tab:blue"), ("rear", "tab:orange"))):
            row[2].plot(t, force[:, j] / static[j], color=colour, lw=0.8, label=name)
            off = force[:, j] <= 0.0
            row[2].fill_between(t, 0, -0.1 - 0.1 * j, where=off, color=colour, step="mid")
        row[2].axhline(0.0, color="0.5", lw=0.5)
        row[2].set_ylabel("tyre force / static [-]", fontsize=8)
        row[2].legend(fontsize=6, loc="upper right")
        row[0].set_title(label, fontsize=8, loc="left")
        for ax in row:
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
        suffix = f"_{len(tables)}"
        tables.append(
            Table.from_columns(
                ("t_s", "pitch_rad", "bounce_m", "tyre_force_front_n", "tyre_force_rear_n"),
                (t, pitch, bounce, force[:, 0], force[:, 1]),
                suffix=suffix,
            )
        )
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(title + " (bars below 0: tyre off the road)", fontsize=10)
    fig.tight_layout()
    return DataFigure(fig, tuple(tables), dpi=_DPI)


def _grid(h, sel, values):
    """(speeds, frequencies, values on the frequency x speed grid) of the selected cases."""
    speeds = np.unique(h.speed_m_s[sel])
    freqs = np.unique(np.round(h.freq_hz[sel], 9))
    grid = np.full((freqs.size, speeds.size), np.nan)
    for s, f, x in zip(h.speed_m_s[sel], np.round(h.freq_hz[sel], 9), values[sel], strict=True):
        grid[np.searchsorted(freqs, f), np.searchsorted(speeds, s)] = x
    return speeds, freqs, grid


def _grid_table(header, speeds, freqs, *grids) -> Table:
    """One row per (frequency, speed) cell: speed, frequency, then each grid's value."""
    rows = tuple(
        (float(s), float(f), *(float(g[i, j]) for g in grids))
        for i, f in enumerate(freqs)
        for j, s in enumerate(speeds)
    )
    return Table(tuple(header), rows)


def _branch_mask(h, branch: str, start: str) -> np.ndarray:
    return (np.array(h.branch) == branch) & (np.array(h.start) == start)


def amplitude_ratio_map_figure(an: CampaignAnalysis, vehicle: str) -> DataFigure:
    """MuJoCo's amplitude map beside Fig. 2: simulated amplitude / A beside |T| (one colour
    scale), and their ratio.

    Drawn for one branch, the first present of: single rides (abrupt, then ramped), sweep
    up, sweep down (the lift-off map shows every branch).
    """
    h = an.harmonic
    v = an.vehicles[vehicle]
    branch, start = _branch_keys(h, np.array(h.vehicle) == vehicle)[0]
    sel = (np.array(h.vehicle) == vehicle) & _branch_mask(h, branch, start)
    speeds, freqs, sim = _grid(h, sel, h.sim_amplitude_rad / h.amplitude_m)
    lin = np.abs(transmittance(v, freqs[:, None], speeds[None, :]))
    fig = Figure(figsize=(14, 4.5))
    axes = fig.subplots(1, 3, sharey=True)
    vmax = np.nanmax(lin)
    for ax, data, title in (
        (axes[0], lin, "linear |T| [rad/m]"),
        (axes[1], sim, f"MuJoCo amplitude / A [rad/m] ({_BRANCH_MARKERS[(branch, start)][1]})"),
    ):
        m = ax.pcolormesh(speeds, freqs, data, shading="nearest", vmin=0, vmax=vmax)
        fig.colorbar(m, ax=ax)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("speed [m/s]")
    m = axes[2].pcolormesh(
        speeds, freqs, sim / lin, shading="nearest", cmap="RdBu_r", vmin=0, vmax=2
    )
    fig.colorbar(m, ax=axes[2])
    axes[2].set_title("ratio MuJoCo / linear [-]")
    axes[2].set_xlabel("speed [m/s]")
    axes[0].set_ylabel("input frequency [Hz]")
    header = ("speed_m_s", "freq_hz", "sim_gain_rad_m", "lin_gain_rad_m")
    fig.tight_layout()
    return DataFigure(fig, (_grid_table(header, speeds, freqs, sim, lin),), dpi=_DPI)


def liftoff_map_figure(an: CampaignAnalysis, vehicle: str) -> DataFigure:
    """Share of time a tyre is off the ground vs speed and frequency, with the linear onset:
    one panel per branch (single rides by start, sweeps up and down), the cells where the
    branches coexist marked x."""
    h = an.harmonic
    v = an.vehicles[vehicle]
    sel_v = np.array(h.vehicle) == vehicle
    keys = _branch_keys(h, sel_v)
    share = np.max(h.share_off_ground, axis=1)
    coexisting = h.coexisting.astype(float)
    amp = float(h.amplitude_m[sel_v][0])
    fig = Figure(figsize=(max(7.5, 5.2 * len(keys) + 1.2), 5.3), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(keys), sharey=True, squeeze=False)[0])
    vmax = max(1.0, 100 * float(np.nanmax(share[sel_v])))
    tables = []
    for ax, (branch, start) in zip(axes, keys, strict=True):
        sel = sel_v & _branch_mask(h, branch, start)
        speeds, freqs, grid = _grid(h, sel, share)
        _, _, coex = _grid(h, sel, coexisting)
        m = ax.pcolormesh(
            speeds, freqs, 100 * grid, shading="nearest", cmap="magma_r", vmin=0, vmax=vmax
        )
        fi, vi = np.nonzero(np.nan_to_num(coex) > 0.5)
        ax.plot(speeds[vi], freqs[fi], "x", color="tab:cyan", ms=5, mew=1.2)
        # Per cell, as drawn: the worse tyre's linear force ratio at the case's own (f, V).
        lin = np.max(dynamic_force_ratio(v, freqs[:, None], speeds[None, :], amp), axis=-1)
        # The linear onset outlines the cells where it predicts lift-off, on the rides' own
        # grid: a contour of the continuous ratio between the rides' speeds would follow
        # every wheelbase lobe at low speed and loop through cells no ride sampled.
        predicted = (lin >= 1.0) & np.isfinite(grid)
        ax.add_collection(
            LineCollection(_outline(predicted, speeds, freqs), colors="cyan", linewidths=2)
        )
        ax.set(xlim=_edges(speeds)[[0, -1]], ylim=_edges(freqs)[[0, -1]])
        ax.set_xlabel("speed [m/s]")
        ax.set_title(_BRANCH_MARKERS[(branch, start)][1], fontsize=9)
        header = ("speed_m_s", "freq_hz", "sim_share_off_ground", "coexisting", "lin_force_ratio")
        suffix = "" if len(tables) == 0 else f"_{branch}_{start}"
        table = _grid_table(header, speeds, freqs, grid, coex, lin)
        tables.append(Table(table.header, table.rows, suffix=suffix))
    fig.colorbar(m, ax=list(axes), label="time off the ground, worse tyre [%]")
    axes[0].set_ylabel("input frequency [Hz]")
    axes[0].legend(
        handles=[
            axes[0].plot([], [], "-", color="cyan", lw=2, label="linear onset: lift-off inside")[0],
            axes[0].plot([], [], "x", color="tab:cyan", ms=5, mew=1.2, label="branches coexist")[0],
        ],
        fontsize=7,
        loc="upper right",
    )
    fig.suptitle(
        f"{vehicle}: tyre lift-off, road amplitude {1e3 * amp:g} mm\ncolour: MuJoCo; outline: "
        "cells where the linear model's dynamic tyre force reaches the static load",
        fontsize=9,
    )
    return DataFigure(fig, tuple(tables), dpi=_DPI)


def _random_cases(an: CampaignAnalysis, vehicle: str) -> list:
    return sorted(
        (c for c in an.random if c.vehicle == vehicle), key=lambda c: (c.speed_m_s, c.seed)
    )


def _share_label(share: float) -> str:
    """Time off the road as a tag: '0 %', '0.7 %', '22 %'."""
    p = 100.0 * share
    if p == 0.0:
        return "0 %"
    return "< 0.1 %" if p < 0.05 else f"{p:.1f} %" if p < 10 else f"{p:.0f} %"


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around ``centres`` (n,) as ``pcolormesh(shading="nearest")`` draws them."""
    c = np.asarray(centres, dtype=float)
    if c.size == 1:
        return np.array([c[0] - 0.5, c[0] + 0.5])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])


def _outline(inside: np.ndarray, speeds: np.ndarray, freqs: np.ndarray) -> list:
    """Segments of the boundary of the cells ``inside`` (n_f, n_v) on the nearest-cell grid:
    every edge between a cell inside and one outside (or the grid's border)."""
    ve, fe = _edges(speeds), _edges(freqs)
    pad = np.pad(inside, 1, constant_values=False)
    segments = []
    for i, j in zip(*np.nonzero(inside), strict=True):
        pi, pj = i + 1, j + 1
        if not pad[pi - 1, pj]:
            segments.append([(ve[j], fe[i]), (ve[j + 1], fe[i])])
        if not pad[pi + 1, pj]:
            segments.append([(ve[j], fe[i + 1]), (ve[j + 1], fe[i + 1])])
        if not pad[pi, pj - 1]:
            segments.append([(ve[j], fe[i]), (ve[j], fe[i + 1])])
        if not pad[pi, pj + 1]:
            segments.append([(ve[j + 1], fe[i]), (ve[j + 1], fe[i + 1])])
    return segments


def band_speed_figure(an: CampaignAnalysis, vehicle: str, quantity: str) -> DataFigure:
    """Figs. 7 (``quantity="pitch"``) and 8 (``"acc"``): third-octave RMS against speed.

    One curve per band on a log scale (so the small bands above 4 Hz stay visible), coloured
    by band centre: MuJoCo's band RMS with its confidence interval as markers and bars, the
    linear model's as a line. Below, the share of time each tyre is off the road at each
    speed, written out (0.7 % is not 22 %).
    """
    cases = _random_cases(an, vehicle)
    if quantity == "pitch":
        unit, scale, label, col = "mrad", 1e3, "pitch angle", "rad"
    else:
        unit, scale, label, col = "rad/s²", 1.0, "pitch acceleration", "rad_s2"
    bands = cases[0].bands
    n_b = len(bands)
    fig = Figure(figsize=(10.0, 7.2))
    grid = fig.add_gridspec(2, 2, height_ratios=(4.2, 1.0), width_ratios=(1.0, 0.025))
    ax = fig.add_subplot(grid[0, 0])
    ax_off = fig.add_subplot(grid[1, 0], sharex=ax)
    cax = fig.add_subplot(grid[0, 1])
    cmap = colormaps["viridis"]
    colours = cmap(np.linspace(0.0, 0.92, n_b))
    speeds = np.array([c.speed_m_s for c in cases])
    unique = np.unique(speeds)
    step = float(np.min(np.diff(unique))) if unique.size > 1 else 1.0
    rows = []
    for k in range(n_b):
        # A small offset per band keeps neighbouring bands' interval bars apart.
        dx = (k - (n_b - 1) / 2) * 0.25 * step / n_b
        sim, lo, hi, lin = (
            np.array([getattr(c, name)[k] for c in cases])
            for name in (
                ("sim_pitch_rms_rad", "pitch_ci_lo", "pitch_ci_hi", "lin_pitch_rms_rad")
                if quantity == "pitch"
                else ("sim_acc_rms_rad_s2", "acc_ci_lo", "acc_ci_hi", "lin_acc_rms_rad_s2")
            )
        )
        lin_u = np.array([lin[speeds == v][0] for v in unique])
        ax.plot(unique, scale * lin_u, "-", color=colours[k], lw=1.1)
        ax.errorbar(
            speeds + dx,
            scale * sim,
            yerr=[scale * (sim - lo), scale * (hi - sim)],
            fmt="o",
            ms=3.2,
            mfc="none",
            color=colours[k],
            elinewidth=0.8,
            capsize=1.5,
        )
        rows += [
            (
                float(c.speed_m_s),
                int(c.seed),
                bands.labels[k],
                float(sim[j]),
                float(lo[j]),
                float(hi[j]),
                float(lin[j]),
                float(c.share_off_ground[0]),
                float(c.share_off_ground[1]),
            )
            for j, c in enumerate(cases)
        ]
    ax.set_yscale("log")
    ax.set_ylabel(f"band RMS of {label} [{unit}]")
    ax.grid(alpha=0.3, which="both")
    ax.tick_params(labelbottom=False)
    ax.plot([], [], "k-", lw=1.1, label="linear model")
    ax.errorbar([], [], yerr=[], fmt="o", ms=3.2, mfc="none", color="k", label="MuJoCo")
    ax.legend(fontsize=8, loc="lower right")
    norm = BoundaryNorm(np.arange(n_b + 1) - 0.5, n_b)
    bar = fig.colorbar(
        ScalarMappable(norm=norm, cmap=ListedColormap(colours)), cax=cax, ticks=np.arange(n_b)
    )
    bar.ax.set_yticklabels(bands.labels, fontsize=7)
    bar.set_label("third-octave band centre [Hz]")
    width = 0.35 * step
    for j, (name, colour) in enumerate((("front", "tab:blue"), ("rear", "tab:orange"))):
        share = np.array([100.0 * c.share_off_ground[j] for c in cases])
        ax_off.bar(speeds + (j - 0.5) * width, share, width, color=colour, label=name)
    worse = [float(np.max(c.share_off_ground)) for c in cases]
    top = max(1.0, 100.0 * max(worse))
    for v, w in zip(speeds, worse, strict=True):
        ax_off.text(
            v, 100.0 * w + 0.04 * top, _share_label(w), ha="center", va="bottom", fontsize=7
        )
    ax_off.set_ylim(0, 1.3 * top)
    ax_off.set_ylabel("off the road [%]", fontsize=8)
    ax_off.set_xlabel("speed [m/s]")
    ax_off.legend(fontsize=7, loc="upper left", ncol=2)
    ax_off.grid(alpha=0.3, axis="y")
    ax_off.set_xticks(unique)
    fig.suptitle(
        f"{vehicle}: third-octave RMS of {label} against speed on the random road "
        f"({100 * an.confidence:g} % intervals)",
        fontsize=10,
    )
    fig.subplots_adjust(left=0.08, right=0.9, top=0.94, bottom=0.08, hspace=0.08, wspace=0.04)
    header = (
        "speed_m_s",
        "seed",
        "band_hz",
        f"sim_rms_{col}",
        f"ci_lo_{col}",
        f"ci_hi_{col}",
        f"lin_rms_{col}",
        "share_off_ground_front",
        "share_off_ground_rear",
    )
    rows.sort(key=lambda r: (r[0], r[1]))
    return DataFigure(fig, (Table(header, tuple(rows)),), dpi=_DPI)


def pitch_psd_map_figure(an: CampaignAnalysis, vehicle: str) -> DataFigure:
    """Counterpart of Fig. 3 on the rides' road: pitch PSD over frequency and speed, the linear
    |T|^2 G(f) beside MuJoCo's Welch estimate, on one log colour scale.

    Rows are the campaign's speeds (rides of several seeds averaged); the labels on the right
    give the worse tyre's time off the road at each speed. (The ratio of the two, per
    third-octave band and with its statistics, is in the random-road tables.)
    """
    cases = _random_cases(an, vehicle)
    v = an.vehicles[vehicle]
    speeds = np.unique([c.speed_m_s for c in cases])
    freq = cases[0].psd_freq_hz
    keep = (freq >= 0.2) & (freq <= 10.0)
    f = freq[keep]

    def mean_of(name):
        return np.array(
            [
                np.mean([getattr(c, name)[keep] for c in cases if c.speed_m_s == s], axis=0)
                for s in speeds
            ]
        )

    sim, lin = mean_of("sim_pitch_psd"), mean_of("lin_pitch_psd")
    share = [
        max(float(np.max(c.share_off_ground)) for c in cases if c.speed_m_s == s) for s in speeds
    ]
    positive = np.concatenate([sim[sim > 0], lin[lin > 0]])
    vmax = float(positive.max())
    norm = LogNorm(vmin=vmax * 1e-5, vmax=vmax)
    fig = Figure(figsize=(12.0, 5.0))
    grid = fig.add_gridspec(1, 3, width_ratios=(1.0, 1.0, 0.035), wspace=0.16)
    axes = [fig.add_subplot(grid[0, 0])]
    axes.append(fig.add_subplot(grid[0, 1], sharey=axes[0]))
    exact = wheelbase_zeros_are_exact(v, f)
    for ax, data, title in (
        (axes[0], lin, "linear model |T|² G(f)"),
        (axes[1], sim, "MuJoCo, Welch estimate (right: time off the road)"),
    ):
        m = ax.pcolormesh(
            f, speeds, np.ma.masked_less_equal(data, 0.0), shading="nearest", norm=norm
        )
        wheelbase_lines(ax, v.wheelbase_m, exact, f[-1], speeds[0])
        ax.set(xlim=(f[0], f[-1]), ylim=(speeds[0] - 0.5, speeds[-1] + 0.5))
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("frequency f [Hz]")
    axes[1].tick_params(labelleft=False)
    right = axes[1].twinx()
    right.set_ylim(axes[1].get_ylim())
    right.set_yticks(speeds, [_share_label(x) for x in share], fontsize=7)
    fig.colorbar(m, cax=fig.add_subplot(grid[0, 2]), label="pitch PSD [rad²/Hz]")
    axes[0].legend(loc="upper right", fontsize=7, framealpha=0.8)
    axes[0].set_ylabel("speed V [m/s]")
    axes[0].set_yticks(speeds)
    fig.suptitle(
        f"{vehicle}: pitch PSD on the random road against frequency and speed", fontsize=10
    )
    fig.subplots_adjust(left=0.06, right=0.92, bottom=0.11, top=0.89)
    header = ("speed_m_s", "freq_hz", "sim_psd_rad2_hz", "lin_psd_rad2_hz")
    rows = tuple(
        (float(s), float(ff), float(sim[j, i]), float(lin[j, i]))
        for j, s in enumerate(speeds)
        for i, ff in enumerate(f)
    )
    return DataFigure(fig, (Table(header, rows),), dpi=_DPI)


def onset_map_figure(amap, points) -> DataFigure:
    """The linear critical amplitude A_crit(f, V) with contours at 5, 10, 15 and 20 mm, and
    the simulated onset of each bisection search beside the linear value.

    Parameters
    ----------
    amap : FrequencySpeedMap
        A_crit [m] (:func:`~porpoise.postproc.analysis.critical_amplitude_map`).
    points : sequence of OnsetPoint
        Of the same vehicle.
    """
    fig = Figure(figsize=(12, 4.8))
    ax_map, ax_pts = fig.subplots(1, 2)
    mm = 1e3 * amap.values
    m = ax_map.pcolormesh(
        amap.speed_m_s, amap.freq_hz, np.minimum(mm, 50.0), shading="nearest", cmap="viridis"
    )
    fig.colorbar(m, ax=ax_map, label="A_crit [mm] (clipped at 50)")
    cs = ax_map.contour(
        amap.speed_m_s, amap.freq_hz, mm, levels=[5, 10, 15, 20], colors="w", linewidths=1
    )
    ax_map.clabel(cs, fmt="%g mm", fontsize=7)
    for p in points:
        ax_map.plot(p.speed_m_s, p.freq_hz, "r+", ms=6)
    ax_map.set_xlabel("speed [m/s]")
    ax_map.set_ylabel("input frequency [Hz]")
    ax_map.set_title(f"{amap.vehicle_name}: linear critical amplitude (+: searched)", fontsize=9)
    rows = []
    for start, marker in (("abrupt", "o"), ("ramp", "s")):
        pts = [p for p in points if p.start == start and p.status == "found"]
        if pts:
            lin = np.array([1e3 * p.linear_m for p in pts])
            mid = np.array([1e3 * np.sqrt(p.lo_m * p.hi_m) for p in pts])
            err = np.array([[1e3 * p.lo_m for p in pts], [1e3 * p.hi_m for p in pts]])
            ax_pts.errorbar(
                lin,
                mid,
                yerr=[mid - err[0], err[1] - mid],
                fmt=marker,
                ms=4,
                mfc="none",
                capsize=2,
                label=f"{start} start",
            )
    rows = tuple(
        (p.speed_m_s, p.freq_hz, p.start, p.status, p.lo_m, p.hi_m, p.linear_m, p.agrees)
        for p in points
    )
    top = max([1e3 * p.linear_m for p in points] + [1.0])
    ax_pts.plot([0, top], [0, top], "k-", lw=0.8, label="simulated = linear")
    ax_pts.set_xlabel("linear A_crit [mm]")
    ax_pts.set_ylabel("simulated onset [mm] (bisection interval)")
    ax_pts.set_title("onset of lift-off: simulation against the linear model", fontsize=9)
    ax_pts.grid(alpha=0.3)
    ax_pts.legend(fontsize=7)
    fig.tight_layout()
    header = ("speed_m_s", "freq_hz", "start", "status", "lo_m", "hi_m", "linear_m", "agrees")
    grid = _grid_table(
        ("speed_m_s", "freq_hz", "a_crit_m"), amap.speed_m_s, amap.freq_hz, amap.values
    )
    return DataFigure(
        fig, (Table(header, rows), Table(grid.header, grid.rows, suffix="_map")), dpi=_DPI
    )
