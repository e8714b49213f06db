"""Divergence that means divergence (issue 9, item 11), and the time step judged before a ride.

- A road that climbs is not a divergence: bounce and pitch are judged against the road under
  the wheels.
- A model too stiff for its step (closed form: the integrator's one-step map on the
  linearised vehicle) is told apart from an input that throws the vehicle out of range.
- A MuJoCo warning is reported at the step it happened, not at the end of the chunk, and
  MuJoCo writes no MUJOCO_LOG.TXT into the working directory.
"""

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from porpoise.models import Integrator, Mode, load_vehicle, modes
from porpoise.roads import HarmonicRoad, MeasuredRoad, write_profile_csv
from porpoise.sim import (
    DivergenceCause,
    RideConfig,
    RideDivergedError,
    run_ride,
    setting_warnings,
    step_check,
)
from porpoise.sim.ride import CHUNK_STEPS
from porpoise.sim.road_input import control_time_s, road_input


@pytest.fixture(scope="module")
def base():
    return load_vehicle("base")


def _with(vehicle, **front):
    return dataclasses.replace(vehicle, front=dataclasses.replace(vehicle.front, **front))


def test_a_climbing_road_is_not_a_divergence(base, tmp_path):
    # A 1 % grade: after 25 s at 10 m/s the road, and the vehicle on it, are 2.5 m up (main
    # called this "diverged ... the time step is too large" at 2 m).
    x = np.arange(0.0, 300.0, 0.1)
    write_profile_csv(tmp_path / "grade.csv", x, 0.01 * x)
    road = MeasuredRoad(tmp_path / "grade.csv")
    r = run_ride(RideConfig(base, road, 10.0, 25.0, start_distance_m=base.wheelbase_m))
    assert r.bounce_m[-1] > 2.2
    # On the road, to the static solution's accuracy: a constant grade is a ramp input, whose
    # steady bounce error is c v / k per axle (11400 * 0.1 / 1.1e6 = 1 mm).
    z_road = (base.b * r.road_m[:, 0] + base.a * r.road_m[:, 1]) / base.wheelbase_m
    assert np.max(np.abs(r.bounce_m - z_road)[r.t_s > 5.0]) < 2e-3


def test_too_stiff_for_the_step_names_the_fastest_mode(base):
    # c = 1e9 N s/m: an overdamped mode at |lambda| = c (1/m + a^2/J) ~ 1.8e5 1/s; RK4 at
    # 1 ms is unstable (main blamed a 2.2 Hz mode and "explicit integration above 0.14 s").
    stiff = _with(base, tyre_damping_n_s_m=1e9)
    road = HarmonicRoad.from_frequency(1.0, 5.0, 0.015)
    with pytest.raises(RideDivergedError) as err:
        run_ride(RideConfig(stiff, road, 5.0, 5.0))
    e = err.value
    assert e.cause is DivergenceCause.STEP
    assert "overdamped mode (the tyre damping)" in str(e) and "integrator implicitfast" in str(e)
    assert e.step < 1000 and e.time_s == pytest.approx(e.step * 1e-3)
    assert f"at step {e.step} " in str(e) and e.check in str(e)


def test_stiff_tyres_at_a_coarse_step_name_the_mode_and_the_stable_step(base):
    # k1 = 5e9 N/m: a 144 Hz mode, RK4 stable for w dt < 2.83 (2.83 / (2 pi 144) = 3.1 ms).
    stiff = _with(base, tyre_stiffness_n_m=5e9)
    check = step_check(stiff, 5e-3, Integrator.RK4)
    assert not check.stable
    w = 2.0 * math.pi * float(np.max(modes(stiff).freq_hz))
    # RK4's stability boundary on the imaginary axis is 2 sqrt(2); light damping moves it
    # by under 1 %.
    assert check.stable_below_s == pytest.approx(2.0 * math.sqrt(2.0) / w, rel=0.01)
    road = HarmonicRoad.from_frequency(1.0, 5.0, 1e-3)
    with pytest.raises(RideDivergedError, match=r"timestep_s = 0\.005.*use timestep_s <="):
        run_ride(RideConfig(stiff, road, 5.0, 5.0, timestep_s=5e-3))


