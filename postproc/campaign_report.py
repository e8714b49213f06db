"""After the rides: derived results into the store, ``summary.csv``, figures and the report.

``DIR/results.h5`` gains, per case, a ``derived`` group (steady-state fit or band RMS with
confidence intervals, against the linear model) and a campaign-level ``/summary`` group with
one dataset per column of ``summary.csv``; see ``docs/results_hdf5.md``.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from porpoise.postproc.campaign_analysis import CampaignAnalysis, analyse_store
from porpoise.postproc.campaign_figures import write_all
from porpoise.postproc.metrics import case_metrics, overall_metrics
from porpoise.postproc.report import write_report

__all__ = ["CampaignOutputs", "format_summary", "report_campaign", "write_derived"]


@dataclass(frozen=True)
class CampaignOutputs:
    """Paths written and the analysis they came from."""

    analysis: CampaignAnalysis
    report: Path
    summary_csv: Path
    figures: dict


def write_derived(f: h5py.File, an: CampaignAnalysis) -> None:
    """Add derived results per case and the ``/summary`` table to an open results file."""
    h = an.harmonic
    if h is not None:
        for i, key in enumerate(h.key):
            g = f["cases"][key]
            if "derived" in g:
                del g["derived"]
            d = g.create_group("derived")
            d.attrs["sim_amplitude_rad"] = h.sim_amplitude_rad[i]
            d.attrs["sim_phase_rad"] = h.sim_phase_rad[i]
            d.attrs["sim_half_range_rad"] = h.sim_half_range_rad[i]
            d.attrs["steady"] = bool(h.steady[i])
            d.attrs["lin_amplitude_rad"] = h.lin_amplitude_rad[i]
            d.attrs["lin_phase_rad"] = h.lin_phase_rad[i]
            d.attrs["amplitude_ratio"] = h.amplitude_ratio[i]
            d.attrs["phase_error_deg"] = h.phase_error_deg[i]
            d.attrs["share_off_ground"] = h.share_off_ground[i]
            d.attrs["longest_flight_s"] = h.longest_flight_s[i]
            d.attrs["min_force_ratio"] = h.min_force_ratio[i]
            d.attrs["lin_force_ratio"] = h.lin_force_ratio[i]
            d.attrs["lifted"] = bool(h.lifted[i])
    for c in an.random:
        g = f["cases"][c.key]
        if "derived" in g:
            del g["derived"]
        d = g.create_group("derived")
        d.attrs["record_s"] = c.record_s
        d.attrs["bands_hz"] = json.dumps(list(c.bands.labels))
        for name in (
            "sim_pitch_rms_rad",
            "lin_pitch_rms_rad",
            "sim_acc_rms_rad_s2",
            "lin_acc_rms_rad_s2",
            "pitch_ci_lo",
            "pitch_ci_hi",
            "acc_ci_lo",
            "acc_ci_hi",
            "dof",
            "required_record_s",
            "psd_freq_hz",
            "sim_pitch_psd",
            "lin_pitch_psd",
        ):
            d.create_dataset(name, data=getattr(c, name))
        d.create_dataset("band_centre_hz", data=c.bands.centre_hz)
        d.attrs["lifted"] = c.lifted
    rows = case_metrics(an)
    s = f.require_group("summary")
    if rows:
        for name in rows[0].as_row():
            values = [getattr(r, name) for r in rows]
            data = (
                np.array(values, dtype=h5py.string_dtype())
                if isinstance(values[0], str)
                else np.array(values)
            )
            s.create_dataset(name, data=data)
    m = overall_metrics(an)
    s.attrs["overall"] = json.dumps(m.__dict__, default=float)
    s.attrs["confidence"] = an.confidence


def _write_summary_csv(path: Path, an: CampaignAnalysis) -> Path:
    rows = case_metrics(an)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        if rows:
            header = list(rows[0].as_row())
            w.writerow(header)
            for r in rows:
                w.writerow([f"{x:.9g}" if isinstance(x, float) else x for x in r.as_row().values()])
    return path


def format_summary(an: CampaignAnalysis) -> str:
    """The printed summary table: one line per speed and kind."""
    lines = [
        f"{'kind':9s} {'vehicle':8s} {'V [m/s]':>7s} {'cases':>5s} {'lifted':>6s} "
        f"{'max|sim/lin-1| unlifted':>23s} {'min sim/lin':>11s} {'bands in CI':>11s}"
    ]
    h = an.harmonic
    if h is not None:
        for name in dict.fromkeys(h.vehicle):
            for v in np.unique(h.speed_m_s):
                sel = (np.array(h.vehicle) == name) & (h.speed_m_s == v)
                un = sel & ~h.lifted
                err = np.abs(h.amplitude_ratio[un] - 1.0)
                lines.append(
                    f"{'harmonic':9s} {name:8s} {v:7.3g} {int(sel.sum()):5d} "
                    f"{int((sel & h.lifted).sum()):6d} "
                    f"{(f'{100 * err.max():.3f} %' if err.size else '-'):>23s} "
                    f"{h.amplitude_ratio[sel].min():11.3f} {'':>11s}"
                )
    for c in sorted(an.random, key=lambda c: (c.vehicle, c.speed_m_s, c.seed)):
        lines.append(
            f"{'random':9s} {c.vehicle:8s} {c.speed_m_s:7.3g} {1:5d} {int(c.lifted):6d} "
            f"{'':>23s} {'':>11s} "
            f"{f'{int(c.pitch_within_ci.sum())}/{len(c.bands)}':>11s}"
        )
    return "\n".join(lines)


def _sensitivity(an: CampaignAnalysis, config, fig_dir: Path, figures: dict) -> list:
    """The linear model's parameter elasticities at the campaign's speeds and road (issue 5)."""
    from porpoise.postproc.sensitivity import elasticities
    from porpoise.postproc.sensitivity_figures import plot_elasticities, plot_ranking
    from porpoise.postproc.sensitivity_study import paper_verdict
    from porpoise.roads import RoadSpectrum

    spectrum = config.random.spectrum if config.random is not None else RoadSpectrum.paper()
    sections = []
    for name, vehicle in an.vehicles.items():
        e = elasticities(vehicle, spectrum, np.asarray(config.speeds_m_s, dtype=float))
        ranking = e.ranking()
        figures[f"Sensitivity: elasticities against speed ({name})"] = plot_elasticities(
            e, fig_dir / f"sensitivity_{name}"
        )[0]
        figures[f"Sensitivity: ranking ({name})"] = plot_ranking(
            ranking, fig_dir / f"sensitivity_ranking_{name}"
        )[0]
        sections.append(
            (
                f"Sensitivity of the pitch ride ({name}, linear model)",
                ranking.format() + "\n\n" + paper_verdict(e),
            )
        )
    return sections


def _linear_study(an: CampaignAnalysis, config, out_dir: Path, figures: dict) -> None:
    """The paper's section-3 figures (Figs. 2-5) from the linear model, beside the rides."""
    from porpoise.models import bundled_vehicle_names, load_vehicle
    from porpoise.postproc.linear_study import run_linear_study
    from porpoise.roads import RoadSpectrum

    spectrum = config.random.spectrum if config.random is not None else RoadSpectrum.paper()
    vehicles = list(an.vehicles.values())
    names = {v.name for v in vehicles}
    # Figs. 4-5 compare the bundled versions 1-5 with the base vehicle.
    vehicles += [load_vehicle(n) for n in bundled_vehicle_names() if n not in names]
    result = run_linear_study(vehicles, out_dir, road=spectrum)
    pngs = {p.name: p for p in result.files if p.suffix == ".png"}
    for name in an.vehicles:
        figures[f"Linear model: |T| against speed and frequency, Fig. 2 ({name})"] = pngs[
            f"amplitude_map_{name}.png"
        ]
        figures[f"Linear model: pitch PSD on the random road, Fig. 3 ({name})"] = pngs[
            f"pitch_psd_map_{name}.png"
        ]
    figures["Linear model: versions 1-2 against base (coupling s), Fig. 4"] = pngs[
        "comparison_fig4.png"
    ]
    figures["Linear model: versions 3-5 against base (m, J, damping), Fig. 5"] = pngs[
        "comparison_fig5.png"
    ]


