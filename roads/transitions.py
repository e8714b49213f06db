"""How a ride meets its road: a road faded in over a ramp, and two roads spliced end to end.

- :class:`Start`: how a ride enters its road, ``ABRUPT`` (from flat ground onto the full road:
  the front wheel first, the rear (a + b)/V later) or ``RAMP`` (:func:`started_road`).
- :class:`RampedRoad`: the road multiplied by a half-cosine envelope in distance,
  E(s) = 0.5 - 0.5 cos(pi s / L_ramp) for 0 <= s < L_ramp, 0 before, 1 after. At speed V a
  ramp of ``ramp_s`` seconds is L_ramp = V ramp_s; each axle sees the envelope through its own
  delay, x2(t) = E(V t - (a + b)) h(V t - (a + b)), because the envelope belongs to the road.
  The height and its slope stay continuous, so a ride that starts on it has no step input.
- :class:`SplicedRoad`: one road before a distance, another from it on. A frequency sweep
  (:meth:`HarmonicRoad.continued`) splices a harmonic of a new wavelength onto the old one
  with the same phase at the joint (:func:`sweep_continuation`): the front wheel crosses onto
  the new wavelength while the rear wheel, (a + b) behind, still rides the old one, as on a
  real road.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, replace

import numpy as np

from .base import Road
from .harmonic import HarmonicRoad

__all__ = ["RampedRoad", "SplicedRoad", "Start", "started_road", "sweep_continuation"]


class Start(enum.Enum):
    """How a ride enters its road (value = the name in files and on the command line)."""

    #: From flat ground onto the full road (a step in rate at each axle's entry).
    ABRUPT = "abrupt"
    #: The road faded in by :class:`RampedRoad` over ``ramp_s`` seconds of travel.
    RAMP = "ramp"


@dataclass(frozen=True)
class RampedRoad(Road):
    """``road`` faded in over the first ``ramp_m`` metres by a half-cosine envelope.

    Parameters
    ----------
    road : Road
    ramp_m : float
        Length of the ramp [m], > 0; the envelope is 0 for s < 0 and 1 for s >= ramp_m.
    """

    road: Road
    ramp_m: float

    def __post_init__(self) -> None:
        if not isinstance(self.road, Road):
            raise TypeError(f"road = {self.road!r} is not a Road")
        if not (math.isfinite(self.ramp_m) and self.ramp_m > 0.0):
            raise ValueError(f"ramp_m = {self.ramp_m!r} is out of range; allowed: > 0 m")

    def envelope(self, distance_m) -> tuple[np.ndarray, np.ndarray]:
        """E(s) [1] and dE/ds [1/m] at ``distance_m``."""
        s = np.asarray(distance_m, dtype=float)
        x = np.minimum(np.maximum(s / self.ramp_m, 0.0), 1.0)  # np.clip, 4x faster on few
        inside = (s > 0.0) & (s < self.ramp_m)
        de = np.where(inside, 0.5 * math.pi / self.ramp_m * np.sin(math.pi * x), 0.0)
        return 0.5 - 0.5 * np.cos(math.pi * x), de

    def height_m(self, distance_m):
        e, _ = self.envelope(distance_m)
        return e * self.road.height_m(distance_m)

    def slope(self, distance_m):
        e, de = self.envelope(distance_m)
        return de * self.road.height_m(distance_m) + e * self.road.slope(distance_m)

    def height_and_slope(self, distance_m):
        e, de = self.envelope(distance_m)
        h, dh = self.road.height_and_slope(distance_m)
        return e * h, de * h + e * dh

    def height_bound_m(self) -> float | None:
        """The faded road's bound: the envelope lies in [0, 1]."""
        return self.road.height_bound_m()

    def to_attrs(self) -> dict:
        return {"kind": "ramped", "ramp_m": self.ramp_m, "road": self.road.to_attrs()}