def test_step_check_predicts_mujoco(base):
    # The closed-form growth per step against MuJoCo itself, on either side of the limit of
    # each integrator (k = 1e9 N/m: limits 6.7 ms RK4, 4.7 ms Euler and implicitfast).
    stiff = _with(base, tyre_stiffness_n_m=1e9)
    stiff = dataclasses.replace(stiff, rear=dataclasses.replace(stiff.rear, tyre_stiffness_n_m=1e9))
    road = HarmonicRoad.from_frequency(1.0, 10.0, 1e-4)
    for integrator, stable_dt, unstable_dt in (
        (Integrator.RK4, 0.00625, 0.008),
        (Integrator.EULER, 0.004, 0.005),
    ):
        assert step_check(stiff, stable_dt, integrator).stable
        assert not step_check(stiff, unstable_dt, integrator).stable
        ok = run_ride(RideConfig(stiff, road, 10.0, 4.0, 1.0 / stable_dt, stable_dt, integrator))
        assert np.max(np.abs(ok.pitch_rad)) < 1e-3  # a 0.1 mm road: microradians
        try:
            bad = run_ride(
                RideConfig(stiff, road, 10.0, 4.0, 1.0 / unstable_dt, unstable_dt, integrator)
            )
        except RideDivergedError as e:
            assert e.cause is DivergenceCause.STEP
        else:  # the tyres lift off and bound the growth: still 1000 times too large
            assert np.max(np.abs(bad.pitch_rad)) > 1e-1


def test_a_wild_road_is_not_blamed_on_the_step(base):
    # 3 m of harmonic amplitude throws the vehicle off: the step is fine for it.
    road = HarmonicRoad.from_frequency(1.0, 12.0, 3.0)
    with pytest.raises(RideDivergedError) as err:
        run_ride(RideConfig(base, road, 12.0, 5.0))
    assert err.value.cause is DivergenceCause.INPUT
    assert "not the time step" in str(err.value) and "relative to the road" in err.value.check


def test_a_vehicle_that_cannot_stand_is_named(base):
    # a = 0: the rear axle carries no static load; the vehicle tips over the front axle.
    tipped = _with(base, distance_m=0.0)
    road = HarmonicRoad.from_frequency(1.79, 12.0, 0.015)
    with pytest.raises(RideDivergedError) as err:
        run_ride(RideConfig(tipped, road, 12.0, 12.0))
    assert err.value.cause is DivergenceCause.INPUT
    assert "cannot stand on both axles" in str(err.value) and "rear 0 N" in str(err.value)


def test_a_mujoco_warning_is_reported_at_its_step(base, tmp_path, monkeypatch):
    # c = 1e12 N s/m at 5 ms: MuJoCo's warnings (huge control, then accelerations) come within
    # a few steps; the error names that step, which a plain mj_step loop confirms (main gave
    # the end of the 20 000-step chunk).
    monkeypatch.chdir(tmp_path)
    wild = _with(base, tyre_damping_n_s_m=1e12)
    config = RideConfig(wild, HarmonicRoad.from_frequency(1.0, 5.0, 0.015), 5.0, 150.0, 200.0, 5e-3)
    with pytest.raises(RideDivergedError) as err:
        run_ride(config)
    inp = road_input(config)
    m = inp.model
    d = mujoco.MjData(m)
    mujoco.mj_setState(m, d, inp.initial_state(), mujoco.mjtState.mjSTATE_FULLPHYSICS)
    for k in range(1, 100):
        d.ctrl[:] = inp.controls(control_time_s(config, k - 1, 1))[0]
        mujoco.mj_step(m, d)
        if any(w.number for w in d.warning):
            break
    assert err.value.step == k < CHUNK_STEPS
    assert "MuJoCo warning" in err.value.check
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_questionable_settings_warn(base):
    # The three: a 0.05 s step, a 900 Hz input at 1 ms, k = 1e9 N/m at 1 ms.
    assert any("8.91 steps per period" in w for w in setting_warnings(base, 0.05, Integrator.RK4))
    hold = setting_warnings(base, 1e-3, Integrator.RK4, input_freq_hz=[900.0], output_rate_hz=1e3)
    assert any("89.1 % of its amplitude" in w for w in hold)
    assert any("Nyquist" in w for w in hold)
    stiff = _with(base, tyre_stiffness_n_m=1e9)
    assert any("steps per period" in w for w in setting_warnings(stiff, 1e-3, Integrator.RK4))
    # The validated defaults of every integrator give none (docs: Euler errs 0.4 % at 1 ms).
    for integrator in Integrator:
        assert setting_warnings(base, 1e-3, integrator, Mode.DRIVE, [1.79], 100.0) == []


