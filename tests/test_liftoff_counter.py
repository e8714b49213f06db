"""The lift-off counter of the ride engine against a step-by-step count of the same forces."""

import numpy as np

from porpoise.sim.liftoff import LiftOffCounter


def _count_step_by_step(force: np.ndarray, start: int, dt: float) -> dict:
    """One ride's statistics from its forces (2, n) [N] at steps >= ``start``, one step at a
    time: a lift-off is a step off the road after one on it (or the window's first step)."""
    out = {"off": [], "longest": [], "liftoffs": [], "min": [], "max": []}
    for f in force[:, start:]:
        off = run = longest = liftoffs = 0
        prev = False
        for x in f:
            if x <= 0.0:
                off += 1
                run += 1
                liftoffs += not prev
                longest = max(longest, run)
            else:
                run = 0
            prev = x <= 0.0
        out["off"].append(off / max(f.size, 1))
        out["longest"].append(longest * dt)
        out["liftoffs"].append(liftoffs)
        out["min"].append(f.min())
        out["max"].append(f.max())
    return out


def _flights(rng, n: int) -> np.ndarray:
    """Forces (2, n) [N] on and off the road in runs of 1-300 steps, some across chunks."""
    force = rng.uniform(1.0, 5e4, (2, n))
    for tyre in range(2):
        at = 0
        while at < n:
            length = int(rng.integers(1, 300))
            if rng.random() < 0.4:
                force[tyre, at : at + length] = 0.0
            at += length
    force[1, : n // 3] = rng.uniform(1.0, 5e4, n // 3)  # a tyre that stays on for a while
    return force


def test_chunked_counts_equal_a_step_by_step_count():
    rng = np.random.default_rng(7)
    dt, n_rides, n = 1e-3, 6, 4000
    forces = [_flights(rng, n) for _ in range(n_rides)]
    forces[2][:] = rng.uniform(1.0, 5e4, (2, n))  # never off the road
    forces[3][0] = 0.0  # the front never on it
    start = np.array([0, 10, 999, 1000, 3999, 250])
    ends = np.array([n, n, 2500, n, n, 1234])  # rides that end early are no longer added
    counter = LiftOffCounter(start, dt, n_rides)
    bounds = np.unique(np.r_[0, rng.integers(1, n, 12), 1000, 2500, n])
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        going = [i for i in range(n_rides) if ends[i] > lo]
        for stop in sorted({min(hi, ends[i]) for i in going}):  # as the engine: by steps kept
            these = [i for i in going if min(hi, ends[i]) == stop]
            counter.add(int(lo), np.stack([forces[i][:, lo:stop] for i in these]), these)
    for i in range(n_rides):
        got = counter.result(start[i] * dt, i)
        want = _count_step_by_step(forces[i][:, : ends[i]], start[i], dt)
        np.testing.assert_array_equal(got.n_liftoffs, want["liftoffs"])
        np.testing.assert_array_equal(got.longest_flight_s, want["longest"])
        np.testing.assert_array_equal(got.share_off_ground, want["off"])
        np.testing.assert_array_equal(got.min_tyre_force_n, want["min"])
        np.testing.assert_array_equal(got.max_tyre_force_n, want["max"])
    assert counter.result(0.0, 2).n_liftoffs.tolist() == [0, 0]
    assert counter.result(0.0, 3).share_off_ground[0] == 1.0


def test_one_ride_takes_its_forces_without_the_ride_axis():
    rng = np.random.default_rng(3)
    force = _flights(rng, 3000)
    one, many = LiftOffCounter(100, 1e-3), LiftOffCounter(100, 1e-3)
    for lo in range(0, 3000, 700):
        one.add(lo, force[:, lo : lo + 700])
        many.add(lo, force[None, :, lo : lo + 700], [0])
    assert one.result(0.1).to_attrs() == many.result(0.1).to_attrs()
    assert one.result(0.1).n_liftoffs.sum() > 5  # the test has flights to count
