"""What every road is: a height profile h(s) [m] along the distance s [m] travelled.

Sign convention: h is up (as z of the vehicle); a wheel at distance s sees road height h(s).
At constant speed V the front wheel is at s1(t) = V t and the rear wheel, (a + b) behind it,
at s2(t) = V t - (a + b): it meets the same road (a + b)/V later, x2(t) = x1(t - (a+b)/V).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

__all__ = ["Road"]


class Road(ABC):
    """A road profile that knows its height and slope at any distance.

    Subclasses are frozen dataclasses that validate themselves; they implement
    :meth:`height_m` and :meth:`slope` (dh/ds, dimensionless) consistently, so that the rate a
    wheel sees at speed V is ``V * slope(s)`` [m/s].
    """

    @abstractmethod
    def height_m(self, distance_m) -> np.ndarray:
        """Road height h(s) [m] at distance(s) s [m]; same shape as ``distance_m``."""

    @abstractmethod
    def slope(self, distance_m) -> np.ndarray:
        """Road slope dh/ds [m/m] at distance(s) s [m]; same shape as ``distance_m``."""

    @abstractmethod
    def to_attrs(self) -> dict:
        """Plain (JSON-able) description of the road for result metadata."""

    def height_and_slope(self, distance_m) -> tuple[np.ndarray, np.ndarray]:
        """(:meth:`height_m`, :meth:`slope`) at ``distance_m``, to the bit; roads whose two
        share their work (the phase of a sine, a ramp's envelope) compute it once."""
        return self.height_m(distance_m), self.slope(distance_m)

    def height_bound_m(self) -> float | None:
        """An upper bound on |h(s)| [m] over the whole road, or None where none is known
        without evaluating the road (the ride engine's divergence checks then look at every
        step against the road itself)."""
        return None

    def wheel_inputs(self, time_s, speed_m_s: float, wheelbase_m: float):
        """Road height and rate under the front and rear wheel at constant speed.

        Parameters
        ----------
        time_s : (n,) array_like
            Times [s]; the front wheel is at s = V t, the rear at s = V t - (a + b).
        speed_m_s : float
            Constant speed V [m/s], > 0.
        wheelbase_m : float
            a + b [m].

        Returns
        -------
        height_m : (n, 2) ndarray
            Road height under front (column 0) and rear (column 1) wheel [m].
        rate_m_s : (n, 2) ndarray
            Its time derivative V dh/ds [m/s].
        """
        if not speed_m_s > 0.0:
            raise ValueError(f"speed_m_s = {speed_m_s!r} is out of range; allowed: > 0 m/s")
        t = np.asarray(time_s, dtype=float)
        s = np.empty(t.shape + (2,))
        np.multiply(t, speed_m_s, out=s[..., 0])
        np.subtract(s[..., 0], wheelbase_m, out=s[..., 1])
        height, slope = self.height_and_slope(s)
        return height, speed_m_s * slope
