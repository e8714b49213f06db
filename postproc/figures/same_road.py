"""Model error and chance on the random road, per band and speed, as two maps.

Left: simulated over same-road linear band RMS of pitch angle (the linear model's response to
the very road each ride saw, same window, same estimator): the model error alone. Right:
simulated over the ensemble linear value (eq. 6): model error and the chance of one road and
one record together, with the cells whose ensemble value lies outside the simulated value's
interval marked. Both on one log colour scale centred on 1.
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.figure import Figure

from ..analysis import CampaignAnalysis
from ._files import DataFigure, Table

__all__ = ["same_road_ratio_figure"]

_DPI = 110


def same_road_ratio_figure(an: CampaignAnalysis, vehicle: str) -> DataFigure:
    """Sim / same-road linear and sim / ensemble linear band RMS of pitch, band x speed.

    Tables: ``<stem>.csv`` with columns ``speed_m_s, band_hz, ratio`` (sim / same-road; nan
    where the road holds no content at that speed) and ``<stem>_detail.csv`` with the band
    RMS values, the ensemble ratio, whether it is inside the interval and the lift-off share.
    """
    cases = sorted((c for c in an.random if c.vehicle == vehicle), key=lambda c: c.speed_m_s)
    if len({c.speed_m_s for c in cases}) != len(cases):  # several seeds: one column each
        cases = sorted(cases, key=lambda c: (c.speed_m_s, c.seed))
    bands = cases[0].bands
    same = np.array([c.pitch_ratio_same_road for c in cases]).T  # (n_bands, n_cases)
    with np.errstate(divide="ignore", invalid="ignore"):
        ens = np.array(
            [
                np.where(c.has_road_content, c.sim_pitch_rms_rad / c.lin_pitch_rms_rad, np.nan)
                for c in cases
            ]
        ).T
    outside = np.array([~c.pitch_within_ci & c.has_road_content for c in cases]).T
    x = np.arange(len(cases))
    y = np.arange(len(bands))
    fig = Figure(figsize=(12, 5.6), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    spread = max(
        2.0, float(np.nanmax(np.maximum(ens, 1.0 / ens))) if np.isfinite(ens).any() else 2.0
    )
    norm = LogNorm(vmin=1.0 / spread, vmax=spread)
    titles = (
        "simulated / linear on the same road\n(model error alone)",
        "simulated / linear ensemble value\n(model error and chance; x: outside the interval)",
    )
    for ax, data, title in zip(axes, (same, ens), titles, strict=True):
        m = ax.pcolormesh(x, y, data, shading="nearest", cmap="RdBu_r", norm=norm)
        ax.set_title(title, fontsize=9)
        ax.set_xticks(x, [_case_label(c) for c in cases], fontsize=7, rotation=90)
        ax.set_xlabel("speed [m/s] (lift-off share of the worse tyre)", fontsize=8)
    iy, ix = np.nonzero(outside)
    axes[1].plot(x[ix], y[iy], "kx", ms=4, mew=0.8)
    axes[0].set_yticks(y, bands.labels, fontsize=7)
    axes[0].set_ylabel("third-octave band [Hz]")
    fig.colorbar(m, ax=axes, label="band RMS ratio [-]", shrink=0.9)
    fig.suptitle(
        f"{vehicle}: pitch band RMS on the random road, {cases[0].estimator} estimator",
        fontsize=10,
    )
    rows = tuple(
        (float(c.speed_m_s), float(bands.nominal_hz[i]), float(c.pitch_ratio_same_road[i]))
        for c in cases
        for i in range(len(bands))
    )
    detail = tuple(
        (
            float(c.speed_m_s),
            int(c.seed),
            float(bands.nominal_hz[i]),
            float(c.sim_pitch_rms_rad[i]),
            float(c.same_road_pitch_rms_rad[i]),
            float(c.lin_pitch_rms_rad[i]),
            float(c.pitch_ratio_same_road[i]),
            float(ens[i, j]),
            bool(c.pitch_within_ci[i]),
            float(np.max(c.share_off_ground)),
        )
        for j, c in enumerate(cases)
        for i in range(len(bands))
    )
    tables = (
        Table(("speed_m_s", "band_hz", "ratio"), rows),
        Table(
            (
                "speed_m_s",
                "seed",
                "band_hz",
                "sim_rms_rad",
                "same_road_rms_rad",
                "ensemble_rms_rad",
                "ratio_same_road",
                "ratio_ensemble",
                "ensemble_within_ci",
                "share_off_ground",
            ),
            detail,
            suffix="_detail",
        ),
    )
    return DataFigure(fig, tables, dpi=_DPI)


def _case_label(c) -> str:
    share = float(np.max(c.share_off_ground))
    return f"{c.speed_m_s:g} ({100 * share:.1f} %)" if share > 0 else f"{c.speed_m_s:g}"
