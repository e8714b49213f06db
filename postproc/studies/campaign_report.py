"""After the rides: derived results into the store, ``summary.csv``, figures and the report.

:func:`report_campaign` takes the expanded campaign (:class:`~porpoise.sim.CampaignConfig`,
its cases and :class:`~porpoise.sim.PostprocSpec`) and its :class:`~porpoise.sim.ResultsStore`:

- analyses the rides against the linear model (:func:`.campaign_store.analyse_cases`; with
  an ablation, the main figures show its first step, the rig with lift-off);
- draws the campaign's figures into ``DIR/figures`` and the linear study (Figs. 2-5) into
  ``DIR/linear_study``, each PNG with its data as CSV;
- adds the sensitivity ranking and, with an ablation, the ladder (:mod:`.ablation_section`);
- rewrites ``DIR/results.h5`` with the derived results (:func:`.campaign_store.write_derived`),
  writes ``DIR/summary.csv`` and ``DIR/report.html`` (:mod:`.html_report`).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from porpoise.models import bundled_vehicle_names, load_vehicle
from porpoise.roads import RoadSpectrum
from porpoise.sim import CampaignConfig, ResultsStore, campaign_keys, code_version

from ..analysis import CampaignAnalysis, case_metrics, sensitivity_verdict
from ..figures import (
    amplitude_ratio_map_figure,
    band_rms_figure,
    elasticities_figure,
    liftoff_map_figure,
    pitch_psd_figure,
    ranking_figure,
    same_road_ratio_figure,
    save_figure,
    sim_amplitude_figure,
)
from .ablation_section import ablation_section
from .campaign_store import analyse_cases, write_derived
from .html_report import write_report
from .linear_study import run_linear_study
from .nonlinear_section import nonlinear_section
from .sensitivity_study import bundled_table, paper_verdict, write_sensitivity_table

__all__ = ["CampaignOutputs", "campaign_figures", "format_summary", "report_campaign"]


@dataclass(frozen=True)
class CampaignOutputs:
    """Paths written and the analysis they came from.

    Attributes
    ----------
    analysis : CampaignAnalysis
    report, summary_csv : Path
    figures : dict of str -> Path
        Caption -> PNG, in report order.
    """

    analysis: CampaignAnalysis
    report: Path
    summary_csv: Path
    figures: dict


def _road_spectrum(config: CampaignConfig) -> RoadSpectrum:
    """The campaign's random road, or the paper's when it has none."""
    return config.random.spectrum if config.random is not None else RoadSpectrum.paper()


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
            f"{f'{int(c.pitch_within_ci.sum())}/{c.n_compared}':>11s}"
        )
    return "\n".join(lines)


def campaign_figures(an: CampaignAnalysis, out_dir) -> dict[str, Path]:
    """Every figure of the cross-validation into ``out_dir`` (created); {caption: PNG path}."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    drawn = []
    for name in an.vehicles:
        if an.harmonic is not None and name in an.harmonic.vehicle:
            drawn += [
                (
                    f"Fig. 6 — pitch amplitude on harmonic roads ({name})",
                    f"fig6_amplitude_{name}",
                    sim_amplitude_figure,
                ),
                (
                    f"Fig. 2 — amplitude maps, simulation and linear ({name})",
                    f"fig2_amplitude_map_{name}",
                    amplitude_ratio_map_figure,
                ),
                (f"Tyre lift-off map ({name})", f"liftoff_map_{name}", liftoff_map_figure),
            ]
        if any(c.vehicle == name for c in an.random):
            drawn += [
                (
                    f"Fig. 7 — third-octave RMS pitch angle ({name})",
                    f"fig7_band_rms_pitch_{name}",
                    partial(band_rms_figure, quantity="pitch"),
                ),
                (
                    f"Fig. 8 — third-octave RMS pitch acceleration ({name})",
                    f"fig8_band_rms_acc_{name}",
                    partial(band_rms_figure, quantity="acc"),
                ),
                (
                    f"Fig. 3 — pitch PSD on the random road ({name})",
                    f"fig3_pitch_psd_{name}",
                    pitch_psd_figure,
                ),
                (
                    f"Random road: model error alone (simulated / linear on the same road) "
                    f"and with chance (simulated / ensemble), per band and speed ({name})",
                    f"band_ratio_same_road_{name}",
                    same_road_ratio_figure,
                ),
            ]
    return {caption: save_figure(draw(an, name), out / stem)[0] for caption, stem, draw in drawn}


