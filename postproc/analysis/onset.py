"""The lift-off onset: the linear critical amplitude A_crit(f, V) as a map, and the simulated
onset of a campaign's bisection searches beside it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from porpoise.models import Vehicle, critical_amplitude_m

from .linear_prediction import FrequencySpeedMap

__all__ = ["OnsetPoint", "critical_amplitude_map", "onset_agreement"]


@dataclass(frozen=True)
class OnsetPoint:
    """The simulated onset at one (vehicle, speed, frequency, start).

    Attributes
    ----------
    vehicle, start, status : str
        ``status``: ``found`` (the onset lies in [lo_m, hi_m]), ``below_range`` or
        ``above_range`` of the search.
    speed_m_s, freq_hz : float
    lo_m, hi_m : float
        Largest amplitude ridden without and smallest with lift-off [m].
    linear_m : float
        A_crit(f, V) of the linear model [m].
    """

    vehicle: str
    speed_m_s: float
    freq_hz: float
    start: str
    status: str
    lo_m: float
    hi_m: float
    linear_m: float

    @property
    def step(self) -> float:
        """The search's last bisection step, hi / lo [1]."""
        return self.hi_m / self.lo_m if self.lo_m > 0 else math.inf

    @property
    def agrees(self) -> bool:
        """A_crit lies within one bisection step of [lo, hi] (the linear model predicts the
        onset to the search's resolution)."""
        return self.status == "found" and (
            self.lo_m / self.step <= self.linear_m <= self.hi_m * self.step
        )


def critical_amplitude_map(vehicle: Vehicle, freq_hz, speed_m_s) -> FrequencySpeedMap:
    """A_crit [m] on a frequency x speed grid (:func:`porpoise.models.critical_amplitude_m`)."""
    f = np.asarray(freq_hz, dtype=float)
    v = np.asarray(speed_m_s, dtype=float)
    grid = critical_amplitude_m(vehicle, f[:, None], v[None, :])
    return FrequencySpeedMap(
        vehicle.name, "critical road amplitude A_crit", "m", f, v, grid, vehicle.wheelbase_m
    )


def onset_agreement(points) -> tuple[int, int]:
    """(agreeing, searched) over the points whose search found an onset."""
    found = [p for p in points if p.status == "found"]
    return sum(p.agrees for p in found), len(found)
