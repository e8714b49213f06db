"""Figures of a campaign's cross-validation: simulation and linear model together (Figs. 2-3, 6-8).

Each function takes a :class:`~porpoise.postproc.analysis.CampaignAnalysis` and a vehicle
name and returns a :class:`~porpoise.postproc.figures.DataFigure`: the figure and the table
of what it draws.
"""

from __future__ import annotations

import numpy as np
from matplotlib import colormaps
from matplotlib.figure import Figure

from porpoise.models import transmittance

from ..analysis import CampaignAnalysis, linear_force_ratio
from ._files import DataFigure, Table, panel_grid

__all__ = [
    "sim_amplitude_figure",
    "amplitude_ratio_map_figure",
    "band_rms_figure",
    "liftoff_map_figure",
    "pitch_psd_figure",
]

_DPI = 110


def sim_amplitude_figure(an: CampaignAnalysis, vehicle: str) -> DataFigure:
    """Fig. 6: steady pitch amplitude vs input frequency, one panel per speed, |T| A overlaid."""
    h = an.harmonic
    v = an.vehicles[vehicle]
    sel_v = np.array(h.vehicle) == vehicle
    speeds = np.unique(h.speed_m_s[sel_v])
    fig, axes = panel_grid(speeds.size, (3.4, 2.6), sharex=True, sharey=True)
    rows = []
    amp = float(h.amplitude_m[sel_v][0])
    for ax, speed in zip(axes.flat, speeds, strict=False):
        sel = sel_v & (h.speed_m_s == speed)
        order = np.argsort(h.freq_hz[sel])
        f = h.freq_hz[sel][order]
        sim = h.sim_amplitude_rad[sel][order]
        lifted = h.lifted[sel][order]
        fine = np.linspace(f.min(), f.max(), 600)
        ax.plot(
            fine,
            1e3 * np.abs(transmittance(v, fine, speed)) * amp,
            "k-",
            lw=1,
            label="linear |T| A",
        )
        ax.plot(
            f[~lifted], 1e3 * sim[~lifted], "o", ms=3, color="tab:blue", label="MuJoCo, on the road"
        )
        ax.plot(
            f[lifted],
            1e3 * sim[lifted],
            "x",
            ms=4,
            color="tab:red",
            label="MuJoCo, tyre lifted off",
        )
        ax.set_title(f"{speed:g} m/s", fontsize=9)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
        rows += [
            (float(speed), float(fi), float(si), float(li), bool(lf))
            for fi, si, li, lf in zip(f, sim, h.lin_amplitude_rad[sel][order], lifted, strict=True)
        ]
    axes[0, 0].legend(fontsize=6)
    fig.supxlabel("input frequency [Hz]")
    fig.supylabel("pitch amplitude [mrad]")
    fig.suptitle(
        f"{vehicle}: steady pitch amplitude on harmonic roads of {1e3 * amp:g} mm", fontsize=10
    )
    header = ("speed_m_s", "freq_hz", "sim_amplitude_rad", "lin_amplitude_rad", "lifted")
    fig.tight_layout()
    return DataFigure(fig, (Table(header, tuple(rows)),), dpi=_DPI)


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


def amplitude_ratio_map_figure(an: CampaignAnalysis, vehicle: str) -> DataFigure:
    """Fig. 2 counterpart: simulated amplitude / A map beside |T|, and their ratio."""
    h = an.harmonic
    v = an.vehicles[vehicle]
    sel = np.array(h.vehicle) == vehicle
    speeds, freqs, sim = _grid(h, sel, h.sim_amplitude_rad / h.amplitude_m)
    lin = np.abs(transmittance(v, freqs[:, None], speeds[None, :]))
    fig = Figure(figsize=(14, 4.5))
    axes = fig.subplots(1, 3, sharey=True)
    vmax = np.nanmax(lin)
    for ax, data, title in (
        (axes[0], lin, "linear |T| [rad/m]"),
        (axes[1], sim, "MuJoCo amplitude / A [rad/m]"),
    ):
        m = ax.pcolormesh(speeds, freqs, data, shading="nearest", vmin=0, vmax=vmax)
        fig.colorbar(m, ax=ax)
        ax.set_title(title)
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
    """Share of time a tyre is off the ground vs speed and frequency, with the linear onset."""
    h = an.harmonic
    v = an.vehicles[vehicle]
    sel = np.array(h.vehicle) == vehicle
    share = np.max(h.share_off_ground, axis=1)
    speeds, freqs, grid = _grid(h, sel, share)
    amp = float(h.amplitude_m[sel][0])
    fs = np.linspace(freqs.min(), freqs.max(), 300)
    vs = np.linspace(speeds.min(), speeds.max(), 200)
    ratio = np.max(linear_force_ratio(v, fs[:, None], vs[None, :], amp), axis=-1)
    fig = Figure(figsize=(8, 5))
    ax = fig.add_subplot()
    m = ax.pcolormesh(
        speeds,
        freqs,
        100 * grid,
        shading="nearest",
        cmap="magma_r",
        vmin=0,
        vmax=max(1.0, 100 * np.nanmax(grid)),
    )
    fig.colorbar(m, ax=ax, label="time off the ground, worse tyre [%]")
    cs = ax.contour(vs, fs, ratio, levels=[1.0], colors="cyan", linewidths=2)
    ax.clabel(cs, fmt={1.0: "linear onset"}, fontsize=8)
    ax.set_xlabel("speed [m/s]")
    ax.set_ylabel("input frequency [Hz]")
    ax.set_title(
        f"{vehicle}: tyre lift-off, road amplitude {1e3 * amp:g} mm\n"
        "colour: MuJoCo; line: linear model's dynamic tyre force = static load"
    )
    # Per cell, as drawn: the worse tyre's linear force ratio at the case's own (f, V).
    lin = np.array([[np.max(linear_force_ratio(v, f, s, amp)) for s in speeds] for f in freqs])
    header = ("speed_m_s", "freq_hz", "sim_share_off_ground", "lin_force_ratio")
    fig.tight_layout()
    return DataFigure(fig, (_grid_table(header, speeds, freqs, grid, lin),), dpi=_DPI)


