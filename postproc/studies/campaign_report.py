"""After the rides: derived results into the store, ``summary.csv``, figures and the report.

:func:`report_campaign` takes the expanded campaign (:class:`~porpoise.sim.CampaignConfig`,
its cases and :class:`~porpoise.sim.PostprocSpec`) and its :class:`~porpoise.sim.ResultsStore`:

- analyses the rides against the linear model (:func:`.campaign_store.analyse_cases`; with
  an ablation, the main figures show its first step, the rig with lift-off);
- draws the campaign's figures into ``DIR/figures`` and the linear study (Figs. 2-5) into
  ``DIR/linear_study``, each PNG with its data as CSV; the report shows the paper's figures
  numbered once each, in its order (Figs. 2-8), and porpoise's own figures named beside them;
- adds the lift-off section (:mod:`.nonlinear_section`), with an ablation the ladder
  (:mod:`.ablation_section`), and the sensitivity ranking, each a
  :class:`~.report_content.Section` of paragraphs, tables and figures;
- rewrites ``DIR/results.h5`` with the derived results (:func:`.campaign_store.write_derived`),
  writes ``DIR/summary.csv`` and ``DIR/report.html`` (:mod:`.html_report`).
"""

from __future__ import annotations

import csv
import json
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from porpoise.models import bundled_vehicle_names, load_vehicle
from porpoise.roads import RoadSpectrum
from porpoise.sim import CampaignConfig, ResultsStore, campaign_keys, code_version

from ..analysis import (
    SENSITIVITY_SPEEDS_M_S,
    CampaignAnalysis,
    CaseMetric,
    case_metrics,
    sensitivity_table,
    sensitivity_verdict,
    step_label,
)
from ..figures import (
    amplitude_ratio_map_figure,
    band_speed_figure,
    elasticities_figure,
    liftoff_map_figure,
    pitch_psd_map_figure,
    ranking_figure,
    rendering_with,
    same_road_ratio_figure,
    save_figure,
    sim_amplitude_figure,
)
from .ablation_section import ablation_section
from .campaign_store import analysed_vehicles, start_analysis, write_derived
from .html_report import write_report
from .linear_study import run_linear_study
from .nonlinear_section import nonlinear_section
from .parallel import post_pool
from .preflight import check_postprocessing
from .report_content import Column, FigureBlock, Paragraph, Section, TableBlock, format_number
from .report_tables import model_text, peak_shift_table, random_blocks
from .sensitivity_study import bundled_table, paper_verdict_parts, write_sensitivity_table

__all__ = ["CampaignOutputs", "campaign_figures", "format_summary", "report_campaign"]


@dataclass(frozen=True)
class CampaignOutputs:
    """Paths written and the analysis they came from.

    Attributes
    ----------
    analysis : CampaignAnalysis
    report, summary_csv : Path
    figures : dict of str -> Path
        Caption (with its "Fig. n" label where it has one) -> PNG, in report order.
    sections : tuple of Section
        The campaign's own report sections as data (figures as the paper draws them,
        lift-off, ablation, sensitivity).
    """

    analysis: CampaignAnalysis
    report: Path
    summary_csv: Path
    figures: dict
    sections: tuple = ()


def _road_spectrum(config: CampaignConfig) -> RoadSpectrum:
    """The campaign's random road, or the paper's when it has none."""
    return config.random.spectrum if config.random is not None else RoadSpectrum.paper()


def _write_summary_csv(path: Path, an: CampaignAnalysis) -> Path:
    """One row per case of ``an`` under the header of :meth:`CaseMetric.columns` (the header
    alone for a campaign of onset searches only)."""
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CaseMetric.columns())
        for r in case_metrics(an):
            w.writerow([f"{x:.9g}" if isinstance(x, float) else x for x in r.as_row().values()])
    return path


