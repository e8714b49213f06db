"""The linear study of the paper's section 3 for a set of vehicles: maps, comparisons, tables.

:func:`run_linear_study` computes everything with the linear predictions of
:mod:`porpoise.postproc.analysis`, draws it with :mod:`porpoise.postproc.figures`, writes it,
and returns a :class:`LinearStudyResult`. Files in
the output folder (``<name>`` is each vehicle's name):

- ``amplitude_map_<name>.png/.csv``: |T| against frequency and speed (Fig. 2), on one colour
  scale for all the vehicles studied, the lines f = nV/(a+b) named "wheelbase zeros" or,
  for an asymmetric vehicle (v1, v2), "wheelbase filter";
- ``amplitude_curves_<name>.png/.csv``: |T| against frequency at selected speeds;
- ``pitch_psd_map_<name>.png/.csv``: pitch PSD on the random road (Fig. 3), likewise;
- ``comparison_fig4.png`` (base, v1, v2) and ``comparison_fig5.png`` (base, v3, v4, v5), with
  ``_vs_speed.csv`` and ``_at_<V>_m_s.csv``; drawn when a member besides base is studied;
- ``table_<name>.csv``: natural frequencies, s, peak gain and its frequency per speed;
- ``band_rms_<name>.csv``: predicted third-octave band RMS of pitch angle and acceleration;
- ``summary.csv``: one row per vehicle (natural frequencies, s, the pitch resonance).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from porpoise.models import Vehicle, load_vehicle
from porpoise.roads import RoadSpectrum

from ..analysis import (
    PeakTable,
    amplitude_map,
    peak_table,
    pitch_psd,
    pitch_psd_map,
    predict_band_rms,
    wheelbase_zeros_are_exact,
)
from ..figures import (
    Table,
    amplitude_curves_figure,
    amplitude_map_figure,
    comparison_figure,
    psd_map_figure,
    save_figure,
    write_table,
)
from .report_content import format_number

__all__ = ["COMPARISONS", "LinearStudyResult", "StudyGrid", "format_table", "run_linear_study"]

COMPARISONS = {
    "fig4": ("Versions 1-2 vs base (coupling coefficient s, Tab. 2)", ("base", "v1", "v2")),
    "fig5": ("Versions 3-5 vs base (mass, inertia, damping, Tab. 3)", ("base", "v3", "v4", "v5")),
}


@dataclass(frozen=True)
class StudyGrid:
    """Frequencies and speeds of the study.

    Attributes
    ----------
    freq_hz : (n_f,) ndarray
        Map frequencies [Hz].
    speed_m_s : (n_v,) ndarray
        Map speeds [m/s].
    table_speed_m_s : (n_t,) ndarray
        Speeds of the peak tables and band RMS [m/s].
    curve_speed_m_s : tuple of float
        Speeds of the amplitude curves [m/s].
    comparison_speed_m_s : float
        Speed of the PSD curves in the comparisons [m/s].
    resonance_speed_m_s : (n_r,) ndarray
        Speeds of "PSD at resonance against speed" [m/s], fine enough to show the zeros.
    """

    freq_hz: np.ndarray
    speed_m_s: np.ndarray
    table_speed_m_s: np.ndarray = field(default_factory=lambda: np.arange(1.0, 16.0))
    curve_speed_m_s: tuple[float, ...] = (2.0, 5.0, 8.0, 11.0, 14.0)
    comparison_speed_m_s: float = 10.0
    resonance_speed_m_s: np.ndarray = field(default_factory=lambda: np.linspace(1.0, 15.0, 281))

    def __post_init__(self) -> None:
        for name in ("freq_hz", "speed_m_s", "table_speed_m_s", "resonance_speed_m_s"):
            arr = np.asarray(getattr(self, name))
            if arr.ndim != 1 or arr.size < 2 or np.any(arr <= 0.0) or np.any(np.diff(arr) <= 0):
                raise ValueError(f"{name} must be >= 2 positive, increasing values")
        if not self.comparison_speed_m_s > 0.0:
            raise ValueError(f"comparison_speed_m_s = {self.comparison_speed_m_s!r}; allowed > 0")

    @classmethod
    def full(cls) -> StudyGrid:
        """0.2-10 Hz in 0.02 Hz steps, 1-15 m/s in 0.2 m/s steps."""
        return cls(np.linspace(0.2, 10.0, 491), np.linspace(1.0, 15.0, 71))

    @classmethod
    def quick(cls) -> StudyGrid:
        """0.2-10 Hz in 0.1 Hz steps, 1-15 m/s in 1 m/s steps: runs in seconds."""
        return cls(
            np.linspace(0.2, 10.0, 99),
            np.linspace(1.0, 15.0, 15),
            resonance_speed_m_s=np.linspace(1.0, 15.0, 57),
        )


@dataclass(frozen=True)
class LinearStudyResult:
    """What the study computed and wrote.

    Attributes
    ----------
    out_dir : Path
    tables : tuple of PeakTable
        One per vehicle, in the order given.
    files : tuple of Path
        Every file written.
    """

    out_dir: Path
    tables: tuple[PeakTable, ...]
    files: tuple[Path, ...]


def format_table(t: PeakTable) -> str:
    """A vehicle's peak table as text for the console."""
    lines = [
        f"{t.vehicle_name}: bounce {t.bounce_hz:.4f} Hz, pitch {t.pitch_hz:.4f} Hz (undamped), "
        f"s = {t.coupling_s:.2f} 1/(m s^2); pitch resonance {t.resonance_hz:.4f} Hz, "
        f"|T| = {t.resonance_gain_rad_m:.3f} rad/m at {t.resonance_speed_m_s:.2f} m/s",
        "   V [m/s]   f_peak [Hz]   |T|_peak [rad/m]",
    ]
    lines += [
        f"  {v:8.2f}   {f:11.4f}   {g:16.4f}"
        for v, f, g in zip(t.speed_m_s, t.peak_freq_hz, t.peak_gain_rad_m, strict=True)
    ]
    return "\n".join(lines)