def _ablation(store, steps: dict, attrs: dict, fig_dir: Path, figures: dict):
    """The assumption ladder: each step analysed against the linear model, then stacked."""
    from porpoise.postproc.ablation import build_ladder, ladder_sentences, write_ladder_csv
    from porpoise.postproc.ablation_figures import (
        ablation_amplitude_figure,
        ablation_band_figure,
        ablation_share_figure,
    )

    analyses = [
        (step, analyse_store(store.path, [c.key for c in cases], attrs))
        for step, cases in steps.items()
    ]
    ladder = build_ladder(analyses)
    write_ladder_csv(ladder, fig_dir)
    vehicles = analyses[0][1].vehicles
    for name in vehicles:
        if ladder.harmonic is not None:
            figures[f"Ablation: pitch amplitude per step ({name})"] = ablation_amplitude_figure(
                ladder, fig_dir, name
            )
            figures[f"Ablation: contribution of each step ({name})"] = ablation_share_figure(
                ladder, fig_dir, name
            )
        if any(r.vehicle == name for r in ladder.random):
            figures[f"Ablation: third-octave RMS per step ({name})"] = ablation_band_figure(
                ladder, fig_dir, name
            )
    text = ["Steps: " + " -> ".join(ladder.steps), ""]
    h = ladder.harmonic
    if h is not None:
        largest = np.max(np.abs(h.contribution_rad), axis=0)
        text.append(
            "Largest change of a harmonic pitch amplitude made by each step: "
            + ", ".join(
                f"{name} {1e3 * x:.3g} mrad"
                for name, x in zip(ladder.steps[1:], largest, strict=True)
            )
            + "."
        )
        if "unsprung_mass" in ladder.steps:
            text.append(
                "unsprung_mass: the axles of an unsprung vehicle are rigid with the body; with "
                "the file's m, J and centre of gravity kept as totals (models.mjcf) they change "
                "nothing in bounce and pitch, which the step confirms."
            )
        text.append("")
    text += ladder_sentences(ladder, top=5)
    for r in ladder.random:
        q = r.broadband_pitch_rms_rad()
        text.append(
            f"{r.vehicle} at {r.speed_m_s:g} m/s, random road: broadband pitch RMS per "
            "step "
            + " -> ".join(f"{name} {1e3 * x:.2f}" for name, x in zip(ladder.steps, q, strict=True))
            + " mrad; tyres off the ground "
            + " -> ".join(f"{100 * np.max(o):.1f} %" for o in r.share_off_ground[1:])
            + "."
        )
    h = ladder.harmonic
    if h is not None:
        text += [
            "",
            "Harmonic cases, pitch amplitude [mrad] per step:",
            "V [m/s]  f [Hz]  " + "  ".join(f"{s:>17s}" for s in ladder.steps),
        ]
        for i in np.argsort(-np.abs(h.amplitude_rad[:, -1] - h.amplitude_rad[:, 0]))[:15]:
            text.append(
                f"{h.speed_m_s[i]:7g}  {h.freq_hz[i]:6.2f}  "
                + "  ".join(f"{1e3 * x:17.2f}" for x in h.amplitude_rad[i])
            )
    return ("Assumption ablation: which neglected effect causes which difference", "\n".join(text))