@dataclass(frozen=True)
class SplicedRoad(Road):
    """``before`` for s < ``at_m``, ``after`` from ``at_m`` on.

    Parameters
    ----------
    before, after : Road
    at_m : float
        Distance of the joint [m], finite.
    """

    before: Road
    after: Road
    at_m: float

    def __post_init__(self) -> None:
        for name in ("before", "after"):
            if not isinstance(getattr(self, name), Road):
                raise TypeError(f"{name} = {getattr(self, name)!r} is not a Road")
        if not math.isfinite(self.at_m):
            raise ValueError(f"at_m = {self.at_m!r} is out of range; allowed: finite")

    def trimmed(self, from_m: float) -> SplicedRoad:
        """The same road for s >= ``from_m``, without the joints that lie before it."""
        before = self.before
        while isinstance(before, SplicedRoad) and before.at_m <= from_m:
            before = before.after
        if isinstance(before, SplicedRoad):
            before = before.trimmed(from_m)
        return replace(self, before=before)

    def height_m(self, distance_m):
        s = np.asarray(distance_m, dtype=float)
        return np.where(s < self.at_m, self.before.height_m(s), self.after.height_m(s))

    def slope(self, distance_m):
        s = np.asarray(distance_m, dtype=float)
        return np.where(s < self.at_m, self.before.slope(s), self.after.slope(s))

    def height_and_slope(self, distance_m):
        s = np.asarray(distance_m, dtype=float)
        (h0, d0), (h1, d1) = self.before.height_and_slope(s), self.after.height_and_slope(s)
        before = s < self.at_m
        return np.where(before, h0, h1), np.where(before, d0, d1)

    def height_bound_m(self) -> float | None:
        """The larger of the two parts' bounds (None if either has none)."""
        a, b = self.before.height_bound_m(), self.after.height_bound_m()
        return None if a is None or b is None else max(a, b)

    def to_attrs(self) -> dict:
        return {
            "kind": "spliced",
            "at_m": self.at_m,
            "before": self.before.to_attrs(),
            "after": self.after.to_attrs(),
        }


def sweep_continuation(road: Road, wavelength_m: float, at_m: float, keep_m: float) -> SplicedRoad:
    """``road`` up to ``at_m``, then a harmonic of ``wavelength_m`` continuing its phase.

    The road of the next step of a frequency sweep: the last harmonic of ``road`` (a
    :class:`~porpoise.roads.HarmonicRoad`, optionally inside a :class:`RampedRoad`, or the
    ``after`` part of a :class:`SplicedRoad` of those) is continued with the same amplitude
    and phase at the joint, so height and phase are continuous there; a ramp's envelope goes
    on. Only the last ``keep_m`` [m] before the joint are kept (the rear wheel's wheelbase
    behind the front one), so long chains stay shallow.

    Parameters
    ----------
    road : Road
    wavelength_m : float
        The new wavelength [m], > 0.
    at_m : float
        Distance of the joint [m]; the last harmonic must have started before it.
    keep_m : float
        Length of ``road`` still needed behind the joint [m], >= 0.
    """
    last = road.after if isinstance(road, SplicedRoad) else road
    ramp_m = None
    if isinstance(last, RampedRoad):
        last, ramp_m = last.road, last.ramp_m
    if not isinstance(last, HarmonicRoad):
        raise TypeError(f"road = {road!r} does not end in a HarmonicRoad; allowed: harmonic roads")
    if not (math.isfinite(at_m) and at_m >= last.start_m):
        raise ValueError(
            f"at_m = {at_m!r} is out of range; allowed: >= the harmonic's start_m = "
            f"{last.start_m!r}"
        )
    if not (math.isfinite(keep_m) and keep_m >= 0.0):
        raise ValueError(f"keep_m = {keep_m!r} is out of range; allowed: >= 0 m")
    after: Road = HarmonicRoad(wavelength_m, last.amplitude_m, at_m, last.phase_at(at_m))
    if ramp_m is not None:
        after = RampedRoad(after, ramp_m)
    return SplicedRoad(before=road, after=after, at_m=at_m).trimmed(at_m - keep_m)


def started_road(road: Road, start: Start, ramp_s: float, speed_m_s: float) -> Road:
    """``road`` as a ride entering it with ``start`` sees it.

    Parameters
    ----------
    road : Road
    start : Start
    ramp_s : float
        Ramp duration [s], > 0 (used by ``Start.RAMP``): the ramp is ``speed_m_s * ramp_s``
        metres of road from s = 0.
    speed_m_s : float
        V [m/s], > 0.
    """
    if not isinstance(start, Start):
        raise TypeError(
            f"start = {start!r} is not a Start; allowed: {', '.join(s.value for s in Start)}"
        )
    if start is Start.ABRUPT:
        return road
    for name, value in (("ramp_s", ramp_s), ("speed_m_s", speed_m_s)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} = {value!r} is out of range; allowed: > 0")
    return RampedRoad(road, speed_m_s * ramp_s)
