"""Nonlinear steady states of harmonic rides: periodicity, coexisting branches and jumps.

Once a tyre leaves the road the response to a harmonic road need not be unique: near the
resonances two (or more) steady states coexist, and which one a ride settles on depends on
how it started (abrupt or ramped) or where it came from (a sweep up or down in frequency).

- :func:`stroboscopic_spread`: sampled once per input period after the transient, a periodic
  response at the input frequency gives the same point each time; the spread of those
  samples (over twice the first-harmonic amplitude) is the test of periodicity. Sub-harmonic,
  quasi-periodic or chaotic motion does not collapse (:data:`PERIODIC_SPREAD`).
- :func:`states_differ`: two steady states of the same (vehicle, speed, frequency, amplitude)
  are different branches when their pitch amplitude differs by more than
  :data:`BRANCH_PITCH_RTOL`, their bounce amplitude by more than :data:`BRANCH_BOUNCE_RTOL`
  (each widened by the larger of the two fits' drifts, where a ride has not settled),
  a tyre's time off the road by more than :data:`BRANCH_SHARE_ATOL`, or one of them lifts a
  tyre and the other does not.
- :func:`coexistence`: per (vehicle, speed), the frequency intervals where the branches
  differ and the jump frequencies of the up and down sweeps -> :class:`Coexistence`.

The tolerances are set between what separates the branches measured on the paper's base
vehicle at 12 m/s and 15 mm (pitch 29 against 50 mrad, bounce 11 against 64 mm, front tyre
off 0 against 52 % at 1.5 Hz; bounce 12 against 18 mm and the rear against the front tyre
lifting at 2.0 Hz) and how much the same branch scatters between starts (measured <= 1.3 %
in pitch, 2.4 % in bounce and 0.9 points of time off the road at 1.7-1.9 Hz, where the
response is slowly modulated).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "BRANCH_BOUNCE_RTOL",
    "BRANCH_PITCH_RTOL",
    "BRANCH_SHARE_ATOL",
    "PERIODIC_SPREAD",
    "Coexistence",
    "SteadyState",
    "coexistence",
    "states_differ",
    "stroboscopic_spread",
]

#: Largest stroboscopic spread (peak-to-peak of once-per-period samples over twice the
#: first-harmonic amplitude) of a periodic response [1]. The spline between the samples of a
#: 100 Hz record errs by (5/384) (w dt)^4 of the amplitude: a floor below it up to 13 Hz
#: (5e-3; (w dt)^4 grows 16-fold per octave: not a test of periodicity above about 15 Hz).
PERIODIC_SPREAD = 0.01
BRANCH_PITCH_RTOL = 0.05
BRANCH_BOUNCE_RTOL = 0.10
BRANCH_SHARE_ATOL = 0.05


def stroboscopic_spread(t_s, y, freq_hz: float, start_s: float, amplitude: float) -> float:
    """Spread of ``y`` sampled once per input period from ``start_s`` to the end [1].

    Parameters
    ----------
    t_s, y : (n,) ndarray
        Uniformly sampled record (time [s], any unit).
    freq_hz : float
        Input frequency [Hz].
    start_s : float
        Start of the steady window [s] (after the transient).
    amplitude : float
        First-harmonic amplitude of ``y`` in that window (same unit as ``y``), > 0.

    Returns
    -------
    float
        The largest, over 8 phases j T / 8 of the period, of (max - min) of the samples
        y(t_end - k T - j T / 8), k = 0, 1, ... within the window, over 2 ``amplitude``
        (several phases, so a modulation is not missed where one phase crosses zero); nan
        with fewer than 3 whole periods.
    """
    t = np.asarray(t_s, dtype=float)
    period = 1.0 / freq_hz
    end = t[-1]
    n = int(np.floor((end - period - start_s) / period + 1e-9)) + 1
    if n < 3 or not amplitude > 0.0:
        return float("nan")
    times = end - np.arange(n)[:, None] * period - np.arange(8)[None, :] * (period / 8)
    # A cubic spline through the record between the samples: it errs on a sine of
    # amplitude A by at most (5/384) (w dt)^4 A, 4e-5 at 2 Hz and 1e-3 at 8.3 Hz from 100 Hz
    # samples; linear interpolation's (w dt)^2 / 8 (2e-3 and 3.4e-2) made a ride at 8.3 Hz
    # "not periodic" by its own error.
    keep = t >= times.min() - 2.0 * (t[1] - t[0])
    from scipy.interpolate import CubicSpline

    spline = CubicSpline(t[keep], np.asarray(y, dtype=float)[keep])
    samples = spline(times)
    return float(np.max(np.ptp(samples, axis=0)) / (2.0 * amplitude))


@dataclass(frozen=True)
class SteadyState:
    """What identifies a steady state: first-harmonic pitch and bounce amplitudes and the
    share of time each tyre is off the road (front, rear); with the amplitudes' relative
    drift over their fit window (0: settled), how far a ride that has not settled may still
    move."""

    pitch_amplitude_rad: float
    bounce_amplitude_m: float
    share_off_ground: tuple[float, float]
    lifted: bool
    pitch_drift: float = 0.0
    bounce_drift: float = 0.0


def states_differ(a: SteadyState, b: SteadyState) -> bool:
    """Two steady states of the same input are different branches (module docstring)."""
    if a.lifted != b.lifted:
        return True

    def rel(x, y):
        return abs(x - y) / max(abs(x), abs(y), 1e-300)

    # A ride that has not settled is known to within its drift: two such fits of one modulated
    # state differ by their windows (8 m/s, 1.8 Hz over 4 s: 27.1 against 24.9 mrad; over
    # 30 s 26.39 against 26.27).
    # The larger of the two drifts (not their sum: two non-periodic branches of large drift
    # would merge too easily).
    pitch_tol = BRANCH_PITCH_RTOL + max(a.pitch_drift, b.pitch_drift)
    bounce_tol = BRANCH_BOUNCE_RTOL + max(a.bounce_drift, b.bounce_drift)
    return bool(
        rel(a.pitch_amplitude_rad, b.pitch_amplitude_rad) > pitch_tol
        or rel(a.bounce_amplitude_m, b.bounce_amplitude_m) > bounce_tol
        or max(abs(x - y) for x, y in zip(a.share_off_ground, b.share_off_ground, strict=True))
        > BRANCH_SHARE_ATOL
    )


@dataclass(frozen=True)
class Coexistence:
    """Where the branches of one (vehicle, speed) differ.

    Attributes
    ----------
    vehicle : str
    speed_m_s : float
    intervals_hz : list of (float, float)
        Frequency intervals [Hz] (grid points, inclusive) where at least two branches
        differ.
    up_jumps_hz, down_jumps_hz : list of (float, float)
        Between which two grid frequencies [Hz] the up (down) sweep leaves its branch: the
        upper (lower) end of each interval and the next grid point.
    """

    vehicle: str
    speed_m_s: float
    intervals_hz: list
    up_jumps_hz: list
    down_jumps_hz: list


def coexistence(vehicle: str, speed_m_s: float, freq_hz, differ) -> Coexistence:
    """Coexistence intervals and sweep jumps at one speed.

    Parameters
    ----------
    vehicle : str
    speed_m_s : float
    freq_hz : (n,) array_like
        The frequency grid [Hz], ascending.
    differ : (n,) array_like of bool
        At each frequency, whether its branches differ (:func:`states_differ`).
    """
    f = np.asarray(freq_hz, dtype=float)
    d = np.asarray(differ, dtype=bool)
    intervals, up, down = [], [], []
    i = 0
    while i < f.size:
        if not d[i]:
            i += 1
            continue
        j = i
        while j + 1 < f.size and d[j + 1]:
            j += 1
        intervals.append((float(f[i]), float(f[j])))
        if j + 1 < f.size:
            up.append((float(f[j]), float(f[j + 1])))
        if i > 0:
            down.append((float(f[i - 1]), float(f[i])))
        i = j + 1
    return Coexistence(vehicle, float(speed_m_s), intervals, up, down)
