"""Figures of the assumption ablation: each step's effect on Fig. 6 and Figs. 7-8.

Each function takes an :class:`~porpoise.postproc.analysis.AblationLadder` and a vehicle name
and returns a :class:`~porpoise.postproc.figures.DataFigure` (no tables: the ladder's own
CSV files hold the numbers).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..analysis import AblationLadder, step_label
from ._files import DataFigure

__all__ = ["ablation_amplitude_figure", "ablation_band_figure", "ablation_share_figure"]

_STYLES = ("k-", "C0o-", "C1s--", "C2^-", "C3d--", "C4v-")
_DPI = 110


def ablation_amplitude_figure(ladder: AblationLadder, vehicle: str) -> DataFigure:
    """Fig. 6 per step: pitch amplitude against input frequency, one panel per speed."""
    h = ladder.harmonic
    sel_v = np.array(h.vehicle) == vehicle
    speeds = np.unique(h.speed_m_s[sel_v])
    fig = Figure(figsize=(4.2 * speeds.size, 3.6))
    axes = fig.subplots(1, speeds.size, squeeze=False, sharey=True)
    for ax, speed in zip(axes[0], speeds, strict=True):
        sel = sel_v & (h.speed_m_s == speed)
        order = np.argsort(h.freq_hz[sel])
        f = h.freq_hz[sel][order]
        for j, step in enumerate(ladder.steps):
            ax.plot(
                f,
                1e3 * h.amplitude_rad[sel][order, j],
                _STYLES[j % len(_STYLES)],
                ms=3,
                lw=1,
                label=step,
            )
        ax.set_title(f"{speed:g} m/s", fontsize=9)
        ax.set_xlabel("input frequency [Hz]")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("pitch amplitude [mrad]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"{vehicle}: ablation ladder on harmonic roads (Fig. 6 per step)", fontsize=10)
    fig.tight_layout()
    return DataFigure(fig, dpi=_DPI)


def ablation_share_figure(ladder: AblationLadder, vehicle: str, top: int = 12) -> DataFigure:
    """Stacked contributions of each step for the cases with the largest difference."""
    h = ladder.harmonic
    sel = np.flatnonzero(np.array(h.vehicle) == vehicle)
    total = h.amplitude_rad[sel, -1] - h.amplitude_rad[sel, 0]
    pick = sel[np.argsort(-np.abs(total))[:top]]
    contrib = 1e3 * h.contribution_rad[pick]
    fig = Figure(figsize=(9, 4.2))
    ax = fig.add_subplot()
    x = np.arange(pick.size)
    pos = np.zeros(pick.size)
    neg = np.zeros(pick.size)
    for j, step in enumerate(ladder.steps[1:]):
        c = contrib[:, j]
        base = np.where(c >= 0, pos, neg)
        ax.bar(x, c, bottom=base, label=step_label(step), color=f"C{j}")
        pos += np.where(c >= 0, c, 0.0)
        neg += np.where(c < 0, c, 0.0)
    ax.plot(
        x,
        1e3 * (h.amplitude_rad[pick, -1] - h.amplitude_rad[pick, 0]),
        "k_",
        ms=14,
        mew=2,
        label="total difference",
    )
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xticks(x, [f"{h.speed_m_s[i]:g} m/s\n{h.freq_hz[i]:.2f} Hz" for i in pick], fontsize=7)
    ax.set_ylabel("contribution to sim - linear pitch amplitude [mrad]")
    ax.set_title(
        f"{vehicle}: what each relaxed assumption changes (largest differences)", fontsize=10
    )
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return DataFigure(fig, dpi=_DPI)


def ablation_band_figure(ladder: AblationLadder, vehicle: str) -> DataFigure:
    """Figs. 7-8 per step: third-octave RMS of pitch angle and acceleration, per speed."""
    cases = sorted(
        (r for r in ladder.random if r.vehicle == vehicle), key=lambda r: (r.speed_m_s, r.seed)
    )
    fig = Figure(figsize=(4.2 * len(cases), 6))
    axes = fig.subplots(2, len(cases), squeeze=False, sharex=True)
    for k, r in enumerate(cases):
        x = np.arange(len(r.band_labels))
        for j, step in enumerate(r.steps):
            style = _STYLES[j % len(_STYLES)]
            axes[0, k].plot(x, 1e3 * r.pitch_rms_rad[j], style, ms=3, lw=1, label=step_label(step))
            axes[1, k].plot(x, r.acc_rms_rad_s2[j], style, ms=3, lw=1, label=step_label(step))
        axes[0, k].set_title(f"{r.speed_m_s:g} m/s, {r.road_label}", fontsize=9)
        axes[1, k].set_xticks(x[::3], [r.band_labels[i] for i in x[::3]], fontsize=7)
        axes[1, k].set_xlabel("third-octave band [Hz]")
        for ax in axes[:, k]:
            ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("band RMS pitch [mrad]")
    axes[1, 0].set_ylabel("band RMS pitch acc. [rad/s²]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"{vehicle}: ablation ladder on the random road (Figs. 7-8 per step)", fontsize=10)
    fig.tight_layout()
    return DataFigure(fig, dpi=_DPI)
