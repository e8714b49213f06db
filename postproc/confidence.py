"""Statistical confidence of band RMS values estimated from a finite random record.

A band-limited Gaussian record of bandwidth B [Hz] and length T [s] gives a mean-square
estimate with about nu = 2 B T statistical degrees of freedom; nu * (estimate / true) then
follows a chi-square distribution with nu degrees of freedom (Bendat & Piersol, *Random Data*,
4th ed., sec. 8.2 and 8.5.4). The normalised random error of the mean square is
1/sqrt(B T), of the RMS about half of that.

This is what decides whether the paper's 150 s records are long enough: in a low
third-octave band (0.5 Hz, B = 0.116 Hz) 150 s give nu = 35 and a 90 % interval of the RMS
from -16 % to +25 % of the estimate; in the 20 Hz band (B = 4.6 Hz) nu = 1385 and -3 % to +3 %.
A +-10 % RMS interval at 90 % confidence needs about 590 s in the 0.5 Hz band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

__all__ = ["BandConfidence", "band_rms_confidence", "record_length_for_rms_error_s"]


@dataclass(frozen=True)
class BandConfidence:
    """Confidence interval of band RMS values.

    Attributes
    ----------
    dof : (n_bands,) ndarray
        Degrees of freedom 2 B T.
    lower, upper : (n_bands,) ndarray
        Interval bounds of the true RMS given the estimate, same units as the estimate.
    confidence : float
        Two-sided confidence level.
    """

    dof: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    confidence: float

    def contains(self, value) -> np.ndarray:
        """Whether ``value`` (e.g. the linear model's band RMS) lies in each interval."""
        v = np.asarray(value, dtype=float)
        return (v >= self.lower) & (v <= self.upper)


def band_rms_confidence(rms, bandwidth_hz, record_s: float, confidence: float = 0.90):
    """Two-sided chi-square interval of the true band RMS around estimates ``rms``.

    Parameters
    ----------
    rms : (n_bands,) array_like
        Band RMS estimated from the record.
    bandwidth_hz : (n_bands,) array_like
        Band widths B [Hz] (upper minus lower edge).
    record_s : float
        Record length T used for the estimate [s], > 0.
    confidence : float
        Two-sided level in (0, 1).
    """
    if not record_s > 0.0:
        raise ValueError(f"record_s = {record_s!r} is out of range; allowed: > 0 s")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r} is out of range; allowed: 0 < c < 1")
    rms = np.asarray(rms, dtype=float)
    dof = 2.0 * np.asarray(bandwidth_hz, dtype=float) * record_s
    alpha = 1.0 - confidence
    lo = rms * np.sqrt(dof / stats.chi2.ppf(1.0 - alpha / 2.0, dof))
    hi = rms * np.sqrt(dof / stats.chi2.ppf(alpha / 2.0, dof))
    return BandConfidence(dof=dof, lower=lo, upper=hi, confidence=confidence)


def record_length_for_rms_error_s(bandwidth_hz, rms_error: float = 0.10, confidence=0.90):
    """Record length [s] for which the RMS interval half-width is ``rms_error`` (relative).

    Uses the normal approximation of the chi-square interval: half-width of the RMS about
    z / sqrt(2 nu) with nu = 2 B T, so T = (z / rms_error)**2 / (4 B).
    """
    z = stats.norm.ppf(0.5 + confidence / 2.0)
    return (z / rms_error) ** 2 / (4.0 * np.asarray(bandwidth_hz, dtype=float))
