"""The sensitivity study of one vehicle: elasticities, ranking, simulation check, verdict.

:func:`run_sensitivity_study` computes with the elasticities of
:mod:`porpoise.postproc.analysis` and the MuJoCo check of :mod:`.sensitivity_sim`, draws with
:mod:`porpoise.postproc.figures`, writes, and returns a :class:`SensitivityStudy`. Files in
the output folder (``<name>`` the vehicle's name):

- ``elasticities_<name>.png/.csv``: elasticities against speed (peak PSD, broadband RMS);
- ``ranking_<name>.png/.csv``: mean |elasticity| per parameter, ranked;
- ``elasticity_table_<name>.csv``: long form, one row per (parameter, speed);
- ``band_elasticities_<name>.csv``: per third-octave band, one row per (parameter, speed);
- ``simulation_check_<name>.csv``: MuJoCo against linear elasticities at a few points;
- ``verdict_<name>.txt``: the comparison with the paper's conclusion;
- ``sensitivity_table.csv``: every bundled vehicle (and the study's, if not bundled) x the
  rows of :data:`~porpoise.postproc.analysis.TABLE_ROWS` (J, c1+c2, ..., ``cg_position``,
  ``wheelbase``, ``pitch_inertia_fixed_frequency``, a, b), columns ``vehicle, parameter,
  mean_abs_elasticity, max_abs_elasticity`` of the peak pitch PSD over the one speed grid
  :data:`~porpoise.postproc.analysis.SENSITIVITY_SPEEDS_M_S`; ``sensitivity_table_rms.csv``
  the same of the broadband pitch RMS; ``sensitivity_verdict.txt`` the table as text and
  the verdict worded from it.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from porpoise.models import Vehicle, bundled_vehicle_names, load_vehicle
from porpoise.roads import RoadSpectrum

from ..analysis import (
    SENSITIVITY_SPEEDS_M_S,
    Elasticities,
    Parameter,
    Ranking,
    SensitivityTable,
    sensitivity_table,
    sensitivity_verdict,
)
from ..figures import Table, elasticities_figure, ranking_figure, save_figure, write_table
from .sensitivity_sim import SimulatedElasticity, default_transient_s, simulated_elasticity

__all__ = [
    "SIM_POINTS",
    "SensitivityStudy",
    "bundled_table",
    "format_simulation",
    "paper_verdict",
    "paper_verdict_parts",
    "run_sensitivity_study",
    "write_sensitivity_table",
]

P = Parameter
#: Parameters (groups) and speeds [m/s] of the simulation check: J, the tyre damping of
#: both axles (the paper's version 5) and m, at 5 m/s (near the wheelbase cancellation of
#: the resonance, V = f (a+b) = 5.3 m/s) and at the paper's 12 m/s.
SIM_POINTS = (((P.J,), 5.0), ((P.J,), 12.0), ((P.C1, P.C2), 12.0), ((P.M,), 12.0))


def _group_mean_abs(e: Elasticities, group) -> tuple[float, float, np.ndarray]:
    """Mean over speed of |sum of the group's elasticities| (peak PSD, RMS), and the per-speed
    peak-PSD elasticity of the group (the chain rule: scaling all by one factor)."""
    peak = sum(e.peak_psd[e.row(p)] for p in group)
    rms = sum(e.broadband_rms[e.row(p)] for p in group)
    return float(np.mean(np.abs(peak))), float(np.mean(np.abs(rms))), peak


#: The paper's parameter groups: it changed c1 and c2 together (version 5).
_PAPER_GROUPS = {"J": (P.J,), "c": (P.C1, P.C2), "m": (P.M,), "s": (P.S,)}


def paper_verdict_parts(e: Elasticities) -> tuple[dict[str, tuple[float, float]], list[str]]:
    """The verdict's numbers and sentences: {group: (mean |E| of the peak PSD, of the
    broadband RMS)} for J, c = (c1, c2), m and s, and what they say of the paper's
    conclusion (:func:`paper_verdict` writes both as text)."""
    stats = {k: _group_mean_abs(e, g) for k, g in _PAPER_GROUPS.items()}
    lines = []
    holds = all(
        min(stats["J"][i], stats["c"][i]) > max(stats["m"][i], stats["s"][i]) for i in (0, 1)
    )
    lines.append(
        "Paper's conclusion (J and c matter more than m and s): "
        + ("AGREES on the speed average." if holds else "DOES NOT hold on the speed average.")
    )
    small = np.minimum(np.abs(stats["J"][2]), np.abs(stats["c"][2]))
    large = np.maximum(np.abs(stats["m"][2]), np.abs(stats["s"][2]))
    # Where the resonance is cancelled the peak moves to the range's low end, the quasi-static
    # road-slope response, where J, c, m and s all hardly act: near-ties there are no
    # counter-example to a statement about the resonance.
    at_end = e.base.peak_at_range_end
    bad = e.speed_m_s[(small <= large) & ~at_end]
    if bad.size:
        lines.append(
            "Speeds [m/s] where min(|E_J|, |E_c|) <= max(|E_m|, |E_s|) for the peak PSD at "
            "the resonance: " + ", ".join(f"{v:g}" for v in bad)
        )
    if np.any(at_end):
        lines.append(
            "Speeds [m/s] where the wheelbase filter cancels the resonance and the peak PSD "
            f"lies at the end of the searched range ({e.base.peak_freq_hz[at_end][0]:g} Hz; "
            "|E_c| <= "
            f"{np.max(np.abs(stats['c'][2][at_end])):.2g}, |E_m|, |E_s| <= "
            f"{np.max(np.maximum(np.abs(stats['m'][2]), np.abs(stats['s'][2]))[at_end]):.2g}"
            "): " + ", ".join(f"{v:g}" for v in e.speed_m_s[at_end])
        )
    ranking = e.ranking()
    above = [p.value for p in ranking.parameters[: ranking.rank_of(P.J) - 1]]
    if above:
        lines.append(
            "Ranked above J by the peak PSD: "
            + ", ".join(above)
            + " (geometry the paper did not vary: a alone changes both the wheelbase and the"
            " CG position; taken apart, cg_position ranks "
            + (str(ranking.rank_of(P.CG_POSITION)) if P.CG_POSITION in ranking.parameters else "-")
            + ")."
        )
    lines.append("Ranking by peak PSD: " + " > ".join(p.value for p in ranking.parameters))
    return {k: (v[0], v[1]) for k, v in stats.items()}, lines


def paper_verdict(e: Elasticities) -> str:
    """Text: does "J and the tyre damping matter most, m and s little" hold, and where not.

    The paper changed c1 and c2 together (version 5), so its "tyre damping" is the group
    c = (c1, c2), whose elasticity is E_c1 + E_c2.
    """
    stats, sentences = paper_verdict_parts(e)
    lines = ["Mean |elasticity| over speed (peak PSD / broadband RMS):"]
    lines += [f"  {k}: {v[0]:.3f} / {v[1]:.3f}" for k, v in stats.items()]
    return "\n".join(lines + sentences)


@dataclass(frozen=True)
class SensitivityStudy:
    """What :func:`run_sensitivity_study` computed and wrote.

    Attributes
    ----------
    elasticities : Elasticities
    ranking : Ranking
    simulation : tuple of SimulatedElasticity
    verdict : str
    table : SensitivityTable
        Every bundled vehicle (and the study's) on the one speed grid.
    files : tuple of Path
    """

    elasticities: Elasticities
    ranking: Ranking
    simulation: tuple[SimulatedElasticity, ...]
    verdict: str
    table: SensitivityTable
    files: tuple[Path, ...]


def _write_tables(e: Elasticities, out: Path) -> list[Path]:
    table = out / f"elasticity_table_{e.vehicle_name}.csv"
    bands = out / f"band_elasticities_{e.vehicle_name}.csv"
    with table.open("w", newline="") as fh, bands.open("w", newline="") as fb:
        w, wb = csv.writer(fh), csv.writer(fb)
        w.writerow(
            [
                "parameter",
                "speed_m_s",
                "peak_psd_elasticity",
                "broadband_rms_elasticity",
                "peak_freq_hz",
                "peak_switch",
            ]
        )
        wb.writerow(["parameter", "speed_m_s"] + [f"band_{lab}_hz" for lab in e.bands.labels])
        for i, p in enumerate(e.parameters):
            for j, v in enumerate(e.speed_m_s):
                w.writerow(
                    [
                        p.value,
                        f"{v:g}",
                        f"{e.peak_psd[i, j]:.6g}",
                        f"{e.broadband_rms[i, j]:.6g}",
                        f"{e.base.peak_freq_hz[j]:.5g}",
                        int(e.peak_switch[i, j]),
                    ]
                )
                wb.writerow([p.value, f"{v:g}"] + [f"{x:.6g}" for x in e.band_rms[i, j]])
    return [table, bands]


def _write_sim(sims, path: Path) -> Path:
    keys = (
        "simulated",
        "simulated_standard_error",
        "same_road",
        "max_sim_minus_same_road",
        "ensemble",
        "derivative",
    )
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(
            ["parameters", "speed_m_s", "relative_change", "n_seeds", "duration_s"]
            + [f"broadband_{k}" for k in keys]
            + ["max_rms_error", "share_off_ground"]
        )
        for s in sims:
            b = s.broadband()
            w.writerow(
                [s.label, f"{s.speed_m_s:g}", s.relative_change, len(s.seeds), s.duration_s]
                # One seed has no standard error: blank, not "nan".
                + ["" if math.isnan(b[k]) else f"{b[k]:.6g}" for k in keys]
                + [f"{s.max_rms_error:.3g}", f"{s.share_off_ground:.3g}"]
            )
    return path


def format_simulation(sims) -> str:
    """The simulation check as text, one line per point."""
    lines = [
        "Simulation check: elasticity of the broadband pitch RMS to the parameter changed by "
        "+-10 %, from MuJoCo rides over one road (common random numbers); 'same road' is the "
        "linear model on that very road (the check: equal to the simulation's up to the "
        "numerics), 'linear secant' and 'derivative' the linear model on the road's ensemble "
        "spectrum (they differ from one road's by its finite record, less with more seeds "
        "and longer rides):"
    ]
    for s in sims:
        b = s.broadband()
        error = b["simulated_standard_error"]
        spread = f"+- {error:.4f} (n = {len(s.seeds)})" if len(s.seeds) > 1 else "(one seed)"
        lines.append(
            f"  {s.label:<6} V = {s.speed_m_s:>4g} m/s: sim {b['simulated']:+.4f} "
            f"{spread}, same road "
            f"{b['same_road']:+.4f} (max |diff| {b['max_sim_minus_same_road']:.1e}), linear "
            f"secant {b['ensemble']:+.4f} (ensemble), derivative {b['derivative']:+.4f}; "
            f"off ground {s.share_off_ground:.2g}"
        )
    return "\n".join(lines)


def bundled_table(
    extras=(), road: RoadSpectrum | None = None, speed_m_s=None, map_fn=map
) -> SensitivityTable:
    """The sensitivity table of ``extras`` (vehicles not bundled, first) and every bundled
    vehicle (base, v1 ... v5), on ``speed_m_s`` (default :data:`SENSITIVITY_SPEEDS_M_S`);
    ``map_fn`` runs the vehicles (e.g. a pool's map)."""
    vehicles = [load_vehicle(n) for n in bundled_vehicle_names()]
    vehicles = [v for v in extras if v not in vehicles] + vehicles
    road = RoadSpectrum.paper() if road is None else road
    speeds = SENSITIVITY_SPEEDS_M_S if speed_m_s is None else speed_m_s
    return sensitivity_table(vehicles, road, speeds, map_fn=map_fn)


def write_sensitivity_table(table: SensitivityTable, out_dir) -> list[Path]:
    """``sensitivity_table.csv`` (peak pitch PSD), ``sensitivity_table_rms.csv`` (broadband
    RMS) and ``sensitivity_verdict.txt`` into ``out_dir``; the paths."""
    out = Path(out_dir)
    header = ("vehicle", "parameter", "mean_abs_elasticity", "max_abs_elasticity")
    files = [
        write_table(Table(header, tuple(table.rows(q)), float_format=".6g"), out / name)
        for q, name in (
            ("peak_psd", "sensitivity_table.csv"),
            ("broadband_rms", "sensitivity_table_rms.csv"),
        )
    ]
    text = out / "sensitivity_verdict.txt"
    text.write_text(
        table.format()
        + "\n\n"
        + table.format("broadband_rms")
        + "\n\n"
        + "\n".join(sensitivity_verdict(table))
        + "\n"
    )
    return files + [text]


def sim_duration_s(vehicle, parameters, nominal_s: float) -> float:
    """Ride length of the simulation check [s]: ``nominal_s``, or for a vehicle whose start
    transient (:func:`~.sensitivity_sim.default_transient_s`, 14 s for the base vehicle)
    takes more than half of it, that transient plus half of ``nominal_s`` (whole seconds):
    a soft-tyred vehicle's 95 s transient left no record of a 60 s ride."""
    transient = default_transient_s(vehicle, parameters)
    if transient <= 0.5 * nominal_s:
        return float(nominal_s)
    return float(math.ceil(transient + 0.5 * nominal_s))


def run_sensitivity_study(
    vehicle: Vehicle, out_dir, *, quick: bool = False, road: RoadSpectrum | None = None
) -> SensitivityStudy:
    """Elasticities on :data:`SENSITIVITY_SPEEDS_M_S`, ranking, the table of every bundled
    vehicle, simulation check, figures and tables.

    ``quick``: speeds every 1 m/s instead (a smoke test; its numbers are not the documented
    ones), one seed of 60 s rides at one point (else four seeds of 300 s at each of
    :data:`SIM_POINTS`).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    road = RoadSpectrum.paper() if road is None else road
    speeds = np.arange(1.0, 15.0 + 1e-9, 1.0) if quick else SENSITIVITY_SPEEDS_M_S
    table = bundled_table((vehicle,), road, speeds)
    e = table.per_vehicle[table.vehicles.index(vehicle.name)]
    ranking = e.ranking()
    points = SIM_POINTS[:1] if quick else SIM_POINTS
    seeds, duration = ((1,), 60.0) if quick else ((1, 2, 3, 4), 300.0)
    sims = tuple(
        simulated_elasticity(
            vehicle, params, v, seeds=seeds, duration_s=sim_duration_s(vehicle, params, duration)
        )
        for params, v in points
    )
    verdict = paper_verdict(e)
    name = vehicle.name
    files = save_figure(elasticities_figure(e), out / f"elasticities_{name}")
    files += save_figure(ranking_figure(ranking), out / f"ranking_{name}")
    files += _write_tables(e, out)
    files.append(_write_sim(sims, out / f"simulation_check_{name}.csv"))
    text = out / f"verdict_{name}.txt"
    text.write_text(ranking.format() + "\n\n" + format_simulation(sims) + "\n\n" + verdict + "\n")
    files.append(text)
    files += write_sensitivity_table(table, out)
    return SensitivityStudy(e, ranking, sims, verdict, table, tuple(files))
