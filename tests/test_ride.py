"""Rides: the numbers that must hold (linear regime, lift-off, divergence) and the plumbing."""

import copy
import dataclasses
import math

import numpy as np
import pytest

import porpoise.sim.ride as ride_module
from porpoise.models import (
    DEFAULT_TIMESTEP_S,
    Integrator,
    axle_transfer_functions,
    bundled_vehicle_names,
    load_vehicle,
    simulate_nonlinear,
    transmittance,
)
from porpoise.postproc import fit_steady_sine, settling_time_s
from porpoise.roads import HarmonicRoad, RandomRoad
from porpoise.sim import (
    COMMON_DATASETS,
    DATASET_UNITS,
    RideConfig,
    RideDivergedError,
    read_ride,
    run_ride,
    run_rides,
    write_ride,
)

STEP_RATE_HZ = 1.0 / DEFAULT_TIMESTEP_S

AMPLITUDE_M = 1e-3
SPEEDS_M_S = (2.0, 7.0, 15.0)
FREQS_HZ = (0.3, 1.0, 3.0, 6.0)  # plus each vehicle's pitch peak at each speed


def pitch_peak_hz(vehicle, speed_m_s):
    f = np.linspace(0.3, 6.0, 5701)
    return float(f[np.argmax(np.abs(transmittance(vehicle, f, speed_m_s)))])


@pytest.fixture(scope="module")
def base():
    return load_vehicle("base")


@pytest.mark.parametrize("name", bundled_vehicle_names())
def test_linear_regime_matches_transmittance(name):
    v = load_vehicle(name)
    cases = [(f, V) for V in SPEEDS_M_S for f in (*FREQS_HZ, pitch_peak_hz(v, V))]
    duration = math.ceil(settling_time_s(v, min(FREQS_HZ)) + 4 / min(FREQS_HZ) + 1.0)
    configs = [
        RideConfig(v, HarmonicRoad.from_frequency(f, V, AMPLITUDE_M), V, duration, 100.0)
        for f, V in cases
    ]
    for (f, V), r in zip(cases, run_rides(configs), strict=True):
        fit = fit_steady_sine(r.t_s, r.pitch_rad, f, settling_time_s(v, f))
        expected = transmittance(v, f, V) * AMPLITUDE_M
        # Error budget of the default (RK4, 1 ms): the road is held over each step at its
        # midpoint value, which is sinc(w dt / 2) ~ 1 - (w dt)^2 / 24 of the step's mean
        # (5.9e-5 at 6 Hz, measured 6.2e-5 there), plus the residual transient and the
        # integrator near the resonances (measured <= 2.1e-5); phase measured <= 0.0011 deg.
        hold = (2 * math.pi * f * DEFAULT_TIMESTEP_S) ** 2 / 24
        assert abs(fit.amplitude / abs(expected) - 1.0) <= 1.5 * hold + 4e-5, (name, f, V)
        phase_err = np.angle(np.exp(1j * (fit.phase_rad - np.angle(expected))))
        assert abs(phase_err) <= math.radians(3e-3), (name, f, V)


@pytest.mark.parametrize(
    ("name", "speed", "f"), [("v1", 10.0, 2.0), ("v2", 15.0, 2.0), ("v1", 10.0, 1.95)]
)
def test_linear_regime_where_front_and_rear_nearly_cancel(name, speed, f):
    # There |T| is 2.5-13 % of |T_x1| + |T_x2|, so the ride's error relative to |T| is 8-40
    # times its error relative to each axle's response: Euler at 0.5 ms missed 0.5 % here
    # (+2.2 %, -0.51 %, +0.59 %); the RK4 default must not.
    v = load_vehicle(name)
    tf = axle_transfer_functions(v, f)
    expected = transmittance(v, f, speed) * AMPLITUDE_M
    assert abs(expected) < 0.15 * (abs(tf["pitch_x1"]) + abs(tf["pitch_x2"])) * AMPLITUDE_M
    settle = settling_time_s(v, f) + v.wheelbase_m / speed
    r = run_ride(
        RideConfig(
            v,
            HarmonicRoad.from_frequency(f, speed, AMPLITUDE_M),
            speed,
            math.ceil(settle + 8.0),
            100.0,
        )
    )
    fit = fit_steady_sine(r.t_s, r.pitch_rad, f, settle)
    # The per-axle errors of the budget above (<= 4e-5 here) relative to |T|, which is 8-40
    # times smaller than the axle responses: measured 7.7e-5 and 0.003 degrees at most.
    assert abs(fit.amplitude / abs(expected) - 1.0) <= 2e-4
    phase_err = np.angle(np.exp(1j * (fit.phase_rad - np.angle(expected))))
    assert abs(phase_err) <= math.radians(0.01)


