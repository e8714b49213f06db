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
    """Accumulates :class:`LiftOffStats` over chunks (flights may span chunk boundaries)."""

    def __init__(self, start_step: int, dt: float):
        self.start_step, self.dt = start_step, dt
        self.n = 0
        self.off = np.zeros(2, dtype=np.int64)
        self.run = np.zeros(2, dtype=np.int64)  # current flight length [steps]
        self.longest = np.zeros(2, dtype=np.int64)
        self.liftoffs = np.zeros(2, dtype=np.int64)
        self.was_off = np.zeros(2, dtype=bool)
        self.min_force = np.full(2, np.inf)
        self.max_force = np.full(2, -np.inf)

    def add(self, first_step: int, force: np.ndarray) -> None:
        skip = max(0, self.start_step - first_step)
        force = force[skip:]
        if force.shape[0] == 0:
            return
        off = force <= 0.0
        self.n += off.shape[0]
        self.off += off.sum(axis=0)
        self.min_force = np.minimum(self.min_force, force.min(axis=0))
        self.max_force = np.maximum(self.max_force, force.max(axis=0))
        for j in range(2):
            o = off[:, j]
            prev = np.concatenate([[self.was_off[j]], o[:-1]])
            self.liftoffs[j] += np.count_nonzero(o & ~prev)
            # Lengths of the runs of True, the first one continuing the carried run.
            edges = np.flatnonzero(np.diff(np.concatenate([[0], o.astype(np.int8), [0]])))
            starts, ends = edges[0::2], edges[1::2]
            lengths = ends - starts
            if lengths.size and starts[0] == 0:
                lengths[0] += self.run[j]
            elif self.run[j]:
                self.longest[j] = max(self.longest[j], self.run[j])
            if lengths.size:
                self.longest[j] = max(self.longest[j], lengths.max())
                self.run[j] = lengths[-1] if ends[-1] == o.shape[0] else 0
            else:
                self.run[j] = 0
            self.was_off[j] = o[-1]

    def result(self, start_s: float) -> LiftOffStats:
        return LiftOffStats(
            share_off_ground=self.off / max(self.n, 1),
            longest_flight_s=self.longest * self.dt,
            n_liftoffs=self.liftoffs.copy(),
            min_tyre_force_n=self.min_force,
            max_tyre_force_n=self.max_force,
            start_s=start_s,
        )
