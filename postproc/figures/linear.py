"""Figures of the linear study (Figs. 2-5 of the paper).

Every function consumes data objects of :mod:`porpoise.postproc.analysis` (the
:class:`~porpoise.postproc.analysis.FrequencySpeedMap` of the linear predictions; it computes
nothing of its own) and returns a :class:`~porpoise.postproc.figures.DataFigure` with the
numbers drawn as its tables.
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import LogNorm, Normalize
from matplotlib.figure import Figure

from ..analysis import FrequencySpeedMap
from ._files import DataFigure, Table, wheelbase_lines

__all__ = [
    "amplitude_curves_figure",
    "amplitude_map_figure",
    "comparison_figure",
    "psd_map_figure",
]

_DPI = 120


def _map_figure(
    m: FrequencySpeedMap,
    resonance_hz: float,
    title: str,
    *,
    log: bool,
    vmax: float | None,
    zeros_exact: bool,
) -> Figure:
    fig = Figure(figsize=(7.5, 5.0))
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.1, top=0.93)  # no layout engine: fast
    ax = fig.add_subplot()
    top = float(np.max(m.values)) if vmax is None else float(vmax)
    values = np.maximum(m.values, top * 1e-8) if log else m.values
    norm = LogNorm(vmin=top * 1e-5, vmax=top) if log else Normalize(vmin=0.0, vmax=top)
    mesh = ax.pcolormesh(
        m.freq_hz, m.speed_m_s, values.T, shading="auto", norm=norm, cmap="viridis"
    )
    fig.colorbar(mesh, ax=ax, label=f"{m.quantity} [{m.units}]")
    wheelbase_lines(ax, m.wheelbase_m, zeros_exact, m.freq_hz[-1], m.speed_m_s[0])
    ax.axvline(
        resonance_hz,
        color="r",
        ls=":",
        lw=1.0,
        alpha=0.6,
        label=f"pitch resonance {resonance_hz:.3f} Hz",
    )
    ax.set(
        xlim=(m.freq_hz[0], m.freq_hz[-1]),
        ylim=(m.speed_m_s[0], m.speed_m_s[-1]),
        xlabel="input frequency f [Hz]",
        ylabel="speed V [m/s]",
        title=title,
    )
    ax.legend(loc="upper left", fontsize=8, framealpha=0.8)
    return fig


def amplitude_map_figure(
    m: FrequencySpeedMap,
    resonance_hz: float,
    *,
    vmax: float | None = None,
    zeros_exact: bool = True,
) -> DataFigure:
    """|T| against frequency and speed (Fig. 2) with the wheelbase lines and the resonance.

    ``vmax``: top of the colour scale [rad/m] (default the map's maximum; give the same to
    every vehicle compared); ``zeros_exact``: the lines f = nV/(a+b) are zeros of |T|
    ("wheelbase zeros") or, for an asymmetric vehicle, only a filter
    (:func:`~porpoise.postproc.analysis.wheelbase_zeros_are_exact`).
    """
    fig = _map_figure(
        m,
        resonance_hz,
        f"{m.vehicle_name}: amplitude characteristic |T|",
        log=False,
        vmax=vmax,
        zeros_exact=zeros_exact,
    )
    header = ("freq_hz", "speed_m_s", "gain_rad_m")
    return DataFigure(fig, (Table.from_columns(header, m.long_form().T),), dpi=_DPI)


def psd_map_figure(
    m: FrequencySpeedMap,
    resonance_hz: float,
    road: str,
    *,
    vmax: float | None = None,
    zeros_exact: bool = True,
) -> DataFigure:
    """Pitch PSD against frequency and speed on the random road ``road`` (a description;
    Fig. 3), log colour scale over five decades below ``vmax`` [rad^2/Hz]; as
    :func:`amplitude_map_figure`."""
    fig = _map_figure(
        m,
        resonance_hz,
        f"{m.vehicle_name}: pitch PSD on {road}",
        log=True,
        vmax=vmax,
        zeros_exact=zeros_exact,
    )
    header = ("freq_hz", "speed_m_s", "pitch_psd_rad2_hz")
    return DataFigure(fig, (Table.from_columns(header, m.long_form().T),), dpi=_DPI)


def amplitude_curves_figure(
    m: FrequencySpeedMap, resonance_hz: float, *, zeros_exact: bool = True
) -> DataFigure:
    """|T| against frequency at the few speeds of ``m``, the wheelbase lines f = nV/(a+b)
    marked (zeros or filter, as :func:`amplitude_map_figure`), resonance line."""
    fig = Figure(figsize=(7.5, 4.5))
    fig.subplots_adjust(left=0.09, right=0.97, bottom=0.11, top=0.92)
    ax = fig.add_subplot()
    for j, speed in enumerate(m.speed_m_s):
        (line,) = ax.plot(m.freq_hz, m.values[:, j], lw=1.2, label=f"V = {speed:g} m/s")
        fz = speed / m.wheelbase_m * np.arange(1, int(m.freq_hz[-1] * m.wheelbase_m / speed) + 1)
        fz = fz[fz >= m.freq_hz[0]]
        ax.plot(fz, np.interp(fz, m.freq_hz, m.values[:, j]), "v", color=line.get_color(), ms=5)
    name = "wheelbase zeros" if zeros_exact else "wheelbase filter"
    ax.plot([], [], "kv", ms=5, label=f"{name} f = nV/(a+b)")
    ax.axvline(resonance_hz, color="r", ls=":", label=f"pitch resonance {resonance_hz:.3f} Hz")
    ax.set(
        xlabel="input frequency f [Hz]",
        ylabel="pitch gain |T| [rad/m]",
        xlim=(m.freq_hz[0], m.freq_hz[-1]),
        ylim=(0, None),
        title=f"{m.vehicle_name}: amplitude characteristic at selected speeds",
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    header = ["freq_hz"] + [f"gain_rad_m_at_{s:g}_m_s" for s in m.speed_m_s]
    return DataFigure(fig, (Table.from_columns(header, [m.freq_hz, *m.values.T]),), dpi=_DPI)


def comparison_figure(
    title: str,
    at_resonance: dict[str, tuple[float, np.ndarray, np.ndarray]],
    curves: dict[str, FrequencySpeedMap],
) -> DataFigure:
    """Compare vehicles (Figs. 4-5): pitch PSD at each one's resonance against speed, and
    pitch PSD against frequency at one speed; tables ``_vs_speed`` and ``_at_<V>_m_s``.

    Parameters
    ----------
    at_resonance : dict
        Vehicle name -> (resonance_hz, speed_m_s (n,), pitch PSD at resonance_hz (n,)
        [rad^2/Hz]); all on the same speeds.
    curves : dict
        Vehicle name -> pitch PSD map with one speed (the same for all vehicles).
    """
    fig = Figure(figsize=(11.0, 4.8))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.11, top=0.86, wspace=0.22)
    ax1, ax2 = fig.subplots(1, 2)
    names = list(at_resonance)
    speed = next(iter(at_resonance.values()))[1]
    for name, (f_res, s, psd) in at_resonance.items():
        ax1.semilogy(s, psd, lw=1.2, label=f"{name} (f = {f_res:.3f} Hz)")
    ax1.set(
        xlabel="speed V [m/s]",
        ylabel="pitch PSD at resonance [rad^2/Hz]",
        title="at each vehicle's pitch resonance",
    )
    curve_speed = next(iter(curves.values())).speed_m_s[0]
    freq = next(iter(curves.values())).freq_hz
    for name, m in curves.items():
        ax2.semilogy(m.freq_hz, m.values[:, 0], lw=1.2, label=name)
    ax2.set(
        xlabel="input frequency f [Hz]",
        ylabel="pitch PSD [rad^2/Hz]",
        title=f"at V = {curve_speed:g} m/s",
    )
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.suptitle(title)
    vs_speed = Table.from_columns(
        ["speed_m_s"] + [f"pitch_psd_rad2_hz_{n}_at_{at_resonance[n][0]:.4f}_hz" for n in names],
        [speed] + [at_resonance[n][2] for n in names],
        suffix="_vs_speed",
    )
    at_speed = Table.from_columns(
        ["freq_hz"] + [f"pitch_psd_rad2_hz_{n}" for n in curves],
        [freq] + [m.values[:, 0] for m in curves.values()],
        suffix=f"_at_{curve_speed:g}_m_s",
    )
    return DataFigure(fig, (vs_speed, at_speed), dpi=_DPI)