def test_unsprung_mass_does_not_move_linear_response(base):
    heavy = dataclasses.replace(
        base,
        front=dataclasses.replace(base.front, unsprung_mass_kg=1200.0),
        rear=dataclasses.replace(base.rear, unsprung_mass_kg=900.0, wheel_radius_m=0.6),
    )
    road = HarmonicRoad.from_frequency(1.79, 7.0, AMPLITUDE_M)
    light_ride, heavy_ride = run_rides([RideConfig(v, road, 7.0, 20.0) for v in (base, heavy)])
    # Totals are identical, so the only differences are rounding (measured 2e-15 of the peak).
    peak = np.max(np.abs(light_ride.pitch_rad))
    np.testing.assert_allclose(
        heavy_ride.pitch_rad, light_ride.pitch_rad, rtol=0, atol=1e-12 * peak
    )


def test_pitch_acceleration_equals_tyre_moment(base):
    # The rig computes its pitch acceleration as (a F1 - b F2) / J (no acceleration sensor:
    # it cost a fifth of a step). MuJoCo's own, the frameangacc sensor of the drive mode with
    # its switches off (the same tendons, the servo at the centre of gravity), is that.
    from porpoise.models import Mode

    road = HarmonicRoad.from_frequency(1.79, 12.0, 0.015)
    drive = run_ride(RideConfig(base, road, 12.0, 5.0, mode=Mode.DRIVE))
    moment = base.a * drive.tyre_force_n[:, 0] - base.b * drive.tyre_force_n[:, 1]
    # The same arithmetic up to the order of operations: round-off.
    scale = np.max(np.abs(drive.pitch_acc_rad_s2))
    np.testing.assert_allclose(drive.pitch_acc_rad_s2, moment / base.J, rtol=0, atol=1e-12 * scale)
    rig = run_ride(RideConfig(base, road, 12.0, 5.0))
    rig_moment = base.a * rig.tyre_force_n[:, 0] - base.b * rig.tyre_force_n[:, 1]
    assert np.array_equal(rig.pitch_acc_rad_s2, rig_moment / base.J)
    assert np.array_equal(rig.in_contact, rig.tyre_force_n > 0.0)


def test_nonlinear_regime_lift_off_against_scipy_reference(base):
    speed, f = 12.0, pitch_peak_hz(base, 12.0)
    road = HarmonicRoad.from_frequency(f, speed, 0.015)
    r = run_ride(RideConfig(base, road, speed, 25.0, stats_start_s=10.0))
    ref = simulate_nonlinear(base, road, speed, 25.0, stats_start_s=10.0)
    # With lift-off the response is only nearly periodic (slow amplitude modulation), so
    # both are fitted over the same window without the convergence refusal.
    fit = fit_steady_sine(r.t_s, r.pitch_rad, f, 10.0, convergence_rtol=math.inf)
    fit_ref = fit_steady_sine(ref.t_s, ref.pitch_rad, f, 10.0, convergence_rtol=math.inf)
    linear = abs(transmittance(base, f, speed)) * 0.015
    share = r.liftoff.share_off_ground
    assert share[0] > 0.2 and r.liftoff.longest_flight_s[0] > 0.1
    assert 0.25 < fit.amplitude / linear < 0.45  # "about a third" of the linear prediction
    # Same equations: the amplitudes agree to the integrators' tolerances (measured 4e-7).
    # The ride counts lift-off in whole steps: each flight's length is off by the difference
    # of two edge errors uniform on [0, dt), standard deviation dt / sqrt(6), independent
    # between flights; 3 sigma of their sum over the window (measured 5e-5 of 0.39).
    assert fit.amplitude == pytest.approx(fit_ref.amplitude, rel=1e-5)
    window_s = 25.0 - 10.0
    sigma = DEFAULT_TIMESTEP_S * math.sqrt(r.liftoff.n_liftoffs[0] / 6.0) / window_s
    assert abs(share[0] - ref.share_off_ground[0]) <= 3.0 * sigma
    assert r.liftoff.min_tyre_force_n[0] == 0.0


