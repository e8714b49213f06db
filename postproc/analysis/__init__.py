"""Analysis: what the rides and the linear model mean, as data objects.

Every function here takes arrays and typed values (vehicles, roads, bands, confidence levels)
and returns data objects; nothing reads or writes files, runs a ride or draws. Only
:mod:`porpoise.models`, :mod:`porpoise.roads`, numpy and scipy are imported
(tests/test_postproc_layout.py).

Steady state (:mod:`~postproc.analysis.steady_state`)
=====================================================
- :func:`fit_steady_sine` -- steady-state amplitude and phase at a known frequency after the
  transient -> :class:`SineFit`; :class:`SteadyStateError` when it has not converged.
- :func:`settling_time_s` -- transient to drop: input periods and slowest time constants.

Third-octave bands and confidence (:mod:`~postproc.analysis.third_octave`, ``confidence``)
==========================================================================================
- :class:`ThirdOctaveBands` -- IEC 61260-1 base-10 bands.
- :func:`band_rms_from_psd`, :func:`band_rms_from_function`, :func:`band_rms_from_signal` --
  band RMS of a PSD grid, a PSD function or a time series (exact Parseval).
- :func:`band_dof`, :func:`band_rms_confidence` -> :class:`BandConfidence`,
  :func:`record_length_for_rms_error_s` -- chi-square confidence of band RMS values.
- :class:`BandEstimator` (:class:`Taper`: Hann, Tukey, multitaper), :data:`CAMPAIGN_ESTIMATOR`
  -- tapered-periodogram band estimates, their degrees of freedom and exact expectation
  (:mod:`~postproc.analysis.band_estimator`).

The linear model's predictions (:mod:`~postproc.analysis.linear_prediction`)
============================================================================
- :func:`pitch_psd`, :func:`pitch_acceleration_psd` -- eq. (6) on a road spectrum.
- :func:`predict_band_rms` -> :class:`BandPrediction`; :func:`amplitude_map`,
  :func:`pitch_psd_map` -> :class:`FrequencySpeedMap`; :func:`peak_table` ->
  :class:`PeakTable`.
- :func:`geometry_ratio` -- what a model's contact geometry (rigid discs filtering a sine
  road, tyre forces along the road normal) changes of the linear amplitude.
- :func:`wheelbase_residual`, :func:`wheelbase_zeros_are_exact` -- are the lines
  f = nV/(a+b) zeros of |T| or only a filter (:data:`WHEELBASE_ZERO_RESIDUAL`)?
- :func:`same_road_response` -> :class:`SameRoadResponse` -- the linear pitch response to the
  very road a ride saw (:mod:`~postproc.analysis.same_road`).

One ride (:mod:`~postproc.analysis.ride_summary`)
=================================================
- :func:`summarize_ride` -> :class:`RideSummary` -- pitch RMS, steady amplitude, time off the
  ground.

Cross-validation of a campaign (:mod:`~postproc.analysis.cross_validation`, ``metrics``)
========================================================================================
- :func:`compare_harmonic` -> one-row :class:`HarmonicTable` (:meth:`HarmonicTable.concatenate`
  stacks them); :func:`compare_random` -> :class:`RandomCase`; both take a
  :class:`LiftOffRecord` of the ride. :func:`path_deviation_m` is a travelling ride's distance
  from the constant-speed path its road is fed along, judged against :data:`PATH_LAG_LIMIT`.
- :class:`CampaignAnalysis` -- the campaign's cases together; :meth:`~CampaignAnalysis.peak_shift`
  -> :class:`PeakShift`; :func:`branch_label` names a ride's sweep or start in tables.
- :func:`case_metrics` -> :class:`CaseMetric` (the rows of ``summary.csv``),
  :func:`overall_metrics` -> :class:`OverallMetrics`, :func:`verdict`;
  :func:`verdict_findings` -> :class:`Finding` (each sentence marked "holds", "fails" or
  "note"); :data:`AMPLITUDE_RTOL`, :data:`COVERAGE_SLACK`.

Nonlinear steady states (:mod:`~postproc.analysis.branches`)
============================================================
- :func:`stroboscopic_spread` -- once-per-period samples: is the response periodic?
- :class:`SteadyState`, :func:`states_differ` -- two rides of one input on different
  branches; :func:`coexistence` -> :class:`Coexistence` (intervals and sweep jumps);
  :data:`PERIODIC_SPREAD`, :data:`BRANCH_PITCH_RTOL`, :data:`BRANCH_BOUNCE_RTOL`,
  :data:`BRANCH_SHARE_ATOL`.

Lift-off onset (:mod:`~postproc.analysis.onset`)
================================================
- :func:`critical_amplitude_map` -> :class:`FrequencySpeedMap` of A_crit(f, V);
  :class:`OnsetPoint` (a bisection search's result), :func:`onset_agreement`,
  :func:`onset_sentence` (the verdict's, per start).

Assumption ablation (:mod:`~postproc.analysis.ablation`)
========================================================
- :func:`build_ladder` -> :class:`AblationLadder` (:class:`HarmonicLadder`,
  :class:`RandomLadder`); :func:`ladder_sentences`, :func:`models_verdict`,
  :func:`step_sentences`;
  :func:`step_label`, :data:`STEP_LABELS`.

Sensitivity (:mod:`~postproc.analysis.sensitivity`)
===================================================
- :func:`elasticities` -> :class:`Elasticities` (:meth:`~Elasticities.ranking` ->
  :class:`Ranking`) for each :class:`Parameter` (single parameters and the geometric
  families CG position, wheelbase, a at fixed pitch frequency); :func:`speed_elasticity`.
- :func:`sensitivity_table` -> :class:`SensitivityTable` (vehicles x :data:`TABLE_ROWS`, on
  the one speed grid :data:`SENSITIVITY_SPEEDS_M_S`), :func:`sensitivity_verdict`.
- :func:`ride_quantities` -> :class:`RideQuantities`, :func:`central_elasticity`,
  :func:`perturbed`, :func:`coupling_family`, :func:`coupling_scale`,
  :data:`DEFAULT_LOG_STEP`.
"""