def _table_files(t: PeakTable, out: Path) -> list[Path]:
    n = t.speed_m_s.size
    header = [
        "speed_m_s",
        "peak_freq_hz",
        "peak_gain_rad_m",
        "bounce_hz",
        "pitch_hz",
        "coupling_s_1_m_s2",
    ]
    cols = [
        t.speed_m_s,
        t.peak_freq_hz,
        t.peak_gain_rad_m,
        np.full(n, t.bounce_hz),
        np.full(n, t.pitch_hz),
        np.full(n, t.coupling_s),
    ]
    return [write_table(Table.from_columns(header, cols), out / f"table_{t.vehicle_name}.csv")]


def _band_file(vehicle: Vehicle, road: RoadSpectrum, speeds, out: Path) -> Path:
    pred = predict_band_rms(vehicle, road, speeds)
    n_v, n_b = pred.pitch_rms_rad.shape
    header = [
        "speed_m_s",
        "band_centre_hz",
        "band_nominal_hz",
        "pitch_rms_rad",
        "pitch_acceleration_rms_rad_s2",
    ]
    cols = [
        np.repeat(pred.speed_m_s, n_b),
        np.tile(pred.bands.centre_hz, n_v),
        np.tile(pred.bands.nominal_hz, n_v),
        pred.pitch_rms_rad.ravel(),
        pred.pitch_acceleration_rms_rad_s2.ravel(),
    ]
    return write_table(Table.from_columns(header, cols), out / f"band_rms_{vehicle.name}.csv")


_SUMMARY = (
    "bounce_hz",
    "pitch_hz",
    "coupling_s",
    "resonance_hz",
    "resonance_speed_m_s",
    "resonance_gain_rad_m",
)


