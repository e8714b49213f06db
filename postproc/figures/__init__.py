"""Figures: analysis data objects in, matplotlib figures with their numbers out.

Every figure function takes data objects of :mod:`porpoise.postproc.analysis` and returns a
:class:`DataFigure`: a :class:`matplotlib.figure.Figure` (built directly, no pyplot state, no
backend selection) and the :class:`Table` of each set of numbers it draws.
:func:`save_figure` writes ``<stem>.png`` and the tables as CSV beside it. Only
:mod:`porpoise.models`, the analysis face and matplotlib are imported
(tests/test_postproc_layout.py).

Figures and their data (:mod:`~postproc.figures._files`)
========================================================
- :class:`DataFigure`, :class:`Table`; :func:`save_figure`, :func:`write_table`;
  :func:`panel_grid` (panels in rows of four); :func:`wheelbase_lines` (f = nV/(a+b) on a
  map, named zeros or filter); :func:`rendering_with` (PNG rendering handed to a pool of
  workers) and :func:`render_png` (one pickled figure rendered to its PNG in a worker).

The linear study, Figs. 2-5 (:mod:`~postproc.figures.linear`)
=============================================================
- :func:`amplitude_map_figure` (Fig. 2), :func:`psd_map_figure` (Fig. 3), each with a
  colour scale that several vehicles can share; :func:`amplitude_curves_figure`,
  :func:`comparison_figure` (Figs. 4-5).

A campaign against the linear model (:mod:`~postproc.figures.campaign`)
=======================================================================
- :func:`sim_amplitude_figure` (Fig. 6), :func:`band_speed_figure` (Figs. 7-8: band RMS
  against speed, one curve per band, tagged by time off the road); porpoise's own:
  :func:`amplitude_ratio_map_figure` (MuJoCo amplitude map beside |T|, after Fig. 2),
  :func:`pitch_psd_map_figure` (MuJoCo PSD over speed and frequency, after Fig. 3),
  :func:`liftoff_map_figure` (with the linear onset outlined on the rides' grid),
  :func:`time_history_figure` (selected rides), :func:`onset_map_figure` (the lift-off
  onset, linear and simulated).

Model error and chance on the random road (:mod:`~postproc.figures.same_road`)
==============================================================================
- :func:`same_road_ratio_figure` -- simulated over same-road and over ensemble linear band
  RMS, band x speed.

The assumption ablation (:mod:`~postproc.figures.ablation`)
===========================================================
- :func:`ablation_amplitude_figure`, :func:`ablation_share_figure`,
  :func:`ablation_band_figure`.

Sensitivity (:mod:`~postproc.figures.sensitivity`)
==================================================
- :func:`elasticities_figure`, :func:`ranking_figure`, :func:`ranking_table`.
"""

from ._files import (
    DataFigure,
    Table,
    panel_grid,
    render_png,
    rendering_with,
    save_figure,
    wheelbase_lines,
    write_table,
)
from .ablation import ablation_amplitude_figure, ablation_band_figure, ablation_share_figure
from .campaign import (
    amplitude_ratio_map_figure,
    band_speed_figure,
    liftoff_map_figure,
    onset_map_figure,
    pitch_psd_map_figure,
    sim_amplitude_figure,
    time_history_figure,
)
from .linear import (
    amplitude_curves_figure,
    amplitude_map_figure,
    comparison_figure,
    psd_map_figure,
)
from .same_road import same_road_ratio_figure
from .sensitivity import elasticities_figure, ranking_figure, ranking_table

__all__ = [
    "DataFigure",
    "Table",
    "ablation_amplitude_figure",
    "ablation_band_figure",
    "ablation_share_figure",
    "sim_amplitude_figure",
    "amplitude_curves_figure",
    "amplitude_map_figure",
    "amplitude_ratio_map_figure",
    "band_speed_figure",
    "comparison_figure",
    "elasticities_figure",
    "liftoff_map_figure",
    "onset_map_figure",
    "panel_grid",
    "pitch_psd_map_figure",
    "psd_map_figure",
    "ranking_figure",
    "ranking_table",
    "same_road_ratio_figure",
    "render_png",
    "rendering_with",
    "save_figure",
    "time_history_figure",
    "wheelbase_lines",
    "write_table",
]
