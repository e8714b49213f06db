"""The assumption ablation's part of a campaign report: the ladder, its CSV files and figures.

The ladder itself (matching the steps' cases, contributions and shares) is
:func:`porpoise.postproc.analysis.build_ladder`; here each step is analysed from the store,
the ladder written as ``ablation_harmonic.csv`` / ``ablation_random.csv``, drawn, and told
in sentences for the report.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from porpoise.sim import CampaignConfig, ResultsStore

from ..analysis import (
    AblationLadder,
    branch_label,
    build_ladder,
    ladder_sentences,
    models_verdict,
    step_label,
    step_sentences,
)
from ..figures import (
    ablation_amplitude_figure,
    ablation_band_figure,
    ablation_share_figure,
    save_figure,
)
from .campaign_store import analyse_cases
from .report_content import Column, FigureBlock, Paragraph, Section, TableBlock

__all__ = ["ablation_section", "write_ladder_csv"]


def ablation_section(
    store: ResultsStore, config: CampaignConfig, fig_dir: Path, started=None
) -> tuple[Section, list[str]]:
    """The assumption ladder (or the campaign's models): each step analysed against the
    linear model, then stacked.

    Writes the ladder's CSV files and figures into ``fig_dir`` and returns the report
    section (the steps, each step's largest change, the cases that change most, figures)
    and, for a campaign of several models, the sentences its verdict gains
    (:func:`models_verdict`). ``started``: the steps' analyses if the caller has started them
    (step name -> :class:`~.campaign_store.StartedAnalysis`), so no ride is read twice.
    """
    started = started or {}
    analyses = [
        (
            step,
            started[step].result()
            if step in started
            else analyse_cases(store, cases, config.postproc),
        )
        for step, cases in config.step_cases().items()
    ]
    ladder = build_ladder(analyses)
    verdict = models_verdict(ladder) if config.models else []
    csvs = tuple(write_ladder_csv(ladder, fig_dir))
    harmonic_csv = tuple(p for p in csvs if p.name == "ablation_harmonic.csv")
    random_csv = tuple(p for p in csvs if p.name == "ablation_random.csv")
    figures = []
    for name in analyses[0][1].vehicles:
        if ladder.harmonic is not None:
            figures.append(
                FigureBlock.of(
                    f"Ablation: pitch amplitude per step ({name}).",
                    save_figure(
                        ablation_amplitude_figure(ladder, name),
                        fig_dir / f"ablation_amplitude_{name}",
                    ),
                    data=harmonic_csv,
                )
            )
            figures.append(
                FigureBlock.of(
                    f"Ablation: contribution of each step ({name}).",
                    save_figure(
                        ablation_share_figure(ladder, name), fig_dir / f"ablation_share_{name}"
                    ),
                    data=harmonic_csv,
                )
            )
        if any(r.vehicle == name for r in ladder.random):
            figures.append(
                FigureBlock.of(
                    f"Ablation: third-octave RMS per step ({name}).",
                    save_figure(
                        ablation_band_figure(ladder, name), fig_dir / f"ablation_bands_{name}"
                    ),
                    data=random_csv,
                )
            )
    blocks: list = [Paragraph("Steps: " + " → ".join(step_label(s) for s in ladder.steps) + ".")]
    h = ladder.harmonic
    if h is not None:
        change = h.contribution_rad
        several = len(set(h.vehicle)) > 1  # then each ride's vehicle is named
        who = (Column("vehicle", "text"),) if several else ()
        rows = []
        for j, name in enumerate(ladder.steps[1:]):
            i = int(np.argmax(np.abs(change[:, j])))
            if change[i, j] == 0.0:  # no ride changes: no "where" (it named the first ride)
                rows.append((step_label(name), 0.0, *((None,) * (len(who) + 6))))
                continue
            rows.append(
                (
                    step_label(name),
                    1e3 * float(abs(change[i, j])),
                    *((h.vehicle[i],) if several else ()),
                    float(h.speed_m_s[i]),
                    float(h.freq_hz[i]),
                    branch_label(h.branch[i], h.start[i]),
                    1e3 * float(h.amplitude_rad[i, j]),
                    1e3 * float(h.amplitude_rad[i, j + 1]),
                    "yes" if h.lifted[i, j] or h.lifted[i, j + 1] else "no",
                )
            )
        blocks.append(
            TableBlock(
                (
                    Column("step", "text"),
                    Column("largest change of a pitch amplitude [mrad]"),
                    *who,
                    Column("at speed [m/s]"),
                    Column("f [Hz]", ".2f"),
                    Column("sweep or start", "text"),
                    Column("before [mrad]", ".2f"),
                    Column("after [mrad]", ".2f"),
                    Column("a tyre off the road", "text"),
                ),
                tuple(rows),
                caption="What each step changes at most, over the harmonic cases, and where "
                "(before: the step before it; a tyre off the road in either).",
            )
        )
        if "unsprung_mass" in ladder.steps:
            blocks.append(
                Paragraph(
                    "unsprung_mass: the axles of an unsprung vehicle are rigid with the body; "
                    "with the file's m, J and centre of gravity kept as totals (models.mjcf) "
                    "they change nothing in bounce and pitch by construction: the step checks "
                    "the model's set-up rather than finding an effect."
                )
            )
    blocks += [Paragraph(t) for t in ladder_sentences(ladder, top=5)]
    if not config.models:  # a models campaign's verdict says it per model
        blocks += [Paragraph(t) for t in step_sentences(ladder)]
    if ladder.random:
        rows = []
        for r in ladder.random:
            q = r.broadband_pitch_rms_rad()
            off = [None, *(float(np.max(o)) for o in r.share_off_ground[1:])]
            for k, name in enumerate(ladder.steps):
                rows.append(
                    (r.vehicle, r.speed_m_s, r.road_label, step_label(name), 1e3 * q[k], off[k])
                )
        blocks.append(
            TableBlock(
                (
                    Column("vehicle", "text"),
                    Column("speed [m/s]"),
                    Column("road", "text"),
                    Column("step", "text"),
                    Column("broadband pitch RMS [mrad]", ".2f"),
                    Column("tyres off the road", "percent"),
                ),
                tuple(rows),
                caption="Random road: broadband pitch RMS and time off the road per step.",
            )
        )
    if h is not None:
        order = np.argsort(-np.abs(h.amplitude_rad[:, -1] - h.amplitude_rad[:, 0]))[:15]
        blocks.append(
            TableBlock(
                (
                    *who,
                    Column("speed [m/s]"),
                    Column("f [Hz]", ".2f"),
                    Column("sweep or start", "text"),
                    *(Column(f"{step_label(s)} [mrad]", ".2f") for s in ladder.steps),
                ),
                tuple(
                    (
                        *((h.vehicle[i],) if several else ()),
                        float(h.speed_m_s[i]),
                        float(h.freq_hz[i]),
                        branch_label(h.branch[i], h.start[i]),
                        *(1e3 * float(x) for x in h.amplitude_rad[i]),
                    )
                    for i in order
                ),
                caption=(
                    f"The {len(order)} harmonic cases whose pitch amplitude changes most "
                    "from the linear model to the last step: the amplitude per step (each "
                    "step's own largest change is in the table above)."
                    if len(order) > 1
                    else "The one harmonic case: its pitch amplitude per step."
                ),
            )
        )
    title = (
        "Models on the same roads: what lift-off changes, what the paper's simplifications cost"
        if config.models
        else "Assumption ablation: which neglected effect causes which difference"
    )
    if verdict:
        blocks[:0] = [Paragraph(t) for t in verdict]
    blocks += figures
    return Section(title, tuple(blocks)), verdict


def write_ladder_csv(ladder: AblationLadder, out_dir: Path) -> list[Path]:
    """The ladder as CSV: harmonic amplitudes per step (with each step's share of the total
    change and its contact geometry's linear ratio, ``HarmonicLadder.geometry_ratio``), random
    band RMS per step."""
    out_dir = Path(out_dir)
    files = []
    h = ladder.harmonic
    if h is not None:
        p = out_dir / "ablation_harmonic.csv"
        with open(p, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(
                [
                    "vehicle",
                    "speed_m_s",
                    "freq_hz",
                    "branch",
                    "start",
                    *[f"amplitude_rad_{s}" for s in ladder.steps],
                    *[f"share_{s}" for s in ladder.steps[1:]],
                    *[f"geometry_ratio_{s}" for s in ladder.steps[1:]],
                    *[f"path_lag_wavelengths_{s}" for s in ladder.steps[1:]],
                ]
            )
            for i in range(len(h.vehicle)):
                w.writerow(
                    [
                        h.vehicle[i],
                        f"{h.speed_m_s[i]:g}",
                        f"{h.freq_hz[i]:.6g}",
                        h.branch[i],
                        h.start[i],
                        *[f"{x:.9g}" for x in h.amplitude_rad[i]],
                        *[f"{x:.6g}" for x in h.share[i]],
                        *[f"{x:.9g}" for x in h.geometry_ratio[i, 1:]],
                        *[f"{x:.4g}" for x in h.path_lag[i, 1:]],
                    ]
                )
        files.append(p)
    if ladder.random:
        p = out_dir / "ablation_random.csv"
        with open(p, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(
                ["vehicle", "speed_m_s", "seed", "step", "quantity", *ladder.random[0].band_labels]
            )
            for r in ladder.random:
                for k, step in enumerate(r.steps):
                    w.writerow(
                        [
                            r.vehicle,
                            f"{r.speed_m_s:g}",
                            r.seed,
                            step,
                            "pitch_rms_rad",
                            *[f"{x:.9g}" for x in r.pitch_rms_rad[k]],
                        ]
                    )
                    w.writerow(
                        [
                            r.vehicle,
                            f"{r.speed_m_s:g}",
                            r.seed,
                            step,
                            "acc_rms_rad_s2",
                            *[f"{x:.9g}" for x in r.acc_rms_rad_s2[k]],
                        ]
                    )
        files.append(p)
    return files