def format_summary(an: CampaignAnalysis) -> str:
    """The printed summary table: one line per speed and kind (harmonic), per ride (random).

    Columns: how many rides and how many lifted a tyre; for harmonic rides the largest
    |sim/lin - 1| among those that kept both tyres on the road and the smallest sim/lin of
    all; for a random ride its road (seed or profile) and the bands whose interval holds the
    linear value.
    """
    lines = [
        f"{'kind':9s} {'vehicle':8s} {'V [m/s]':>7s} {'road':>12s} {'rides':>5s} "
        f"{'lifted':>6s} {'tyres on: max|sim/lin-1|':>24s} {'all: min sim/lin':>16s} "
        f"{'bands in CI':>11s}"
    ]
    h = an.harmonic
    if h is not None:
        for name in dict.fromkeys(h.vehicle):
            for v in np.unique(h.speed_m_s):
                sel = (np.array(h.vehicle) == name) & (h.speed_m_s == v)
                un = sel & ~h.lifted
                err = np.abs(h.amplitude_ratio[un] - 1.0)
                lines.append(
                    f"{'harmonic':9s} {name:8s} {v:7.3g} {'':>12s} {int(sel.sum()):5d} "
                    f"{int((sel & h.lifted).sum()):6d} "
                    f"{(f'{100 * err.max():.3f} %' if err.size else '-'):>24s} "
                    f"{h.amplitude_ratio[sel].min():16.3f} {'':>11s}"
                )
    for c in sorted(an.random, key=lambda c: (c.vehicle, c.speed_m_s, c.seed)):
        lines.append(
            f"{'random':9s} {c.vehicle:8s} {c.speed_m_s:7.3g} {c.road_label:>12s} "
            f"{1:5d} {int(c.lifted):6d} {'':>24s} {'':>16s} "
            f"{f'{int(c.pitch_within_ci.sum())}/{c.n_compared}':>11s}"
        )
    if len(lines) == 1:  # onset searches only: their table is the report's
        return "no harmonic or random cases to compare (the onset searches: in the report)"
    return "\n".join(lines)


