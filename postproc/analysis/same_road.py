"""The linear model's response to the very road a ride saw: model error without chance.

A random-road ride drives one realisation of the road; its band RMS scatters around the
linear model's ensemble value (eq. 6) by the chance of that realisation and of a finite
record, whatever the model error. The linear model's response to the *same* realisation
has the same chance in it: pushed through the same band estimator over the same window, the
ratio of the two band RMS values is the model error alone.

:func:`same_road_response` computes it from the road itself, sampled where the ride's wheels
were: the front wheel at s0 + V t, the rear (a + b) behind, on a grid ``oversample`` times
finer than the ride's output (the MuJoCo step grid, so that a road with content above the
output's Nyquist frequency is filtered before it is picked, as in the ride). Each axle's
input goes through its own transfer function of eqs. (1)-(2)
(:func:`models.axle_transfer_functions`: PHI = T_x1 X1 + T_x2 X2, the paper's T of eq. (5)
without assuming that x2 is x1 delayed, so a measured or any other road works), by FFT with
zero padding longer than 12 slowest time constants: a linear (not circular) convolution of
the sampled inputs, with the vehicle at rest on a flat road before the input is ramped in (a
quintic over 2 s matching the road's height, rate and curvature at t = 0, and likewise out
after the record: a jump or kink would ring through the band-limited FFT into the record's
ends, most in the acceleration). The start differs from the ride's (the ride starts at rest
at the road's height, under gravity); both transients decay by the settle time the analysis
drops (e^-7 of the start difference is left after 7 time constants).

Exact for the rig without lift-off up to the ride's own numerics: RK4 holds each step's
control, which filters the road by sinc(pi f dt) (1 - (pi f dt)^2 / 6: 0.07 % at 20 Hz and
1 ms), and the integrator's truncation error (< 1e-5 of the amplitude at 1 ms, docs/mjcf_model.md).
Where a tyre leaves the road, or in drive mode with the wheel's geometric filtering, the
ratio measures exactly what the linear model misses.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass

import numpy as np
from scipy import fft as _fft

from porpoise.models import Vehicle, axle_transfer_functions, slowest_time_constant_s
from porpoise.roads import Road

__all__ = ["SameRoadResponse", "same_road_response"]

# Zero padding of the FFT convolution, in slowest time constants: the impulse response has
# decayed to e^-12 = 6e-6 there, so the circular wrap-around adds < 1e-5 of the response.
_PAD_TIME_CONSTANTS = 12.0


# The inputs are ramped in before t = 0 and out after the record over this long [s].
_RAMP_S = 2.0


def _hermite_ramp(n: int, start: tuple, end: tuple, first: int) -> np.ndarray:
    """Samples first .. first + n - 1 of the quintic over n samples from ``start`` (sample 0)
    to ``end`` (sample n), each (value, first and second derivative per sample)."""
    u = (first + np.arange(n)) / n
    (x0, d0, c0), (x1, d1, c1) = start, end
    d0, d1, c0, c1 = n * d0, n * d1, n * n * c0, n * n * c1  # per unit of u
    h = (
        (1 - 10 * u**3 + 15 * u**4 - 6 * u**5, u - 6 * u**3 + 8 * u**4 - 3 * u**5),
        (0.5 * u**2 - 1.5 * u**3 + 1.5 * u**4 - 0.5 * u**5, 10 * u**3 - 15 * u**4 + 6 * u**5),
        (-4 * u**3 + 7 * u**4 - 3 * u**5, 0.5 * u**3 - u**4 + 0.5 * u**5),
    )
    return h[0][0] * x0 + h[0][1] * d0 + h[1][0] * c0 + h[1][1] * x1 + h[2][0] * d1 + h[2][1] * c1


@dataclass(frozen=True)
class SameRoadResponse:
    """The linear model's pitch on a road, at a ride's output samples.

    Attributes
    ----------
    t_s : (n,) ndarray
        Times [s] (the ride's).
    pitch_rad : (n,) ndarray
        Pitch angle [rad], positive nose-up (no static offset: the road's response only).
    pitch_acc_rad_s2 : (n,) ndarray
        Pitch acceleration [rad/s^2].
    """

    t_s: np.ndarray
    pitch_rad: np.ndarray
    pitch_acc_rad_s2: np.ndarray


def same_road_response(
    vehicle: Vehicle,
    road: Road,
    speed_m_s: float,
    t_s,
    start_distance_m: float | None = None,
    oversample: int = 1,
) -> SameRoadResponse:
    """Linear pitch response to the road under both wheels, at the ride's sample times.

    Parameters
    ----------
    vehicle : Vehicle
    road : Road
        The ride's road (the front wheel at ``start_distance_m`` + V t must stay on it, the
        rear wheel (a + b) behind it too).
    speed_m_s : float
        Speed V [m/s], > 0.
    t_s : (n,) array_like
        The ride's output times [s], uniform, n >= 2.
    start_distance_m : float, optional
        Front wheel's distance at t = 0 [m]; default a + b (the campaign's random roads:
        the rear wheel at the road's start).
    oversample : int
        Road samples per output sample, >= 1: the ride's steps per output sample (its
        decimation) reproduce what the ride's picking does with content above the output's
        Nyquist frequency; 1 suffices for a road band-limited below it.

    Returns
    -------
    SameRoadResponse
    """
    t = np.asarray(t_s, dtype=float)
    if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)):
        raise ValueError("t_s must be a finite 1-D array of >= 2 uniform times")
    dt = float(t[1] - t[0])
    if not (dt > 0.0 and np.allclose(np.diff(t), dt, rtol=1e-9, atol=0.0)):
        raise ValueError("t_s must be uniform and increasing")
    if not (math.isfinite(speed_m_s) and speed_m_s > 0.0):
        raise ValueError(f"speed_m_s = {speed_m_s!r} is out of range; allowed: > 0 m/s")
    q = operator.index(oversample)
    if q < 1:
        raise ValueError(f"oversample = {oversample!r} is out of range; allowed: >= 1")
    s0 = vehicle.wheelbase_m if start_distance_m is None else float(start_distance_m)
    rate_hz = q / dt
    n_fine = (t.size - 1) * q + 1
    front = s0 + speed_m_s * (t[0] + np.arange(n_fine) / rate_hz)
    n_ramp = int(math.ceil(_RAMP_S * rate_hz))
    pad = int(math.ceil(_PAD_TIME_CONSTANTS * slowest_time_constant_s(vehicle) * rate_hz))
    size = _fft.next_fast_len(n_fine + 2 * n_ramp + pad, real=True)
    # Each wheel's input: the road, entered from and left to a flat road by quintic ramps
    # matching height, rate and curvature, so no jump or kink rings through the FFT into the
    # record (a C1 ramp left 2 % of the acceleration's amplitude in its last samples).
    step_m = speed_m_s / rate_hz
    inputs = []
    for s_m in (front, front - vehicle.wheelbase_m):
        h = road.height_m(s_m)
        ends = s_m[[0, -1]]
        slope = road.slope(ends)
        # Curvature by a one-sided difference of the slope, inward (the road may end there).
        inward = ends + step_m * np.array([1.0, -1.0])
        curv = (road.slope(inward) - slope) / (inward - ends)
        d = slope * step_m  # per sample
        c = curv * step_m**2
        x = np.zeros(size)
        # Samples 0 .. n - 1 of the ramp in, n .. of the road, then samples 1 .. n of the ramp
        # out (its sample 0 is the road's last).
        x[:n_ramp] = _hermite_ramp(n_ramp, (0.0, 0.0, 0.0), (h[0], d[0], c[0]), 0)
        x[n_ramp : n_ramp + n_fine] = h
        x[n_ramp + n_fine : 2 * n_ramp + n_fine] = _hermite_ramp(
            n_ramp, (h[-1], d[1], c[1]), (0.0, 0.0, 0.0), 1
        )
        inputs.append(x)
    freq = np.fft.rfftfreq(size, d=1.0 / rate_hz)
    tf = axle_transfer_functions(vehicle, freq)
    spec = tf["pitch_x1"] * _fft.rfft(inputs[0]) + tf["pitch_x2"] * _fft.rfft(inputs[1])
    w2 = (2.0 * np.pi * freq) ** 2
    pick = slice(n_ramp, n_ramp + n_fine, q)
    pitch = _fft.irfft(spec, size)[pick]
    acc = _fft.irfft(-w2 * spec, size)[pick]
    return SameRoadResponse(t_s=t, pitch_rad=pitch, pitch_acc_rad_s2=acc)