def report_campaign(store, config, *, timings: dict | None = None) -> CampaignOutputs:
    """Analyse the stored campaign, write derived results, summary.csv, figures, report.html.

    Parameters
    ----------
    store : sim.store.ResultsStore
    config : sim.campaign.CampaignConfig
    timings : dict, optional
        Run figures shown in the report.
    """
    from porpoise.sim.store import code_version

    attrs = config.to_attrs()
    steps = config.step_cases()
    # With an ablation the main figures show its first step (the rig with lift-off).
    an = analyse_store(store.path, [c.key for c in next(iter(steps.values()))], attrs)
    figures: dict = {}
    _linear_study(an, config, store.out_dir / "linear_study", figures)
    figures |= write_all(an, store.out_dir / "figures")
    sections = _sensitivity(an, config, store.out_dir / "figures", figures)
    if config.ablation:
        sections.insert(0, _ablation(store, steps, attrs, store.out_dir / "figures", figures))
    from porpoise.sim.campaign_run import campaign_keys

    keep = campaign_keys(config, store)
    store.consolidate(attrs, keep_keys=keep, extra=lambda f: write_derived(f, an))
    summary = _write_summary_csv(store.out_dir / "summary.csv", an)
    report = write_report(
        an,
        figures,
        store.out_dir / "report.html",
        code_version=code_version(),
        timings=timings,
        sections=sections,
    )
    return CampaignOutputs(analysis=an, report=report, summary_csv=summary, figures=figures)
