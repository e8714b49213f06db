"""The lift-off onset: the linear critical amplitude A_crit(f, V) as a map, and the simulated
onset of a campaign's bisection searches beside it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from porpoise.models import Vehicle, critical_amplitude_m

from .linear_prediction import FrequencySpeedMap
from .metrics import _span

__all__ = ["OnsetPoint", "critical_amplitude_map", "onset_agreement", "onset_sentence"]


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
    def onset_ratio(self) -> float:
        """The simulated onset over A_crit [1]: the geometric middle of [lo, hi] (nan unless
        found)."""
        if self.status != "found":
            return math.nan
        return math.sqrt(self.lo_m * self.hi_m) / self.linear_m

    @property
    def agrees(self) -> bool:
        """The linear model is consistent with the search: found, A_crit lies within one
        bisection step of [lo, hi] (it predicts the onset to the search's resolution); below
        the range (lifted already at its smallest amplitude hi), A_crit <= hi; above it (on
        the road at its largest amplitude lo), A_crit >= lo."""
        if self.status == "below_range":
            return self.linear_m <= self.hi_m
        if self.status == "above_range":
            return self.linear_m >= self.lo_m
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
    """(agreeing, searched) over the points whose search found an onset (those out of range
    are counted by :func:`onset_sentence`)."""
    found = [p for p in points if p.status == "found"]
    return sum(p.agrees for p in found), len(found)


def onset_sentence(points) -> str:
    """The verdict's sentence on a campaign's onset searches: how many agree with A_crit, and
    per start where the simulated onset lies against it and at which frequencies it differs
    (an abrupt start's transient can lift a tyre below A_crit where a ramped one agrees)."""
    points = list(points)
    agree, found = onset_agreement(points)
    n = len(points)
    text = f"Onset of lift-off: {n} bisection search{'es' if n != 1 else ''}" + (
        f"; where an onset was found ({found}), the linear critical amplitude lies within one "
        f"bisection step of the simulated one in {agree}."
        if found
        else "; none found an onset in its amplitudes."
    )
    starts = sorted({p.start for p in points if p.status == "found"})
    if found and (len(starts) > 1 or agree < found):
        parts = []
        for start in starts:
            mine = [p for p in points if p.status == "found" and p.start == start]
            ratio = [p.onset_ratio for p in mine]
            part = (
                f"{start} starts {sum(p.agrees for p in mine)} of {len(mine)} (simulated onset "
                f"{_span(min(ratio), max(ratio), '.2f')} times A_crit"
            )
            differ = [p for p in mine if not p.agrees]
            if differ:
                freqs = ", ".join(f"{f:.2f}" for f in sorted({p.freq_hz for p in differ}))
                off = [p.onset_ratio for p in differ]
                part += f"; differs at {freqs} Hz: {_span(min(off), max(off), '.2f')}"
            parts.append(part + ")")
        text += " By start: " + "; ".join(parts) + "."
    below = [p for p in points if p.status == "below_range"]
    above = [p for p in points if p.status == "above_range"]
    if below or above:
        consistent = sum(p.agrees for p in below + above)
        text += (
            f" {len(below) + len(above)} found no onset in the searched amplitudes ("
            + ", ".join(
                s
                for s in (
                    f"{len(below)} lifted already at the smallest" if below else "",
                    f"{len(above)} stayed on the road at the largest" if above else "",
                )
                if s
            )
            + f"); A_crit lies on the same side of the range in {consistent} of them."
        )
    return text