def test_diverging_ride_raises_clear_error(base):
    stiff = dataclasses.replace(base, front=dataclasses.replace(base.front, tyre_stiffness_n_m=5e9))
    road = HarmonicRoad.from_frequency(1.0, 5.0, AMPLITUDE_M)
    with pytest.raises(RideDivergedError, match=r"timestep_s = 0\.005.*use timestep_s <="):
        run_ride(RideConfig(stiff, road, 5.0, 5.0, timestep_s=5e-3))


def test_chunked_and_batched_rides_equal_single_call(base, monkeypatch):
    configs = [
        RideConfig(base, HarmonicRoad.from_frequency(f, 9.0, 0.015), 9.0, 6.0, stats_start_s=1.0)
        for f in (1.2, 1.79)
    ]
    batch = run_rides(configs, nthread=2)
    monkeypatch.setattr(ride_module, "CHUNK_STEPS", 777)  # not a multiple of anything
    for config, together in zip(configs, batch, strict=True):
        alone = run_ride(config)
        for key, value in together.datasets().items():
            assert np.array_equal(value, alone.datasets()[key]), key
        assert together.liftoff.to_attrs() == alone.liftoff.to_attrs()


def test_decimation_picks_exact_step_samples(base):
    road = HarmonicRoad.from_frequency(1.79, 12.0, 0.015)
    fine = run_ride(RideConfig(base, road, 12.0, 3.0, output_rate_hz=STEP_RATE_HZ))
    coarse = run_ride(RideConfig(base, road, 12.0, 3.0, output_rate_hz=200.0))
    assert np.array_equal(coarse.pitch_rad, fine.pitch_rad[:: round(STEP_RATE_HZ / 200.0)])
    np.testing.assert_allclose(coarse.t_s, np.arange(600) / 200.0, rtol=0, atol=1e-12)


def test_liftoff_statistics_seen_at_step_rate(base):
    road = HarmonicRoad.from_frequency(1.79, 12.0, 0.015)
    r = run_ride(RideConfig(base, road, 12.0, 10.0, output_rate_hz=STEP_RATE_HZ))
    off = ~r.in_contact  # every step: the step-rate statistics must agree exactly
    np.testing.assert_allclose(r.liftoff.share_off_ground, off.mean(axis=0), rtol=0, atol=1e-15)
    liftoffs = np.count_nonzero(off[1:] & ~off[:-1], axis=0)
    assert np.array_equal(r.liftoff.n_liftoffs, liftoffs)


def test_config_validation_names_the_field(base):
    road = HarmonicRoad(10.0)
    with pytest.raises(ValueError, match="output_rate_hz"):
        RideConfig(base, road, 5.0, 10.0, output_rate_hz=300.0)
    with pytest.raises(ValueError, match="duration_s"):
        RideConfig(base, road, 5.0, 1.00001)
    with pytest.raises(ValueError, match="speed_m_s"):
        RideConfig(base, road, -1.0, 10.0)
    with pytest.raises(TypeError, match="integrator"):
        RideConfig(base, road, 5.0, 10.0, integrator="RK4")