def test_road_bounds_hold_and_limits_follow_from_them(base):
    # The ride engine skips the step-by-step road check where |bounce| and |pitch| are
    # within road_limits: that rests on |h| <= height_bound_m everywhere (sampled here on
    # 20 000 points a road, where the bound is attained to round-off), and on the road
    # under the wheels being within H and 2 H/(a + b).
    from porpoise.roads import RampedRoad, RandomRoad, RoadSpectrum, sweep_continuation
    from porpoise.sim.divergence import MAX_BOUNCE_M, MAX_PITCH_RAD, road_limits

    harmonic = HarmonicRoad(wavelength_m=3.7, amplitude_m=0.015, phase_rad=0.4)
    spliced = sweep_continuation(RampedRoad(harmonic, 10.0), 2.1, 30.0, base.wheelbase_m)
    s = np.linspace(-5.0, 60.0, 20_000)
    for road in (harmonic, RampedRoad(harmonic, 10.0), spliced):
        bound = road.height_bound_m()
        assert bound == 0.015
        assert np.max(np.abs(road.height_m(s))) <= bound
        assert np.max(np.abs(road.height_m(s))) > bound * (1 - 1e-6)
        h, _ = RideConfig(base, road, 8.0, 5.0).wheel_inputs(s / 8.0)
        assert np.max(np.abs(base.b * h[:, 0] + base.a * h[:, 1])) / base.wheelbase_m <= bound
        assert np.max(np.abs(h[:, 0] - h[:, 1])) / base.wheelbase_m <= 2 * bound / base.wheelbase_m
    random = RandomRoad(RoadSpectrum(gd_n0_m3=1.55e-4), length_m=100.0, seed=1)
    assert random.height_bound_m() is None  # no cheap bound: checked against the road
    limits = road_limits([RideConfig(base, harmonic, 8.0, 5.0), RideConfig(base, random, 8.0, 5.0)])
    np.testing.assert_allclose(
        limits[0], [MAX_BOUNCE_M - 0.015, MAX_PITCH_RAD - 0.03 / base.wheelbase_m], rtol=1e-15
    )
    assert np.all(limits[1] == -np.inf)


def test_the_quick_range_check_defers_to_the_exact_one(base):
    # A 1.2 m, 250 m harmonic road at 10 m/s (0.04 Hz): the vehicle rides up and down with
    # it, beyond the quick limit |bounce| <= 2 - 1.2 m, yet never 2 m off the road under its
    # wheels, so the exact check (which the quick one defers to) passes it.
    from porpoise.sim.divergence import chunk_within_limits, road_limits

    config = RideConfig(base, HarmonicRoad(wavelength_m=250.0, amplitude_m=1.2), 10.0, 30.0)
    r = run_ride(config)
    limit = road_limits([config])[0]
    assert np.max(np.abs(r.bounce_m)) > limit[0]
    # The quick check's own refusals: a warning, a time that does not advance, a ride
    # beyond its limits; and its pass.
    limit = road_limits([RideConfig(base, HarmonicRoad(3.7, 0.015), 10.0, 1.0)])[0]
    n, dt = 4, 1e-3
    t = (1 + np.arange(n))[None, :] * dt
    fine = np.array([[0.1, 0.01]])
    assert chunk_within_limits([], t, fine, limit[None], 0, n, dt)
    assert not chunk_within_limits([], t, np.array([[limit[0] + 1e-9, 0.0]]), limit[None], 0, n, dt)
    assert not chunk_within_limits([], t[:, ::-1], fine, limit[None], 0, n, dt)
    m = mujoco.MjModel.from_xml_string("<mujoco/>")
    d = mujoco.MjData(m)
    d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number = 1
    assert not chunk_within_limits([d], t, fine, limit[None], 0, n, dt)