def campaign_figures(an: CampaignAnalysis, out_dir) -> dict[str, list[FigureBlock]]:
    """The cross-validation's figures, drawn into ``out_dir`` (created), in the paper's order.

    Returns ``{"harmonic": [...], "random": [...]}``: per vehicle, Fig. 6 with the named
    MuJoCo amplitude map and lift-off map; Figs. 7-8 with the named PSD map.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    parts: dict[str, list] = {"harmonic": [], "random": []}
    for name in an.vehicles:
        if an.harmonic is not None and name in an.harmonic.vehicle:
            parts["harmonic"] += [
                (
                    6,
                    f"Steady pitch amplitude against input frequency on harmonic roads, one "
                    f"panel per speed, MuJoCo against |T| A ({name}).",
                    f"fig6_amplitude_{name}",
                    sim_amplitude_figure,
                ),
                (
                    None,
                    f"Amplitude map, MuJoCo against the linear model: simulated amplitude / A "
                    f"beside |T| on one colour scale, and their ratio ({name}).",
                    f"amplitude_map_sim_{name}",
                    amplitude_ratio_map_figure,
                ),
                (
                    None,
                    f"Tyre lift-off map: time off the road against speed and frequency, with "
                    f"the linear model's predicted lift-off ({name}).",
                    f"liftoff_map_{name}",
                    liftoff_map_figure,
                ),
            ]
        if any(c.vehicle == name for c in an.random):
            parts["random"] += [
                (
                    7,
                    f"Third-octave RMS of pitch angle against speed, one curve per band, "
                    f"MuJoCo with its {100 * an.confidence:g} % interval against the linear "
                    f"model; time off the road per speed below ({name}).",
                    f"fig7_band_rms_pitch_{name}",
                    partial(band_speed_figure, quantity="pitch"),
                ),
                (
                    8,
                    f"Third-octave RMS of pitch acceleration against speed, as Fig. 7 ({name}).",
                    f"fig8_band_rms_acc_{name}",
                    partial(band_speed_figure, quantity="acc"),
                ),
                (
                    None,
                    f"Pitch PSD over speed and frequency, MuJoCo beside the linear model on "
                    f"one colour scale: the counterpart of Fig. 3 on the rides' road, with each "
                    f"speed's time off the road ({name}).",
                    f"psd_map_sim_{name}",
                    pitch_psd_map_figure,
                ),
                (
                    None,
                    f"Random road: model error alone (simulated / linear on the same road) "
                    f"and with chance (simulated / ensemble), per band and speed ({name}).",
                    f"band_ratio_same_road_{name}",
                    same_road_ratio_figure,
                ),
            ]
    return {
        part: [
            FigureBlock.of(caption, save_figure(draw(an, name), out / stem), number)
            for number, caption, stem, draw in drawn
        ]
        for part, drawn in parts.items()
    }


def _sensitivity_table_block(table, quantity: str) -> TableBlock:
    """The helper table of every bundled vehicle: parameters down, vehicles across, mean and
    largest |E| over the one speed grid."""
    mean, top = table.mean_abs(quantity), table.max_abs(quantity)
    lo, hi = float(table.speed_m_s[0]), float(table.speed_m_s[-1])
    step = float(table.speed_m_s[1] - table.speed_m_s[0]) if table.speed_m_s.size > 1 else 0.0
    what = "peak pitch PSD" if quantity == "peak_psd" else "broadband pitch RMS"
    cols = [Column("parameter", "text")]
    for v in table.vehicles:
        cols += [Column(f"{v} mean", ".2f"), Column(f"{v} max", ".2f")]
    rows = [
        (p, *(x for i in range(len(table.vehicles)) for x in (mean[i, j], top[i, j])))
        for j, p in enumerate(table.parameters)
    ]
    # Each vehicle's coupling coefficient is context, not an elasticity: in the caption.
    coupling = ", ".join(
        f"{v} {format_number(float(c), '.2f')}"
        for v, c in zip(table.vehicles, table.coupling_s, strict=True)
    )
    return TableBlock(
        tuple(cols),
        tuple(rows),
        caption=f"|elasticity| d ln Q / d ln p of the {what}, mean and largest over "
        f"{lo:g}-{hi:g} m/s every {step:g} m/s; the vehicles' coupling coefficient s of eq. "
        f"(7) [1/(m s²)]: {coupling}.",
    )


def _sensitivity_table(vehicles: dict, config: CampaignConfig, map_fn=map):
    """The linear model's parameter elasticities on the campaign's road (issues 5 and 12): the
    campaign's vehicles and every bundled one, on the one speed grid of every sensitivity
    number (:data:`~porpoise.postproc.analysis.SENSITIVITY_SPEEDS_M_S`), not the campaign's
    speeds."""
    if config.postproc.bundled:
        return bundled_table(tuple(vehicles.values()), _road_spectrum(config), map_fn=map_fn)
    return sensitivity_table(
        tuple(vehicles.values()), _road_spectrum(config), SENSITIVITY_SPEEDS_M_S, map_fn=map_fn
    )


def _sensitivity(an: CampaignAnalysis, config: CampaignConfig, fig_dir: Path, table):
    """The report's sections of the sensitivity ``table`` (:func:`_sensitivity_table`)."""
    csvs = tuple(write_sensitivity_table(table, fig_dir))
    sections = [
        Section(
            "Sensitivity: the paper's question for "
            + ("every bundled vehicle" if config.postproc.bundled else "the campaign's vehicles")
            + " (linear model)",
            (
                _sensitivity_table_block(table, "peak_psd"),
                *(Paragraph(t) for t in sensitivity_verdict(table)),
                Paragraph(
                    "cg_position: the CG moved along a fixed wheelbase (per ln a); wheelbase: "
                    "a and b scaled together; pitch_inertia_fixed_frequency: a moved with J "
                    "keeping sqrt((k1 a^2 + k2 b^2) / J); c1+c2: both tyre dampings by one "
                    "factor (the paper's version 5). Data: "
                    + ", ".join(Path(p).name for p in csvs)
                    + "."
                ),
            ),
        )
    ]
    for name in an.vehicles:
        e = table.per_vehicle[table.vehicles.index(name)]
        ranking = e.ranking()
        lo, hi = ranking.speed_range_m_s
        stats, sentences = paper_verdict_parts(e)
        blocks = [
            TableBlock(
                (
                    Column("rank", "int"),
                    Column("parameter", "text"),
                    Column("mean |E|, peak PSD", ".3f"),
                    Column("mean |E|, RMS", ".3f"),
                    Column("RMS rank", "int"),
                    Column("description", "text"),
                ),
                tuple(
                    (
                        i + 1,
                        p.value,
                        float(ranking.mean_abs_peak_psd[i]),
                        float(ranking.mean_abs_broadband_rms[i]),
                        int(ranking.rms_rank[i]),
                        p.description,
                    )
                    for i, p in enumerate(ranking.parameters)
                ),
                caption=f"Mean |elasticity| d ln Q / d ln p over {lo:g}-{hi:g} m/s of the "
                "peak pitch PSD and of the broadband pitch RMS, ranked by the peak PSD.",
            ),
            TableBlock(
                (
                    Column("paper's group", "text"),
                    Column("mean |E|, peak PSD", ".3f"),
                    Column("mean |E|, broadband RMS", ".3f"),
                ),
                tuple((_GROUP_NAMES.get(k, k), peak, rms) for k, (peak, rms) in stats.items()),
                caption="The parameters as the paper varied them (c1 and c2 together).",
            ),
            *(Paragraph(t) for t in sentences),
            FigureBlock.of(
                f"Sensitivity: elasticities against speed ({name}).",
                save_figure(elasticities_figure(e), fig_dir / f"sensitivity_{name}"),
            ),
            FigureBlock.of(
                f"Sensitivity: ranking ({name}).",
                save_figure(ranking_figure(ranking), fig_dir / f"sensitivity_ranking_{name}"),
            ),
        ]
        sections.append(
            Section(f"Sensitivity of the pitch ride ({name}, linear model)", tuple(blocks))
        )
    return sections