def _sensitivity(
    an: CampaignAnalysis, config: CampaignConfig, fig_dir: Path, figures: dict
) -> list[tuple[str, str]]:
    """The linear model's parameter elasticities on the campaign's road (issues 5 and 12): the
    campaign's vehicles and every bundled one, on the one speed grid of every sensitivity
    number (:data:`~porpoise.postproc.analysis.SENSITIVITY_SPEEDS_M_S`), not the campaign's
    speeds."""
    table = bundled_table(tuple(an.vehicles.values()), _road_spectrum(config))
    write_sensitivity_table(table, fig_dir)
    sections = [
        (
            "Sensitivity: the paper's question for every bundled vehicle (linear model)",
            table.format()
            + "\n\n"
            + "\n".join(sensitivity_verdict(table))
            + "\n\ncg_position: the CG moved along a fixed wheelbase (per ln a); wheelbase: a "
            "and b scaled together; pitch_inertia_fixed_frequency: a moved with J keeping "
            "sqrt((k1 a^2 + k2 b^2) / J); c1+c2: both tyre dampings by one factor (the "
            "paper's version 5). Data: sensitivity_table.csv, sensitivity_table_rms.csv.",
        )
    ]
    for name in an.vehicles:
        e = table.per_vehicle[table.vehicles.index(name)]
        ranking = e.ranking()
        figures[f"Sensitivity: elasticities against speed ({name})"] = save_figure(
            elasticities_figure(e), fig_dir / f"sensitivity_{name}"
        )[0]
        figures[f"Sensitivity: ranking ({name})"] = save_figure(
            ranking_figure(ranking), fig_dir / f"sensitivity_ranking_{name}"
        )[0]
        sections.append(
            (
                f"Sensitivity of the pitch ride ({name}, linear model)",
                ranking.format() + "\n\n" + paper_verdict(e),
            )
        )
    return sections


def _linear_study(
    an: CampaignAnalysis, config: CampaignConfig, out_dir: Path, figures: dict
) -> None:
    """The paper's section-3 figures (Figs. 2-5) from the linear model, beside the rides."""
    spectrum = _road_spectrum(config)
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


def report_campaign(
    store: ResultsStore, config: CampaignConfig, *, timings: dict | None = None
) -> CampaignOutputs:
    """Analyse the stored campaign, write derived results, summary.csv, figures, report.html.

    Parameters
    ----------
    store : ResultsStore
        Holds every case of ``config``.
    config : CampaignConfig
    timings : dict, optional
        Run figures shown in the report.
    """
    attrs = config.to_attrs()
    # With an ablation the main figures show its first step (the rig with lift-off).
    first_step = next(iter(config.step_cases().values()))
    an = analyse_cases(store, first_step, config.postproc)
    figures: dict = {}
    _linear_study(an, config, store.out_dir / "linear_study", figures)
    figures |= campaign_figures(an, store.out_dir / "figures")
    sections = _sensitivity(an, config, store.out_dir / "figures", figures)
    lift = nonlinear_section(store, config, an, store.out_dir / "figures", figures)
    if lift is not None:
        sections.insert(0, lift)
    verdict_extra: list[str] = []
    if config.ablation or config.models:
        title, text, verdict_extra = ablation_section(
            store, config, store.out_dir / "figures", figures
        )
        sections.insert(0, (title, text))
    # The expanded cases and the stored rides of the campaign's onset searches.
    keep = campaign_keys(config, store)
    store.consolidate(attrs, keep_keys=keep, extra=lambda f: write_derived(f, an))
    summary = _write_summary_csv(store.out_dir / "summary.csv", an)
    report = write_report(
        an,
        config,
        figures,
        store.out_dir / "report.html",
        code_version=code_version(),
        timings=timings,
        sections=sections,
        verdict_extra=verdict_extra,
    )
    return CampaignOutputs(analysis=an, report=report, summary_csv=summary, figures=figures)
