"""Steady-state sine fit at a known input frequency, with transient rejection.

A ride starting from static equilibrium carries a free transient that decays with the
slowest modal time constant tau = 1/(zeta omega_n) of the damped vehicle
(:func:`settling_time_s`). The fit therefore

1. drops the first ``settle_s`` seconds (callers use ``settling_time_s(vehicle)``: the
   larger of a few input periods and ``n_tau`` slowest time constants, so the transient has
   decayed to exp(-n_tau) of its start, 1e-4 for the default n_tau = 9.2);
2. fits ``y = mean + A sin(w t + phase)`` (sin, cos and constant) by linear least squares
   over the *last whole number of periods* of what remains (over whole periods sin, cos and
   1 are orthogonal, so harmonics of a non-sinusoidal periodic response do not leak into
   the fundamental);
3. checks convergence by fitting the last half and the last quarter of that window (each a
   whole number of periods) and refuses if their amplitudes differ by more than
   ``convergence_rtol`` (a transient still decaying).

A record with fewer than ``min_periods`` whole periods after ``settle_s`` is refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from porpoise.models import Vehicle, slowest_time_constant_s

__all__ = [
    "SineFit",
    "SteadyStateError",
    "fit_steady_sine",
    "settling_time_s",
]


class SteadyStateError(ValueError):
    """The record has no (converged) steady part long enough for the fit."""


@dataclass(frozen=True)
class SineFit:
    """y(t) ~ mean + amplitude sin(2 pi freq_hz t + phase_rad) over [start_s, end_s].

    Attributes
    ----------
    freq_hz : float
        Fitted (known) frequency [Hz].
    amplitude : float
        Amplitude, in the unit of y, >= 0.
    phase_rad : float
        Phase [rad] in (-pi, pi], relative to sin(2 pi f t) with t as given.
    mean : float
        Mean, in the unit of y.
    residual_rms : float
        RMS of y minus the fit over the window, in the unit of y.
    start_s, end_s : float
        Window used [s].
    n_periods : int
        Whole periods in the window.
    convergence : float
        |A(last half) - A(last quarter)| / A: the drift of the amplitude still present.
    """

    freq_hz: float
    amplitude: float
    phase_rad: float
    mean: float
    residual_rms: float
    start_s: float
    end_s: float
    n_periods: int
    convergence: float


def settling_time_s(vehicle: Vehicle, freq_hz: float, n_tau: float = 9.2, n_periods: float = 3.0):
    """Time to drop before a steady-state fit [s]: max(n_periods / f, n_tau * tau_slowest)."""
    return max(n_periods / freq_hz, n_tau * slowest_time_constant_s(vehicle))


def _fit(t, y, w):
    basis = np.stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)], axis=1)
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return coef, y - basis @ coef


def fit_steady_sine(
    t_s,
    y,
    freq_hz: float,
    settle_s: float,
    min_periods: int = 4,
    convergence_rtol: float = 2e-3,
) -> SineFit:
    """Fit the steady-state sine of a known frequency after dropping a transient.

    Parameters
    ----------
    t_s : (n,) array_like
        Uniformly sampled times [s], increasing.
    y : (n,) array_like
        Signal, any unit.
    freq_hz : float
        Known frequency [Hz], > 0, below the Nyquist frequency.
    settle_s : float
        Time [s] after ``t_s[0]`` to drop as transient (see :func:`settling_time_s`).
    min_periods : int
        Fewest whole periods the window must hold (>= 4 so the quarter window has one).
    convergence_rtol : float
        Largest allowed relative amplitude difference between last half and last quarter.

    Returns
    -------
    SineFit

    Raises
    ------
    SteadyStateError
        If fewer than ``min_periods`` whole periods remain after ``settle_s``, or the
        amplitude has not converged.
    """
    t = np.asarray(t_s, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape or t.size < 3:
        raise ValueError(f"t_s and y must be 1-D of equal length >= 3; got {t.shape}, {y.shape}")
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not (math.isfinite(freq_hz) and 0.0 < freq_hz < 0.5 / dt):
        raise ValueError(
            f"freq_hz = {freq_hz!r} is out of range; allowed: 0 < freq_hz < Nyquist "
            f"{0.5 / dt:.6g} Hz"
        )
    if min_periods < 4:
        raise ValueError(f"min_periods = {min_periods!r} is out of range; allowed: >= 4")
    period = 1.0 / freq_hz
    end = t[-1] + dt  # each sample stands for [t_i, t_i + dt)
    available = max(0.0, end - (t[0] + settle_s))
    n_periods = int(math.floor(available / period + 1e-9))
    if n_periods < min_periods:
        raise SteadyStateError(
            f"record too short for a steady-state fit: {available:.6g} s after settle_s = "
            f"{settle_s:.6g} s hold {n_periods} whole periods of {period:.6g} s; need "
            f"min_periods = {min_periods} (duration >= {settle_s + min_periods * period:.6g} s)"
        )
    w = 2.0 * math.pi * freq_hz

    def window(k):
        sel = t >= end - k * period - 0.5 * dt
        coef, res = _fit(t[sel], y[sel], w)
        return sel, coef, res

    sel, coef, res = window(n_periods)
    amp = math.hypot(coef[0], coef[1])
    a_half = math.hypot(*window(n_periods // 2)[1][:2])
    a_quarter = math.hypot(*window(max(1, n_periods // 4))[1][:2])
    conv = abs(a_half - a_quarter) / amp if amp > 0.0 else 0.0
    if conv > convergence_rtol:
        raise SteadyStateError(
            f"steady state not reached: amplitude over the last half ({a_half:.6g}) and last "
            f"quarter ({a_quarter:.6g}) of the window differ by {conv:.3g} > convergence_rtol = "
            f"{convergence_rtol!r}; increase settle_s or the duration"
        )
    return SineFit(
        freq_hz=float(freq_hz),
        amplitude=amp,
        phase_rad=float(math.atan2(coef[1], coef[0])),
        mean=float(coef[2]),
        residual_rms=float(np.sqrt(np.mean(res**2))),
        start_s=float(t[sel][0]),
        end_s=float(end),
        n_periods=n_periods,
        convergence=conv,
    )