_GROUP_NAMES = {
    "J": "J (pitch inertia)",
    "c": "c = c1 + c2 (tyre damping)",
    "m": "m (mass)",
    "s": "s (coupling, eq. 7)",
}


def _linear_study_files(vehicles: list, out_dir: Path, spectrum) -> list[Path]:
    """Run the linear study (:func:`run_linear_study`) and return its files: what a worker of
    the report's pool runs, rendering its own figures, while the report goes on (it needs
    nothing of the rides; in the report's process it ran 2.6x slower than alone, 14 s
    against 5.3 s, contending for the interpreter with the thread writing results.h5)."""
    with rendering_with(None):  # this process renders (a forked worker: not the pool's)
        return list(run_linear_study(vehicles, out_dir, road=spectrum).files)


def _start_linear_study(vehicles: dict, config: CampaignConfig, out_dir: Path, pool):
    """The linear study of the campaign's vehicles (name -> Vehicle, in campaign order),
    started on ``pool``: a future of its files (:func:`_linear_study_files`)."""
    names = set(vehicles)
    vehicles = list(vehicles.values())
    # Figs. 4-5 compare the bundled versions 1-5 with the base vehicle.
    if config.postproc.bundled:
        vehicles += [load_vehicle(n) for n in bundled_vehicle_names() if n not in names]
    return pool.submit(_linear_study_files, vehicles, out_dir, _road_spectrum(config))


def _linear_study(an: CampaignAnalysis, config: CampaignConfig, files: list[Path]) -> list:
    """The paper's section-3 figures (Figs. 2-5) from the linear model, beside the rides
    (``files``: the linear study's, :func:`_start_linear_study`)."""
    spectrum = _road_spectrum(config)
    pngs = {p.name: p for p in files if p.suffix == ".png"}

    def block(text: str, png: str, number: int) -> FigureBlock:
        """The figure with the CSV files written with it (not a folder's stale ones)."""
        return FigureBlock(text, pngs[png], number, FigureBlock.named_after(png, files))

    road = f"G_d(Ω0) = {format_number(spectrum.gd_omega0_m3, 'sci')} m³, w = {spectrum.waviness:g}"
    if config.random is None:
        road = f"the paper's random road {road} (the campaign has none)"
    else:
        road = f"the random road {road}"
    figs = []
    for name in an.vehicles:
        figs.append(
            block(
                f"Amplitude characteristic |T| against speed and frequency, linear model, with "
                f"the pitch resonance and the wheelbase lines f = nV/(a+b) ({name}).",
                f"amplitude_map_{name}.png",
                2,
            )
        )
    for name in an.vehicles:
        figs.append(
            block(
                f"Pitch PSD against speed and frequency on {road}, linear model ({name}).",
                f"pitch_psd_map_{name}.png",
                3,
            )
        )
    # The versions each comparison draws: those among the study's vehicles.
    drawn = set(an.vehicles) | (set(bundled_vehicle_names()) if config.postproc.bundled else set())

    def versions(*numbers: int) -> str:
        have = [n for n in numbers if f"v{n}" in drawn]
        if not have:  # no such figure (left out below)
            return ""
        if len(have) == 1:
            return f"Version {have[0]}"
        if have == list(range(have[0], have[-1] + 1)):
            return f"Versions {have[0]}-{have[-1]}"
        return "Versions " + ", ".join(str(n) for n in have)

    comparisons = (
        (
            f"{versions(1, 2)} against base (coupling coefficient s, Tab. 2): pitch PSD at "
            "each one's resonance against speed, and against frequency at one speed.",
            "comparison_fig4.png",
            4,
        ),
        (f"{versions(3, 4, 5)} against base (mass, pitch inertia, tyre damping, Tab. 3), as "
         "Fig. 4.", "comparison_fig5.png", 5),
    )  # fmt: skip
    # Without the bundled versions (postproc.bundled = false) only what the campaign holds.
    figs += [block(text, png, n) for text, png, n in comparisons if png in pngs]
    return figs