def test_random_road_ride_starts_at_rest_on_the_road(base):
    road = RandomRoad.paper(3, length_m=100.0)
    config = RideConfig(base, road, 12.0, 5.0, start_distance_m=base.wheelbase_m)
    r = run_ride(config)
    h, rate = config.wheel_inputs(np.array([0.0]))
    assert r.pitch_rad[0] == pytest.approx((h[0, 0] - h[0, 1]) / base.wheelbase_m, abs=1e-15)
    # Spring at its static load; the damper sees the road rate under a body at rest. The
    # control of step 0 is the road at t = 0 (Euler) or at the half step (RK4, sim.ride).
    t_ctrl = 0.5 * config.timestep_s if config.integrator is Integrator.RK4 else 0.0
    hc, rc = config.wheel_inputs(np.array([t_ctrl]))
    static = base.m * 9.81 * base.b / base.wheelbase_m
    expected = static + base.k1 * (hc[0, 0] - h[0, 0]) + base.c1 * rc[0, 0]
    assert r.tyre_force_n[0, 0] == pytest.approx(expected, rel=1e-12)
    assert np.all(np.isfinite(r.pitch_rad))


def test_hdf5_round_trip(base, tmp_path):
    r = run_ride(RideConfig(base, HarmonicRoad.from_frequency(1.79, 12.0, 0.015), 12.0, 4.0))
    path = write_ride(tmp_path / "ride.h5", r)
    back = read_ride(path)
    for key, value in r.datasets().items():
        assert np.array_equal(back.datasets[key], value) and back.datasets[key].dtype == value.dtype
    assert back.datasets["in_contact"].dtype == bool
    assert back.units["tyre_force_n"] == "N" and back.units["pitch_acc_rad_s2"] == "rad/s^2"
    assert back.config == r.config.to_attrs()
    assert back.liftoff == r.liftoff.to_attrs()


def test_drive_ride_file_carries_units_of_every_dataset(base, tmp_path):
    # Issue 8: a drive-mode ride crashed the writer (KeyError: 'position_m').
    from porpoise.models import DriveOptions, Mode

    opts = DriveOptions(wheel_radius=True, horizontal_forces=True)
    road = HarmonicRoad.from_frequency(1.79, 12.0, 0.015)
    r = run_ride(RideConfig(base, road, 12.0, 1.0, mode=Mode.DRIVE, drive=opts))
    back = read_ride(write_ride(tmp_path / "drive.h5", r))
    assert set(back.datasets) == set(r.datasets()) > set(COMMON_DATASETS)
    assert back.units == {name: DATASET_UNITS[name] for name in r.datasets()}
    for key, value in r.datasets().items():
        assert np.array_equal(back.datasets[key], value), key
    assert back.config["integrator"] == "RK4" and back.config["mode"] == "DRIVE"


def test_road_input_reads_tyre_gains_from_the_model(base):
    # The compiled model is the one source of truth for k and c: change them in the model
    # and the road control follows.
    from porpoise.sim.road_input import RigInput

    road = HarmonicRoad.from_frequency(1.5, 6.0, 0.01)
    inp = RigInput(RideConfig(base, road, 6.0, 1.0))
    # Rides of one vehicle share one compiled model (read only): change a copy of it.
    shared = inp.model
    inp.model = copy.copy(shared)
    t = np.linspace(0.0, 1.0, 7)
    h, rate = inp.config.wheel_inputs(t)
    before = inp.controls(t)
    np.testing.assert_allclose(before[:, 0], base.k1 * h[:, 0] + base.c1 * rate[:, 0], rtol=1e-15)
    act = inp.model.actuator("front_tyre")
    act.biasprm[1], act.biasprm[2] = -2.0 * base.k1, -3.0 * base.c1
    after = inp.controls(t)
    np.testing.assert_allclose(
        after[:, 0], 2.0 * base.k1 * h[:, 0] + 3.0 * base.c1 * rate[:, 0], rtol=1e-15
    )
    assert np.array_equal(after[:, 1], before[:, 1])
    assert RigInput(RideConfig(base, road, 6.0, 1.0)).model is shared


