"""Figures of the sensitivity study.

The functions consume :class:`~porpoise.postproc.analysis.Elasticities` and
:class:`~porpoise.postproc.analysis.Ranking` (they compute nothing) and return a
:class:`~porpoise.postproc.figures.DataFigure`.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..analysis import Elasticities, Ranking
from ._files import DataFigure, Table

__all__ = ["elasticities_figure", "ranking_figure", "ranking_table"]

_DPI = 120


def elasticities_figure(e: Elasticities) -> DataFigure:
    """Elasticity of the peak pitch PSD and of the broadband pitch RMS against speed, one
    line per parameter; table columns ``speed_m_s, peak_psd_<p>..., broadband_rms_<p>...``."""
    fig = Figure(figsize=(11.0, 4.8))
    fig.subplots_adjust(left=0.07, right=0.87, bottom=0.11, top=0.87, wspace=0.22)
    axes = fig.subplots(1, 2, sharex=True)
    titles = ("peak pitch PSD  max_f G_phi(f)", "broadband pitch RMS (third-octave bands)")
    for ax, values, title in zip(axes, (e.peak_psd, e.broadband_rms), titles, strict=True):
        for i, p in enumerate(e.parameters):
            style = "--" if p.value in ("a", "b", "s") else ":" if p.symbol != p.value else "-"
            ax.plot(e.speed_m_s, values[i], style, lw=1.2, label=p.symbol)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set(xlabel="speed V [m/s]", ylabel="elasticity d ln Q / d ln p [1]", title=title)
        ax.grid(alpha=0.3)
    axes[1].legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.suptitle(
        f"{e.vehicle_name}: elasticities of the pitch ride (linear model; s per s_ref = "
        f"{e.coupling_scale_1_m_s2:.3g} 1/(m s^2))"
    )
    names = [p.value for p in e.parameters]
    header = (
        ["speed_m_s"]
        + [f"peak_psd_elasticity_{n}" for n in names]
        + [f"broadband_rms_elasticity_{n}" for n in names]
    )
    table = Table.from_columns(header, [e.speed_m_s, *e.peak_psd, *e.broadband_rms])
    return DataFigure(fig, (table,), dpi=_DPI)


def ranking_table(r: Ranking) -> Table:
    """The ranking: rank, parameter, mean |E| of peak PSD and RMS, RMS rank."""
    header = (
        "rank",
        "parameter",
        "mean_abs_elasticity_peak_psd",
        "mean_abs_elasticity_rms",
        "rms_rank",
    )
    rows = tuple(
        (
            i + 1,
            p.value,
            float(r.mean_abs_peak_psd[i]),
            float(r.mean_abs_broadband_rms[i]),
            int(r.rms_rank[i]),
        )
        for i, p in enumerate(r.parameters)
    )
    return Table(header, rows, float_format=".6g")


def ranking_figure(r: Ranking) -> DataFigure:
    """Bar chart of mean |elasticity| over speed per parameter (peak PSD and RMS)."""
    fig = Figure(figsize=(7.5, 4.5))
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.12, top=0.9)
    ax = fig.add_subplot()
    x = np.arange(len(r.parameters))
    ax.bar(x - 0.2, r.mean_abs_peak_psd, 0.4, label="peak pitch PSD")
    ax.bar(x + 0.2, r.mean_abs_broadband_rms, 0.4, label="broadband pitch RMS")
    ax.set_xticks(x, [p.symbol for p in r.parameters])
    lo, hi = r.speed_range_m_s
    ax.set(
        xlabel="parameter (ranked by peak PSD; cg: CG at fixed wheelbase, L: wheelbase, "
        "a|f: a at fixed pitch frequency)",
        ylabel="mean |d ln Q / d ln p| [1]",
        title=f"{r.vehicle_name}: ranking, mean over {lo:g}-{hi:g} m/s",
    )
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    return DataFigure(fig, (ranking_table(r),), dpi=_DPI)