def band_rms_figure(an: CampaignAnalysis, vehicle: str, quantity: str) -> DataFigure:
    """Figs. 7 (``quantity="pitch"``) and 8 (``"acc"``): third-octave RMS per speed."""
    cases = sorted((c for c in an.random if c.vehicle == vehicle), key=lambda c: c.speed_m_s)
    fig, axes = panel_grid(len(cases), (3.6, 2.9), sharex=True)
    unit, scale, label = (
        ("mrad", 1e3, "pitch angle")
        if quantity == "pitch"
        else ("rad/s²", 1.0, "pitch acceleration")
    )
    rows = []
    for ax, c in zip(axes.flat, cases, strict=False):
        if quantity == "pitch":
            sim, lin, lo, hi = (
                c.sim_pitch_rms_rad,
                c.lin_pitch_rms_rad,
                c.pitch_ci_lo,
                c.pitch_ci_hi,
            )
        else:
            sim, lin, lo, hi = (
                c.sim_acc_rms_rad_s2,
                c.lin_acc_rms_rad_s2,
                c.acc_ci_lo,
                c.acc_ci_hi,
            )
        x = np.arange(len(c.bands))
        ax.bar(x, scale * sim, color="tab:blue", alpha=0.6, label="MuJoCo")
        ax.errorbar(
            x,
            scale * sim,
            yerr=[scale * (sim - lo), scale * (hi - sim)],
            fmt="none",
            ecolor="k",
            lw=0.8,
            capsize=1.5,
        )
        ax.plot(x, scale * lin, "r.-", lw=1, label="linear")
        ax.set_title(f"{c.speed_m_s:g} m/s" + ("  (lift-off)" if c.lifted else ""), fontsize=9)
        ax.set_xticks(x[::3], [c.bands.labels[i] for i in x[::3]], fontsize=7)
        ax.tick_params(axis="y", labelsize=7)
        rows += [
            (
                c.speed_m_s,
                c.bands.labels[i],
                float(sim[i]),
                float(lo[i]),
                float(hi[i]),
                float(lin[i]),
            )
            for i in x
        ]
    axes[0, 0].legend(fontsize=7)
    fig.supxlabel("third-octave band centre [Hz]")
    fig.supylabel(f"band RMS {label} [{unit}]")
    fig.suptitle(
        f"{vehicle}: third-octave RMS of {label} on the random road "
        f"({100 * an.confidence:g} % intervals)",
        fontsize=10,
    )
    header = ("speed_m_s", "band_hz", "sim_rms", "ci_lo", "ci_hi", "lin_rms")
    fig.tight_layout()
    return DataFigure(fig, (Table(header, tuple(rows)),), dpi=_DPI)


def pitch_psd_figure(an: CampaignAnalysis, vehicle: str) -> DataFigure:
    """Fig. 3 counterpart: Welch PSD of pitch on the random road against |T|^2 G(f)."""
    cases = sorted((c for c in an.random if c.vehicle == vehicle), key=lambda c: c.speed_m_s)
    fig = Figure(figsize=(8, 5))
    ax = fig.add_subplot()
    colours = colormaps["plasma"](np.linspace(0, 0.9, len(cases)))
    rows = []
    for colour, c in zip(colours, cases, strict=True):
        ax.semilogy(
            c.psd_freq_hz, c.sim_pitch_psd, color=colour, lw=0.8, label=f"{c.speed_m_s:g} m/s"
        )
        ax.semilogy(c.psd_freq_hz, c.lin_pitch_psd, color=colour, lw=1.2, ls="--")
        rows += [
            (c.speed_m_s, float(f), float(s), float(ll))
            for f, s, ll in zip(c.psd_freq_hz, c.sim_pitch_psd, c.lin_pitch_psd, strict=True)
        ]
    ax.set_xlim(0, 8)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("pitch PSD [rad²/Hz]")
    ax.set_title(
        f"{vehicle}: pitch PSD on the random road (solid: MuJoCo Welch; dashed: linear)",
        fontsize=10,
    )
    ax.legend(ncol=3, fontsize=7)
    ax.grid(alpha=0.3, which="both")
    header = ("speed_m_s", "freq_hz", "sim_psd_rad2_hz", "lin_psd_rad2_hz")
    fig.tight_layout()
    return DataFigure(fig, (Table(header, tuple(rows)),), dpi=_DPI)
