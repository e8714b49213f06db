"""What it means: analysis, figures, and the studies and reports built from them.

Three rooms, each with its face (its ``__init__``), data flowing one way:

- :mod:`porpoise.postproc.analysis` -- data in, data objects out: steady-state fits,
  third-octave band RMS, confidence, the linear model's predictions and lift-off onset, the
  cross-validation of a campaign, metrics, the ablation ladder, elasticities. Imports only
  :mod:`porpoise.models` and :mod:`porpoise.roads`. Its whole face is re-exported here.
- :mod:`porpoise.postproc.figures` -- analysis data objects in, matplotlib
  :class:`~matplotlib.figure.Figure` out, with the numbers drawn as CSV tables
  (:class:`~porpoise.postproc.figures.DataFigure`); no pyplot, no backend selection.
- :mod:`porpoise.postproc.studies` -- the orchestration: the campaign report (reads the
  results store, writes derived results, ``summary.csv``, figures and ``report.html``), the
  linear study, the sensitivity study with its MuJoCo check. The only room that imports
  :mod:`porpoise.sim`.

``import porpoise.postproc`` imports neither matplotlib nor :mod:`porpoise.sim`; import the
figures and studies rooms by name. tests/test_postproc_layout.py enforces the rooms' imports.
"""

from . import analysis
from .analysis import *  # noqa: F403 - the analysis face is this package's face

__all__ = list(analysis.__all__)
