"""Tyre lift-off: the linear model's predicted onset, to draw beside the simulated lift-off.

The linear model keeps both tyres on the road by assumption. It can still say where that
assumption breaks: a tyre leaves the road once its dynamic force amplitude reaches its static
load, |F_i(jw)/X1| * A >= F_i,static, i.e. the tyre would have to pull. The ratio
``|F_i| A / F_i,static`` is the linear *force ratio*; 1 is the predicted onset.
"""

from __future__ import annotations

import numpy as np

from porpoise.models import Vehicle, static_axle_loads, tyre_force_transmittance

__all__ = ["linear_force_ratio", "linear_onset_amplitude_m"]


def linear_force_ratio(vehicle: Vehicle, freq_hz, speed_m_s, amplitude_m):
    """Dynamic-to-static tyre force ratio of the linear model, per axle.

    Parameters
    ----------
    vehicle : Vehicle
    freq_hz, speed_m_s, amplitude_m : array_like
        Harmonic input frequency [Hz], speed [m/s] and road amplitude [m]; broadcast together.

    Returns
    -------
    (..., 2) ndarray
        ``|F_i| A / F_i,static`` for the front (0) and rear (1) tyre; >= 1 means the linear
        model asks that tyre for tension, so it would leave the road.
    """
    f1, f2 = tyre_force_transmittance(vehicle, freq_hz, speed_m_s)
    loads = static_axle_loads(vehicle)
    a = np.asarray(amplitude_m, dtype=float)
    return np.stack([np.abs(f1) * a / loads.front_n, np.abs(f2) * a / loads.rear_n], axis=-1)


def linear_onset_amplitude_m(vehicle: Vehicle, freq_hz, speed_m_s):
    """Smallest road amplitude [m] at which the linear model predicts lift-off of either tyre."""
    ratio_per_metre = linear_force_ratio(vehicle, freq_hz, speed_m_s, 1.0)
    return 1.0 / np.max(ratio_per_metre, axis=-1)