@pytest.mark.parametrize("mode", ["rig", "drive", "fiala"])
def test_series_are_the_shown_models_sensors(base, mode, monkeypatch):
    # The engine steps a model without the joint sensors and reads bounce, pitch, rates,
    # travel and spins from the state at each step's start (porpoise.models.state_column).
    # Whatever the chunks: every recorded series is, to the bit, the sensor of the model a
    # user sees (build_model), stepped alone over the whole ride, at the output steps.
    import mujoco
    from mujoco import rollout

    from porpoise.models import SENSORS, Mode, build_model, sensor_columns
    from porpoise.sim.road_input import control_time_s, road_input

    mode = Mode(mode)
    road = HarmonicRoad.from_frequency(1.79, 12.0, 0.015)
    config = RideConfig(base, road, 12.0, 3.0, output_rate_hz=200.0, mode=mode)
    monkeypatch.setattr(ride_module, "CHUNK_STEPS", 777)  # chunks start between samples
    ride = run_ride(config)
    shown = build_model(base, mode=mode)
    inp = road_input(config)
    ctrl = inp.controls(control_time_s(config, 0, config.n_steps))[None]
    state0 = inp.initial_state()[None]
    _, sensordata = rollout.rollout(
        shown, mujoco.MjData(shown), state0, ctrl, control_spec=inp.control_spec
    )
    columns = sensor_columns(shown)
    picked = sensordata[0, :: config.decimation]
    assert np.array_equal(ride.bounce_m, picked[:, columns["bounce_m"]])
    assert np.array_equal(ride.pitch_rad, picked[:, columns["pitch_rad"]])
    assert np.array_equal(ride.pitch_rate_rad_s, picked[:, columns["pitch_rate_rad_s"]])
    assert np.ptp(ride.pitch_rad) > 0.01  # it moves
    if mode is not Mode.RIG:
        assert np.array_equal(ride.extra["position_m"], picked[:, columns["position_m"]])
        assert np.array_equal(ride.extra["speed_m_s"], picked[:, columns["speed_m_s"]])
    if mode is Mode.FIALA:
        spin = picked[:, [columns["front_spin_rad_s"], columns["rear_spin_rad_s"]]]
        want = spin - picked[:, columns["pitch_rate_rad_s"]][:, None]
        assert np.array_equal(ride.extra["wheel_spin_rad_s"], want)
    assert {s.name for s in SENSORS if mode in s.modes and s.is_joint} <= set(columns)


def test_suggested_output_rate_is_accepted():
    # 3 ms steps: 333.33 Hz / 2. The message suggested "166.667 Hz", which its own 1e-6 test
    # refused; the suggestion now has the digits to pass it.
    import re

    base = load_vehicle("base")
    road = HarmonicRoad.from_frequency(1.0, 8.0, 0.001)
    with pytest.raises(ValueError, match="divided by a whole number") as refused:
        RideConfig(base, road, 8.0, 3.0, 166.667, timestep_s=0.003)
    suggested = float(re.search(r"\(e\.g\. ([0-9.]+) Hz\)", str(refused.value)).group(1))
    assert RideConfig(base, road, 8.0, 3.0, suggested, timestep_s=0.003).output_rate_hz == suggested


def test_ride_summary_shows_small_angles():
    # A 1e-9 m road's response printed "pitch RMS 0.000 mrad": below 0.1 mrad three
    # significant digits, above it three decimals as before.
    from porpoise.postproc.analysis.ride_summary import RideSummary

    def line(rms):
        return RideSummary(rms, None, "no fit", np.zeros(2), np.zeros(2)).line()

    assert line(7.4e-10).startswith("pitch RMS 7.4e-07 mrad;")
    assert line(3.2e-5).startswith("pitch RMS 0.032 mrad;")
    assert line(0.024488).startswith("pitch RMS 24.488 mrad;")
    assert line(0.0).startswith("pitch RMS 0.000 mrad;")
