"""Stopping harmonic rides at steady state (porpoise.sim.steady_stop)."""

import math

import numpy as np
import pytest

from porpoise.models import load_vehicle, slowest_time_constant_s
from porpoise.postproc import fit_steady_sine
from porpoise.roads import HarmonicRoad
from porpoise.sim import RideConfig, SteadyStop, run_rides
from porpoise.sim.steady_stop import _fundamental


@pytest.fixture(scope="module")
def base():
    return load_vehicle("base")


def _settle(v, speed):
    return math.ceil(10 * (v.wheelbase_m / speed + 7 * slowest_time_constant_s(v))) / 10


def test_fundamental_ignores_harmonics_and_window_phase():
    # A periodic signal with 2nd and 3rd harmonics over a window that is not whole periods:
    # the fundamental comes out exact (to round-off), whatever the window's start. Sign:
    # y = Re(C exp(j w t)), so 2 cos(w t - 0.4) is C = 2 exp(-0.4 j).
    f = 1.7
    for start in (0.0, 0.123, 0.31):
        t = start + np.arange(300) / 200.0
        w = 2 * math.pi * f
        y = 0.3 + 2.0 * np.cos(w * t - 0.4) + 0.5 * np.sin(2 * w * t) + 0.2 * np.cos(3 * w * t)
        assert _fundamental(t, y, f) == pytest.approx(2.0 * complex(math.cos(0.4), -math.sin(0.4)))


def test_rule_arguments_and_window():
    assert SteadyStop(0.3, 5.0).window_s == pytest.approx(2 / 0.3)  # two periods
    assert SteadyStop(3.0, 5.0).window_s == pytest.approx(1.0)  # three periods: 1 s
    for bad in (dict(frequency_hz=0.0), dict(rtol=-1.0), dict(settle_s=math.nan)):
        with pytest.raises(ValueError, match=next(iter(bad))):
            SteadyStop(**({"frequency_hz": 1.0, "settle_s": 1.0} | bad))


@pytest.mark.parametrize(("speed", "f", "amp"), [(4.0, 0.5, 0.015), (2.0, 3.0, 0.015)])
def test_stopped_ride_is_the_fixed_ride_cut_short(base, speed, f, amp):
    settle = _settle(base, speed)
    config = RideConfig(base, HarmonicRoad.from_frequency(f, speed, amp), speed, settle + 14.0,
                        stats_start_s=settle)  # fmt: skip
    full, stopped = run_rides([config, config], stops=[None, SteadyStop(f, settle)])
    rec = stopped.stop
    assert rec.rule == "steady" and rec.error <= 1e-4 and rec.stopped_s < config.duration_s
    assert full.stop.rule == "duration" and math.isnan(full.stop.error)
    # The series are the fixed ride's up to the stop, bit for bit; the final state and the
    # lift-off statistics are those of a ride of that duration.
    n = stopped.t_s.size
    assert np.array_equal(stopped.pitch_rad, full.pitch_rad[:n])
    assert stopped.t_s[-1] + 1 / config.output_rate_hz == pytest.approx(rec.stopped_s)
    short = run_rides([RideConfig(base, config.road, speed, rec.stopped_s, stats_start_s=settle)])[
        0
    ]
    assert np.array_equal(stopped.final_state, short.final_state)
    assert stopped.liftoff.to_attrs() == short.liftoff.to_attrs()
    # The steady amplitude from the shorter record: the windows agreed to 1e-4; what is left
    # of the transient in the fit from settle_s on is of that order (measured 2e-6 and 5e-5).
    fit = [
        fit_steady_sine(r.t_s, r.pitch_rad, f, settle, convergence_rtol=math.inf).amplitude
        for r in (full, stopped)
    ]
    assert fit[1] == pytest.approx(fit[0], rel=3e-4)


def test_stop_does_not_depend_on_the_batch(base):
    # Where a ride stops is decided on its own record: alone, or packed with rides that stop
    # elsewhere or never, it stops at the same sample with the same series.
    speed = 12.0
    settle = _settle(base, speed)
    inputs = ((1.0, 0.015), (1.79, 0.015), (2.0, 0.015), (3.0, 0.005))
    configs = [
        RideConfig(base, HarmonicRoad.from_frequency(f, speed, a), speed, settle + 14.0,
                   stats_start_s=settle)
        for f, a in inputs
    ]  # fmt: skip
    stops = [SteadyStop(f, settle) for f, _ in inputs]
    together = run_rides(configs, stops=stops, vehicles_per_model=4)
    for config, rule, r in zip(configs, stops, together, strict=True):
        alone = run_rides([config], stops=[rule], vehicles_per_model=1)[0]
        assert r.stop == alone.stop
        assert np.array_equal(r.pitch_rad, alone.pitch_rad)
        # Also after the rides that stopped left the model (the rest go on in a smaller one).
        assert np.array_equal(r.final_state, alone.final_state)
        assert r.liftoff.to_attrs() == alone.liftoff.to_attrs()
    # 1.79 Hz with 15 mm: the front tyre off the road 40 % of the time, no steady
    # period-1 response (measured change 0.83 between windows): it runs its duration.
    assert together[1].stop.rule == "duration" and together[1].stop.error > 0.1
    assert together[0].stop.rule == "steady"


@pytest.mark.parametrize(("freq_hz", "rate_hz"), [(0.3, 100.0), (0.7, 100.0), (1.3, 200.0)])
def test_a_stopped_record_holds_the_fits_whole_periods(freq_hz, rate_hz):
    # The check times are rounded up to the output grid: a ride stopped there holds 2 windows
    # (>= 4 whole periods) after the settle time, what the analysis's fit needs. Rounded to
    # the nearest sample, 0.3 Hz at 1 m/s ended 3 ms short and the report crashed.
    for settle in (13.7, 2.0, 0.35):
        rule = SteadyStop(freq_hz, settle)
        for k, sample in enumerate(rule.check_samples(rate_hz, 100_000)[:3], start=2):
            t = np.arange(sample) / rate_hz
            y = np.sin(2 * math.pi * freq_hz * t)
            fit = fit_steady_sine(t, y, freq_hz, settle, convergence_rtol=np.inf)
            assert fit.n_periods >= 4
            # The record ends (one sample after its last) at t_k or less than a sample later.
            end = sample / rate_hz
            assert (
                settle + k * rule.window_s <= end + 1e-12 < settle + k * rule.window_s + 1 / rate_hz
            )