from .ablation import (
    STEP_LABELS,
    AblationLadder,
    HarmonicLadder,
    RandomLadder,
    build_ladder,
    ladder_sentences,
    models_verdict,
    step_label,
    step_sentences,
)
from .band_estimator import CAMPAIGN_ESTIMATOR, BandEstimator, Taper
from .branches import (
    BRANCH_BOUNCE_RTOL,
    BRANCH_PITCH_RTOL,
    BRANCH_SHARE_ATOL,
    PERIODIC_SPREAD,
    Coexistence,
    SteadyState,
    coexistence,
    states_differ,
    stroboscopic_spread,
)
from .confidence import (
    BandConfidence,
    band_dof,
    band_rms_confidence,
    record_length_for_rms_error_s,
)
from .cross_validation import (
    AMPLITUDE_RTOL,
    PATH_LAG_LIMIT,
    CampaignAnalysis,
    HarmonicTable,
    LiftOffRecord,
    PeakShift,
    RandomCase,
    branch_label,
    compare_harmonic,
    compare_random,
    path_deviation_m,
)
from .linear_prediction import (
    WHEELBASE_ZERO_RESIDUAL,
    BandPrediction,
    FrequencySpeedMap,
    PeakTable,
    amplitude_map,
    geometry_ratio,
    peak_table,
    pitch_acceleration_psd,
    pitch_psd,
    pitch_psd_map,
    predict_band_rms,
    wheelbase_residual,
    wheelbase_zeros_are_exact,
)
from .metrics import (
    COVERAGE_SLACK,
    CaseMetric,
    Finding,
    OverallMetrics,
    case_metrics,
    overall_metrics,
    verdict,
    verdict_findings,
)
from .onset import OnsetPoint, critical_amplitude_map, onset_agreement, onset_sentence
from .ride_summary import RideSummary, summarize_ride
from .same_road import SameRoadResponse, same_road_response
from .sensitivity import (
    DEFAULT_LOG_STEP,
    SENSITIVITY_SPEEDS_M_S,
    TABLE_ROWS,
    Elasticities,
    Parameter,
    Ranking,
    RideQuantities,
    SensitivityTable,
    central_elasticity,
    coupling_family,
    coupling_scale,
    elasticities,
    perturbed,
    ride_quantities,
    sensitivity_table,
    sensitivity_verdict,
    speed_elasticity,
)
from .steady_state import SineFit, SteadyStateError, fit_steady_sine, settling_time_s
from .third_octave import (
    ThirdOctaveBands,
    band_rms_from_function,
    band_rms_from_psd,
    band_rms_from_signal,
)

__all__ = [
    "AMPLITUDE_RTOL",
    "COVERAGE_SLACK",
    "BRANCH_BOUNCE_RTOL",
    "BRANCH_PITCH_RTOL",
    "BRANCH_SHARE_ATOL",
    "CAMPAIGN_ESTIMATOR",
    "DEFAULT_LOG_STEP",
    "PERIODIC_SPREAD",
    "SENSITIVITY_SPEEDS_M_S",
    "STEP_LABELS",
    "WHEELBASE_ZERO_RESIDUAL",
    "TABLE_ROWS",
    "AblationLadder",
    "BandConfidence",
    "BandEstimator",
    "BandPrediction",
    "CampaignAnalysis",
    "CaseMetric",
    "Coexistence",
    "Elasticities",
    "Finding",
    "FrequencySpeedMap",
    "HarmonicLadder",
    "HarmonicTable",
    "PATH_LAG_LIMIT",
    "LiftOffRecord",
    "OnsetPoint",
    "OverallMetrics",
    "Parameter",
    "PeakShift",
    "PeakTable",
    "RandomCase",
    "RandomLadder",
    "Ranking",
    "RideQuantities",
    "RideSummary",
    "SameRoadResponse",
    "SensitivityTable",
    "SineFit",
    "SteadyState",
    "SteadyStateError",
    "Taper",
    "ThirdOctaveBands",
    "amplitude_map",
    "band_dof",
    "band_rms_confidence",
    "band_rms_from_function",
    "band_rms_from_psd",
    "band_rms_from_signal",
    "branch_label",
    "build_ladder",
    "case_metrics",
    "central_elasticity",
    "coexistence",
    "compare_harmonic",
    "path_deviation_m",
    "compare_random",
    "coupling_family",
    "coupling_scale",
    "critical_amplitude_map",
    "elasticities",
    "fit_steady_sine",
    "step_sentences",
    "geometry_ratio",
    "ladder_sentences",
    "models_verdict",
    "onset_agreement",
    "onset_sentence",
    "overall_metrics",
    "peak_table",
    "perturbed",
    "pitch_acceleration_psd",
    "pitch_psd",
    "pitch_psd_map",
    "predict_band_rms",
    "record_length_for_rms_error_s",
    "ride_quantities",
    "same_road_response",
    "sensitivity_table",
    "sensitivity_verdict",
    "settling_time_s",
    "speed_elasticity",
    "states_differ",
    "step_label",
    "stroboscopic_spread",
    "summarize_ride",
    "verdict",
    "verdict_findings",
    "wheelbase_residual",
    "wheelbase_zeros_are_exact",
]
