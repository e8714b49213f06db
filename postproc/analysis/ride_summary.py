"""One-line summary of a ride: pitch RMS, steady amplitude (harmonic input), time off the ground."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from porpoise.models import transmittance
from porpoise.roads import RampedRoad

from .steady_state import SineFit, SteadyStateError, fit_steady_sine, settling_time_s

__all__ = ["RideSummary", "summarize_ride"]


@dataclass(frozen=True)
class RideSummary:
    """Headline numbers of a ride.

    Attributes
    ----------
    pitch_rms_rad : float
        RMS of the pitch angle about its mean over the whole record [rad].
    steady : SineFit or None
        Steady-state pitch fit at the input frequency (harmonic roads only; None otherwise
        or when the record is too short, see ``steady_note``).
    steady_note : str
        Why there is no fit, or "".
    share_off_ground : (2,) ndarray
        Share of time each tyre (front, rear) was off the ground, step rate [1].
    longest_flight_s : (2,) ndarray
        Longest flight per tyre [s].
    linear_amplitude_rad : float or None
        The linear model's |T(jw)| A at the harmonic input (None for other roads): what the
        steady amplitude is checked against (the rig with both tyres on matches it; with
        lift-off, or the full model's contact geometry, it does not).
    """

    pitch_rms_rad: float
    steady: SineFit | None
    steady_note: str
    share_off_ground: np.ndarray
    longest_flight_s: np.ndarray
    linear_amplitude_rad: float | None = None

    def line(self) -> str:
        """The summary as one line of text."""
        if self.steady is not None:
            steady = (
                f"steady pitch amplitude {_mrad(self.steady.amplitude)} mrad at "
                f"{self.steady.freq_hz:.4g} Hz (drift {100 * self.steady.convergence:.2g} %)"
            )
        else:
            steady = f"steady pitch amplitude n/a ({self.steady_note})"
        off = self.share_off_ground
        return (
            f"pitch RMS {_mrad(self.pitch_rms_rad)} mrad; {steady}; off the ground: front "
            f"{100 * off[0]:.1f} %, rear {100 * off[1]:.1f} % of the time (longest flight "
            f"{self.longest_flight_s[0]:.3f} / {self.longest_flight_s[1]:.3f} s)"
            + (
                f"; linear model |T| A {_mrad(self.linear_amplitude_rad)} mrad"
                if self.linear_amplitude_rad is not None
                else ""
            )
        )


def _mrad(x_rad: float) -> str:
    """A pitch angle in mrad: three decimals from 0.1 mrad up, else three significant digits
    (a 1e-9 m road's response read "0.000 mrad")."""
    x = 1e3 * float(x_rad)
    return f"{x:.3f}" if abs(x) >= 0.1 or x == 0.0 else f"{x:.3g}"


def summarize_ride(result) -> RideSummary:
    """Summarise a :class:`sim.ride.RideResult`.

    The steady amplitude is a :func:`~.steady_state.fit_steady_sine` after
    :func:`~.steady_state.settling_time_s`, without the convergence refusal (a tyre
    that leaves the road makes the response only nearly periodic): its drift is reported.
    """
    cfg = result.config
    pitch = np.asarray(result.pitch_rad)
    steady, note = None, "not a harmonic road"
    road, ramp_s = cfg.road, 0.0
    if isinstance(road, RampedRoad):  # the transient starts when the ramp ends
        road, ramp_s = road.road, road.ramp_m / cfg.speed_m_s
    freq = getattr(road, "input_frequency_hz", None)
    linear = None
    if freq is not None:
        gain = abs(complex(transmittance(cfg.vehicle, float(freq(cfg.speed_m_s)), cfg.speed_m_s)))
        linear = gain * float(road.amplitude_m)
    if freq is not None and getattr(road, "amplitude_m", None) == 0.0:
        note = "a flat road (amplitude 0): no input to respond to"
    elif freq is not None:
        f_hz = float(freq(cfg.speed_m_s))
        try:
            steady = fit_steady_sine(
                result.t_s,
                pitch,
                f_hz,
                ramp_s + settling_time_s(cfg.vehicle, f_hz),
                convergence_rtol=math.inf,
            )
            note = ""
        except (SteadyStateError, ValueError) as exc:
            note = str(exc)
    return RideSummary(
        pitch_rms_rad=float(np.std(pitch)),
        steady=steady,
        steady_note=note,
        share_off_ground=np.asarray(result.liftoff.share_off_ground),
        longest_flight_s=np.asarray(result.liftoff.longest_flight_s),
        linear_amplitude_rad=linear,
    )
