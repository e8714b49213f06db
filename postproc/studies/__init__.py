"""Studies: the orchestration that runs, reads, draws and writes.

The one room of :mod:`porpoise.postproc` that imports :mod:`porpoise.sim`: it reads the
results store, runs the MuJoCo rides of the sensitivity check, and writes files. It takes the
campaign as typed objects (:class:`~porpoise.sim.CampaignConfig`, its
:class:`~porpoise.sim.Case` list and :class:`~porpoise.sim.PostprocSpec`), hands arrays and
typed values to :mod:`porpoise.postproc.analysis`, and the resulting data objects to
:mod:`porpoise.postproc.figures`.

The campaign report (:mod:`~postproc.studies.campaign_report`)
==============================================================
- :func:`report_campaign` -> :class:`CampaignOutputs` -- derived results into
  ``results.h5``, ``summary.csv``, figures, ``report.html``; :func:`format_summary` -- the
  printed summary table; :func:`campaign_figures` -- the cross-validation figures.
- :func:`analyse_cases` -- the stored rides of a list of cases against the linear model ->
  :class:`~porpoise.postproc.analysis.CampaignAnalysis`; :func:`write_derived` -- its
  results into an open results file (:mod:`~postproc.studies.campaign_store`).
- :func:`ablation_section`, :func:`write_ladder_csv` -- the assumption ladder's part
  (:mod:`~postproc.studies.ablation_section`).
- :func:`write_report` -- the self-contained HTML page (:mod:`~postproc.studies.html_report`),
  rendered from sections as data (:mod:`~postproc.studies.report_content`):
  :class:`Section` of :class:`Paragraph`, :class:`TableBlock` (:class:`Column`,
  :class:`Cell`) and :class:`FigureBlock` (numbered as the paper's Figs. 2-8, or named);
  :func:`format_number` -- numbers for people (11 053 kg, 0.042 %, 1.55 × 10⁻⁴). The
  report's tables of an analysis: :mod:`~postproc.studies.report_tables`.
- :func:`check_postprocessing` -- refuses, before the first ride, a campaign whose records
  the report could not analyse (:mod:`~postproc.studies.preflight`).

The linear study, the paper's section 3 (:mod:`~postproc.studies.linear_study`)
===============================================================================
- :func:`run_linear_study` -> :class:`LinearStudyResult` on a :class:`StudyGrid`;
  :func:`format_table`; :data:`COMPARISONS` (Figs. 4-5).

The sensitivity study (:mod:`~postproc.studies.sensitivity_study`, ``sensitivity_sim``)
=======================================================================================
- :func:`run_sensitivity_study` -> :class:`SensitivityStudy`; :func:`paper_verdict` (its
  numbers and sentences: :func:`paper_verdict_parts`),
  :func:`format_simulation`; :data:`SIM_POINTS`; :func:`bundled_table`,
  :func:`write_sensitivity_table` -- every bundled vehicle's table on the one speed grid.
- :func:`simulated_elasticity` -> :class:`SimulatedElasticity` -- the elasticities checked
  by MuJoCo rides on common random numbers.
"""

from .ablation_section import ablation_section, write_ladder_csv
from .campaign_report import CampaignOutputs, campaign_figures, format_summary, report_campaign
from .campaign_store import analyse_cases, write_derived
from .html_report import write_report
from .linear_study import COMPARISONS, LinearStudyResult, StudyGrid, format_table, run_linear_study
from .preflight import check_postprocessing
from .report_content import Cell, Column, FigureBlock, Paragraph, Section, TableBlock, format_number
from .sensitivity_sim import SimulatedElasticity, simulated_elasticity
from .sensitivity_study import (
    SIM_POINTS,
    SensitivityStudy,
    bundled_table,
    format_simulation,
    paper_verdict,
    paper_verdict_parts,
    run_sensitivity_study,
    write_sensitivity_table,
)

__all__ = [
    "COMPARISONS",
    "SIM_POINTS",
    "CampaignOutputs",
    "Cell",
    "Column",
    "FigureBlock",
    "Paragraph",
    "Section",
    "TableBlock",
    "format_number",
    "LinearStudyResult",
    "SensitivityStudy",
    "SimulatedElasticity",
    "StudyGrid",
    "ablation_section",
    "analyse_cases",
    "bundled_table",
    "campaign_figures",
    "check_postprocessing",
    "format_simulation",
    "format_summary",
    "format_table",
    "paper_verdict",
    "paper_verdict_parts",
    "report_campaign",
    "run_linear_study",
    "run_sensitivity_study",
    "simulated_elasticity",
    "write_derived",
    "write_ladder_csv",
    "write_sensitivity_table",
    "write_report",
]
