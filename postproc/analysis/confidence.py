"""Statistical confidence of band RMS values estimated from a finite random record.

A band-limited Gaussian record of bandwidth B [Hz] and length T [s] gives a mean-square
estimate with about nu = 2 B T statistical degrees of freedom; nu * (estimate / true) then
follows a chi-square distribution with nu degrees of freedom (Bendat & Piersol, *Random Data*,
4th ed., sec. 8.2 and 8.5.4). The normalised random error of the mean square is
1/sqrt(B T), of the RMS about half of that.

The 2 B T count holds for a PSD that is flat across the band. Where the PSD varies within the
band -- the pitch PSD has the wheelbase notches f = n V/(a + b), 0.34 Hz apart at 1 m/s, and
the resonance peak -- fewer lines carry the power and the estimate scatters more:
nu = 2 T (int G df)^2 / int G^2 df (Bendat & Piersol, eq. 8.158), which :func:`band_dof`
computes from a PSD on a fine grid. Measured on 20 seeds of the base vehicle at 1 m/s:
the 2 B T interval covered the truth in 74 % of the bands instead of 90 %.

This is what decides whether the paper's 150 s records are long enough: in a low
third-octave band (0.5 Hz, B = 0.116 Hz) 150 s give nu = 35 and a 90 % interval of the RMS
from -16 % to +25 % of the estimate; in the 20 Hz band (B = 4.6 Hz) nu = 1385 and -3 % to +3 %.
A +-10 % RMS interval at 90 % confidence needs about 590 s in the 0.5 Hz band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "BandConfidence",
    "band_dof",
    "band_rms_confidence",
    "record_length_for_rms_error_s",
]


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


def band_dof(freq_hz, psd, lower_hz, upper_hz, record_s: float) -> np.ndarray:
    """Degrees of freedom of band mean squares, nu = 2 T (int G)^2 / int G^2 per band.

    Parameters
    ----------
    freq_hz : (n,) array_like
        Uniform frequency grid [Hz] of ``psd``, finer than the bands.
    psd : (n,) array_like
        One-sided PSD (its shape within each band is what matters, not its unit).
    lower_hz, upper_hz : (n_bands,) array_like
        Band edges [Hz].
    record_s : float
        Record length T [s].

    Returns
    -------
    (n_bands,) ndarray
        nu, at most 2 B T (the flat-spectrum value) and at least 2 (one line).
    """
    f = np.asarray(freq_hz, dtype=float)
    g = np.asarray(psd, dtype=float)
    lo = np.asarray(lower_hz, dtype=float)
    hi = np.asarray(upper_hz, dtype=float)
    out = np.empty(lo.shape)
    for i, (a, b) in enumerate(zip(lo, hi, strict=True)):
        sel = (f >= a) & (f < b)
        if not np.any(sel):
            raise ValueError(
                f"band {a:.4g}-{b:.4g} Hz holds no point of the PSD grid; use a finer grid"
            )
        gi = g[sel]
        s2 = float(np.sum(gi**2))
        flat = 2.0 * (b - a) * record_s
        nu = (
            flat
            if s2 == 0.0
            else 2.0 * record_s * float(np.sum(gi)) ** 2 * ((b - a) / gi.size) / s2
        )
        out[i] = min(max(nu, 2.0), flat)
    return out


def band_rms_confidence(rms, bandwidth_hz, record_s: float, confidence: float = 0.90, dof=None):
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
    dof : (n_bands,) array_like, optional
        Degrees of freedom (e.g. from :func:`band_dof`); default the flat-spectrum 2 B T.
    """
    if not record_s > 0.0:
        raise ValueError(f"record_s = {record_s!r} is out of range; allowed: > 0 s")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence!r} is out of range; allowed: 0 < c < 1")
    rms = np.asarray(rms, dtype=float)
    if dof is None:
        dof = 2.0 * np.asarray(bandwidth_hz, dtype=float) * record_s
    dof = np.asarray(dof, dtype=float)
    alpha = 1.0 - confidence
    from scipy import stats

    lo = rms * np.sqrt(dof / stats.chi2.ppf(1.0 - alpha / 2.0, dof))
    hi = rms * np.sqrt(dof / stats.chi2.ppf(alpha / 2.0, dof))
    return BandConfidence(dof=dof, lower=lo, upper=hi, confidence=confidence)


def record_length_for_rms_error_s(
    bandwidth_hz, rms_error: float = 0.10, confidence=0.90, dof_per_s=None
):
    """Record length [s] for which the RMS interval half-width is ``rms_error`` (relative).

    Uses the normal approximation of the chi-square interval: half-width of the RMS about
    z / sqrt(2 nu). With nu = ``dof_per_s`` * T (default the flat-spectrum 2 B per second),
    T = (z / rms_error)**2 / (2 dof_per_s).
    """
    from scipy import stats

    z = stats.norm.ppf(0.5 + confidence / 2.0)
    rate = (
        2.0 * np.asarray(bandwidth_hz, dtype=float)
        if dof_per_s is None
        else np.asarray(dof_per_s, dtype=float)
    )
    return (z / rms_error) ** 2 / (2.0 * rate)
