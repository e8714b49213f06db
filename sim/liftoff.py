"""Tyre lift-off statistics of a ride, counted at the step rate (before any decimation)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LiftOffCounter", "LiftOffStats"]


@dataclass(frozen=True)
class LiftOffStats:
    """Lift-off statistics per tyre, counted at the step rate over t >= ``start_s``.

    Attributes
    ----------
    share_off_ground : (2,) ndarray
        Share of steps with zero tyre force, front/rear [1].
    longest_flight_s : (2,) ndarray
        Longest uninterrupted time with zero tyre force [s].
    n_liftoffs : (2,) ndarray of int
        Number of contact-to-flight transitions.
    min_tyre_force_n : (2,) ndarray
        Smallest tyre force [N] (0 if the tyre left the road).
    max_tyre_force_n : (2,) ndarray
        Largest tyre force [N]: over the static load, the landing impact factor.
    start_s : float
        Start of the counting window [s].
    """

    share_off_ground: np.ndarray
    longest_flight_s: np.ndarray
    n_liftoffs: np.ndarray
    min_tyre_force_n: np.ndarray
    max_tyre_force_n: np.ndarray
    start_s: float

    def to_attrs(self) -> dict:
        """Plain values (lists of floats / ints) for result metadata."""
        return {
            "share_off_ground": [float(x) for x in self.share_off_ground],
            "longest_flight_s": [float(x) for x in self.longest_flight_s],
            "n_liftoffs": [int(x) for x in self.n_liftoffs],
            "min_tyre_force_n": [float(x) for x in self.min_tyre_force_n],
            "max_tyre_force_n": [float(x) for x in self.max_tyre_force_n],
            "start_s": float(self.start_s),
        }


class LiftOffCounter:
    """Accumulates :class:`LiftOffStats` of ``n_rides`` rides over chunks of steps (flights
    may span chunk boundaries), all rides at once.

    The forces come tyre-major, (rides, 2, n): every statistic is a reduction over the steps,
    and numpy reduces a contiguous last axis about twenty times faster than a middle one
    (the minimum of 576 x 1250 steps x 2 tyres: 0.6 ms against 22 ms, measured). Flights
    are followed only on the tyres that are off the road at some step of the chunk."""

    def __init__(self, start_step, dt: float, n_rides: int = 1):
        # The first step counted: one for all rides, or one per ride.
        self.start_step = np.broadcast_to(np.asarray(start_step, dtype=np.int64), (n_rides,))
        self.dt = dt
        shape = (n_rides, 2)
        self.n = np.zeros(n_rides, dtype=np.int64)  # steps counted per ride
        self.off = np.zeros(shape, dtype=np.int64)
        self.run = np.zeros(shape, dtype=np.int64)  # current flight length [steps]
        self.longest = np.zeros(shape, dtype=np.int64)
        self.liftoffs = np.zeros(shape, dtype=np.int64)
        self.was_off = np.zeros(shape, dtype=bool)
        self.min_force = np.full(shape, np.inf)
        self.max_force = np.full(shape, -np.inf)

    def add(self, first_step: int, force: np.ndarray, rides=None) -> None:
        """Count steps ``first_step ...`` of the tyre forces ``force`` (len(rides), 2, n) [N]
        (front, rear) of the distinct rides ``rides`` (default all; (2, n) for one ride)."""
        force = np.asarray(force)
        if force.ndim == 2:
            force = force[None]
        r = np.arange(self.off.shape[0]) if rides is None else np.asarray(rides, dtype=np.intp)
        skips = np.maximum(0, self.start_step[r] - first_step)
        if r.size and np.any(skips != skips[0]):  # rides of different windows: one call each
            for skip in np.unique(skips):
                these = skips == skip
                self.add(first_step, force[these], r[these])
            return
        skip = int(skips[0]) if r.size else 0
        force = force[:, :, skip:]
        n = force.shape[2]
        if n == 0 or r.size == 0:
            return
        off = force <= 0.0
        count = np.count_nonzero(off, axis=2)  # (rides, 2)
        self.n[r] += n
        self.off[r] += count
        self.min_force[r] = np.minimum(self.min_force[r], force.min(axis=2))
        self.max_force[r] = np.maximum(self.max_force[r], force.max(axis=2))
        # A tyre on the road at every step adds no lift-off, and its flight (if one was
        # carried in) ended at the first step: its length is already in ``longest``.
        run_end = np.zeros((r.size, 2), dtype=np.int64)
        ride, tyre = np.nonzero(count)
        if ride.size:
            o = off[ride, tyre]  # (m, n): the tyres that fly in this chunk
            rr = r[ride]
            prev = np.concatenate([self.was_off[rr, tyre][:, None], o[:, :-1]], axis=1)
            self.liftoffs[rr, tyre] += np.count_nonzero(o & ~prev, axis=1)
            # Length of the flight at each step: steps since the last step on the road, the
            # steps before the first one continuing the carried flight.
            steps = np.arange(n)
            last_on = np.maximum.accumulate(np.where(o, -1, steps), axis=1)
            run = np.where(last_on < 0, steps + 1 + self.run[rr, tyre][:, None], steps - last_on)
            self.longest[rr, tyre] = np.maximum(self.longest[rr, tyre], run.max(axis=1))
            run_end[ride, tyre] = run[:, -1]
        self.run[r] = run_end
        self.was_off[r] = off[:, :, -1]

    def result(self, start_s: float, ride: int = 0) -> LiftOffStats:
        """The statistics of ride ``ride``."""
        return LiftOffStats(
            share_off_ground=self.off[ride] / max(int(self.n[ride]), 1),
            longest_flight_s=self.longest[ride] * self.dt,
            n_liftoffs=self.liftoffs[ride].copy(),
            min_tyre_force_n=self.min_force[ride].copy(),
            max_tyre_force_n=self.max_force[ride].copy(),
            start_s=start_s,
        )