def _paper_figures(
    an: CampaignAnalysis, config: CampaignConfig, drawn: dict, linear_files
) -> Section:
    """Figs. 2-8 in the paper's order, each with porpoise's own figures beside it, and the
    harmonic and random tables (``drawn``: :func:`campaign_figures`; ``linear_files``: the
    linear study's files)."""
    linear = _linear_study(an, config, linear_files)
    subsections = [
        Section(
            "The linear model (Figs. 2-5)",
            (
                Paragraph(
                    "The paper's section 3 from the linear model: its spectral transmittance "
                    "T(jω) = φ/x1 and the pitch PSD on the random road, and the versions of "
                    "Tab. 2-3 against the base vehicle. Maps of several versions share one "
                    "colour scale."
                ),
                *linear,
            ),
        )
    ]
    if drawn["harmonic"]:
        peaks = peak_shift_table(an)
        subsections.append(
            Section(
                "Harmonic roads (Fig. 6)",
                (*drawn["harmonic"][:1], *((peaks,) if peaks else ()), *drawn["harmonic"][1:]),
            )
        )
    if drawn["random"]:
        subsections.append(
            Section("Random road (Figs. 7-8)", (*drawn["random"], *random_blocks(an)))
        )
    section = Section(
        "Figures as the paper draws them",
        (
            Paragraph(
                "Numbered figures are the paper's (Figs. 2-8), in its order; the named ones "
                "are porpoise's own, next to the paper's figure they extend. Each figure's "
                "numbers are in the CSV files named under it, beside its PNG."
            ),
        ),
        tuple(subsections),
    )
    return section


def report_campaign(
    store: ResultsStore,
    config: CampaignConfig,
    *,
    timings: dict | None = None,
    workers: int = 1,
) -> CampaignOutputs:
    """Analyse the stored campaign, write derived results, summary.csv, figures, report.html.

    Parameters
    ----------
    store : ResultsStore
        Holds every case of ``config``.
    config : CampaignConfig
    timings : dict, optional
        Run figures shown in the report.
    workers : int
        Processes that render the figures and run the per-vehicle sensitivity
        (:mod:`porpoise.postproc.studies.parallel`); 1 = all in this process. The outputs do
        not depend on it.

    Raises
    ------
    CampaignConfigError
        If the rides cannot be analysed (:func:`check_postprocessing`, also run before the
        first ride by ``scripts/run_campaign.py``).
    """
    check_postprocessing(config)  # what the analysis needs: refused clearly, not crashed
    with post_pool(workers) as pool:
        return _report(store, config, timings, pool)


#: The files a report wrote into one of its folders, for the next report in that folder.
WRITTEN_MANIFEST = ".report_files.json"
#: A file counts as written by this report if its modification time is at most this much
#: before the report began (the kernel's file clock is coarser than time.time_ns, by a few
#: milliseconds; one folder holds one report at a time, under the folder lock).
_CLOCK_SLACK_NS = 500_000_000