def _summary_file(tables: list[PeakTable], out: Path) -> Path:
    path = out / "summary.csv"
    header = ["vehicle", *(a if a != "coupling_s" else "coupling_s_1_m_s2" for a in _SUMMARY)]
    rows = [
        ",".join([t.vehicle_name, *(f"{getattr(t, a):.10g}" for a in _SUMMARY)]) for t in tables
    ]
    path.write_text("\n".join([",".join(header), *rows]) + "\n")
    return path


def run_linear_study(
    vehicles: list[Vehicle],
    out_dir: Path | str,
    grid: StudyGrid | None = None,
    road: RoadSpectrum | None = None,
) -> LinearStudyResult:
    """Compute and write the linear study for ``vehicles`` into ``out_dir`` (created).

    Parameters
    ----------
    vehicles : list of Vehicle
        Distinct names; v1-v5 are compared against base (loaded if not among them).
    out_dir : path
    grid : StudyGrid, optional
        Default :meth:`StudyGrid.full`.
    road : RoadSpectrum, optional
        Default the paper's road, G_d(Omega0) = 1.55e-4 m^3, w = 2.
    """
    grid = StudyGrid.full() if grid is None else grid
    road = RoadSpectrum.paper() if road is None else road
    names = [v.name for v in vehicles]
    if not vehicles or len(set(names)) != len(names):
        raise ValueError(f"vehicles = {names!r}; allowed: one or more, with distinct names")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    road_text = f"G_d(Ω0) = {format_number(road.gd_omega0_m3, 'sci')} m³, w = {road.waviness:g}"
    files: list[Path] = []
    tables: dict[str, PeakTable] = {}
    amaps = {v.name: amplitude_map(v, grid.freq_hz, grid.speed_m_s) for v in vehicles}
    pmaps = {v.name: pitch_psd_map(v, road, grid.freq_hz, grid.speed_m_s) for v in vehicles}
    # One colour scale for all the vehicles studied, so their maps compare at a glance.
    gain_top = max(float(np.max(m.values)) for m in amaps.values())
    psd_top = max(float(np.max(m.values)) for m in pmaps.values())
    for v in vehicles:
        t = tables[v.name] = peak_table(v, grid.table_speed_m_s)
        exact = wheelbase_zeros_are_exact(v, grid.freq_hz)
        files += save_figure(
            amplitude_map_figure(amaps[v.name], t.resonance_hz, vmax=gain_top, zeros_exact=exact),
            out / f"amplitude_map_{v.name}",
        )
        curves = amplitude_map(v, grid.freq_hz, np.asarray(grid.curve_speed_m_s))
        files += save_figure(
            amplitude_curves_figure(curves, t.resonance_hz, zeros_exact=exact),
            out / f"amplitude_curves_{v.name}",
        )
        files += save_figure(
            psd_map_figure(
                pmaps[v.name], t.resonance_hz, road_text, vmax=psd_top, zeros_exact=exact
            ),
            out / f"pitch_psd_map_{v.name}",
        )
        files += _table_files(t, out)
        files.append(_band_file(v, road, grid.table_speed_m_s, out))
    by_name = {v.name: v for v in vehicles}
    for key, (title, members) in COMPARISONS.items():
        if not any(n in by_name for n in members[1:]):
            continue
        group = [by_name.get(n) or load_vehicle(n) for n in members if n in by_name or n == "base"]
        at_res, curves = {}, {}
        for v in group:
            f_res = (tables.get(v.name) or peak_table(v, grid.table_speed_m_s)).resonance_hz
            psd = pitch_psd(v, road, f_res, grid.resonance_speed_m_s)
            at_res[v.name] = (f_res, grid.resonance_speed_m_s, psd)
            curves[v.name] = pitch_psd_map(v, road, grid.freq_hz, [grid.comparison_speed_m_s])
        files += save_figure(
            comparison_figure(f"{title}; road {road_text}", at_res, curves),
            out / f"comparison_{key}",
        )
    ordered = [tables[n] for n in names]
    files.append(_summary_file(ordered, out))
    return LinearStudyResult(out, tuple(ordered), tuple(files))
