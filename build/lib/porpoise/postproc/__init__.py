"""What it means: amplitude fits, PSDs, third-octave RMS, lift-off, comparison, reports.

- :mod:`postproc.steady_state`: :func:`fit_steady_sine` (steady-state amplitude and phase at
  a known frequency after the transient) -> :class:`SineFit`; :func:`settling_time_s`.
- :mod:`postproc.third_octave`: IEC 61260-1 base-10 bands :class:`ThirdOctaveBands`;
  band RMS from a PSD grid, a PSD function or a time series.
- :mod:`postproc.linear_prediction`: the linear model's pitch angle/acceleration PSDs on a
  road spectrum, their band RMS, gain and PSD maps, peak tables.
- :mod:`postproc.confidence`: chi-square confidence of band RMS from a finite record.
- :mod:`postproc.liftoff`: the linear model's predicted lift-off onset.
- :mod:`postproc.ride_summary`: the one-line summary of a ride.
- :mod:`postproc.linear_study`, :mod:`postproc.linear_figures`: the paper's section-3 study.
- :mod:`postproc.campaign_analysis` (:func:`analyse_store` -> :class:`CampaignAnalysis`),
  :mod:`postproc.metrics`, :mod:`postproc.campaign_figures`, :mod:`postproc.report`,
  :mod:`postproc.campaign_report`: the cross-validation of a campaign and its report.
"""

from .confidence import BandConfidence, band_dof, band_rms_confidence
from .liftoff import linear_force_ratio, linear_onset_amplitude_m
from .linear_prediction import (
    BandPrediction,
    FrequencySpeedMap,
    PeakTable,
    amplitude_map,
    peak_table,
    pitch_acceleration_psd,
    pitch_psd,
    pitch_psd_map,
    predict_band_rms,
)
from .ride_summary import RideSummary, summarize_ride
from .steady_state import SineFit, SteadyStateError, fit_steady_sine, settling_time_s
from .third_octave import (
    ThirdOctaveBands,
    band_rms_from_function,
    band_rms_from_psd,
    band_rms_from_signal,
)

__all__ = [
    "BandConfidence",
    "BandPrediction",
    "FrequencySpeedMap",
    "PeakTable",
    "RideSummary",
    "SineFit",
    "SteadyStateError",
    "ThirdOctaveBands",
    "amplitude_map",
    "band_dof",
    "band_rms_confidence",
    "band_rms_from_function",
    "band_rms_from_psd",
    "band_rms_from_signal",
    "fit_steady_sine",
    "linear_force_ratio",
    "linear_onset_amplitude_m",
    "peak_table",
    "pitch_acceleration_psd",
    "pitch_psd",
    "pitch_psd_map",
    "predict_band_rms",
    "settling_time_s",
    "summarize_ride",
]