def prune_stale_outputs(folder: Path, since_ns: int) -> list[Path]:
    """Delete what the previous report wrote into ``folder`` and this one did not.

    The files modified since ``since_ns`` (``time.time_ns()`` when this report began) are
    this report's; they become the folder's manifest (:data:`WRITTEN_MANIFEST`). A file the
    previous manifest lists that this report did not write again is a figure or table of a
    campaign that changed (a vehicle, a speed or a section fewer): it is deleted, so the
    folder holds what the page shows. Files no report wrote (a user's own) are never touched.
    Returns the deleted paths.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return []
    manifest = folder / WRITTEN_MANIFEST
    try:
        before = set(json.loads(manifest.read_text()))
    except (FileNotFoundError, ValueError, TypeError):
        before = set()
    now = {
        p.name
        for p in folder.iterdir()
        if p.is_file()
        and p.name != WRITTEN_MANIFEST
        and p.stat().st_mtime_ns >= since_ns - _CLOCK_SLACK_NS
    }
    stale = sorted(folder / name for name in before - now if (folder / name).is_file())
    for p in stale:
        p.unlink()
    manifest.write_text(json.dumps(sorted(now), indent=0) + "\n")
    return stale


def _report(store, config, timings, pool) -> CampaignOutputs:
    began_ns = time.time_ns()
    attrs = config.to_attrs()
    steps = config.step_cases()
    fig_dir = store.out_dir / "figures"
    # The folder's lock first, so that its recovery runs before anything reads the rides.
    with (
        store.locked(),
        ThreadPoolExecutor(1, thread_name_prefix="results.h5") as bg,
        ThreadPoolExecutor(1, thread_name_prefix="sensitivity") as linear_bg,
    ):
        # The linear study (Figs. 2-5) runs on a worker of the pool while the rest goes on,
        # and every step's rides are read and compared there too (the analysis of the paper
        # campaign's 2520 cases took 23 s in this process, its h5py calls queued behind the
        # thread writing results.h5).
        # (its vehicles: the main figures', those of the first step's cases, or the campaign's
        # where it has none: onset searches only)
        linear = _start_linear_study(
            analysed_vehicles(next(iter(steps.values())), config.vehicles), config,
            store.out_dir / "linear_study", pool,
        )  # fmt: skip
        started = {
            step: start_analysis(store, cases, config.postproc, pool, config.vehicles)
            for step, cases in steps.items()
        }
        # With an ablation the main figures show its first step (the rig with lift-off).
        first = next(iter(started.values()))
        # The linear sensitivity table needs nothing of the rides either: its vehicles go to
        # the pool from a thread (which only waits for them) while the figures are drawn
        # here (the --quick report: 1.1 s of it, the pool idle otherwise).
        table = linear_bg.submit(_sensitivity_table, first.vehicles, config, pool.map)
        # results.h5 (every case of the campaign and of its onset searches, then the derived
        # results of ``first``) is written in a thread from the start: copying the cases
        # needs no analysis, and its write to disk (5 s of the paper campaign's 680 MB) runs
        # without the GIL.
        written = bg.submit(
            store.consolidate,
            attrs,
            keep_keys=campaign_keys(config, store),
            extra=lambda f: write_derived(f, first.result()),
        )
        an = first.result()
        drawn = campaign_figures(an, fig_dir)
        sections = []
        lead = ""
        lift, verdict_extra = nonlinear_section(store, config, an, fig_dir)
        if lift is not None:
            sections.append(lift)
        if config.ablation or config.models:
            ablation, ladder = ablation_section(store, config, fig_dir, started=started)
            sections.append(ablation)
            step = config.steps()[0]
            model = model_text(step.mode, step.drive)
            label = step_label(step.name) if step.name else model
            lead = (
                f"The harmonic and random findings are of the campaign's first "
                f"{'step' if config.ablation else 'model'}, {label}"
                + (f" ({model})" if model not in label else "")
                + "; what the others change is in the section "
                + ("'Assumption ablation'" if config.ablation else "'Models on the same roads'")
                + (" and the notes below." if ladder else ".")
            )
            verdict_extra += ladder
        sections += _sensitivity(an, config, fig_dir, table.result())
        summary = _write_summary_csv(store.out_dir / "summary.csv", an)
        sections.insert(0, _paper_figures(an, config, drawn, linear.result()))
        written.result()  # raises what the write raised (a full disk)
    pool.wait()  # the page embeds the PNGs
    # Which code simulated the rides (a resumed folder may hold several versions' rides).
    versions = sum((Counter(s.result().code_versions) for s in started.values()), Counter())
    if versions:
        timings = dict(timings or {}) | {
            "rides simulated by": ", ".join(
                f"porpoise {v} ({n} ride{'s' if n != 1 else ''})"
                for v, n in sorted(versions.items())
            )
        }
    report = write_report(
        an,
        config,
        sections,
        store.out_dir / "report.html",
        code_version=code_version(),
        timings=timings,
        verdict_extra=verdict_extra,
        verdict_lead=lead,
    )
    for folder in (fig_dir, store.out_dir / "linear_study"):
        prune_stale_outputs(folder, began_ns)
    figures = {
        (f"{f.label}: " if f.label else "") + f.caption: f.path
        for s in sections
        for f in s.figures()
    }
    return CampaignOutputs(
        analysis=an, report=report, summary_csv=summary, figures=figures, sections=tuple(sections)
    )
