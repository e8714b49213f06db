"""The MJCF vehicle: names, exact mass and inertia, static equilibrium, natural frequencies."""

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from mujoco import rollout

from porpoise.models import (
    DEFAULT_TIMESTEP_S,
    SENSORS,
    DriveOptions,
    Integrator,
    Mode,
    build_mjcf,
    build_model,
    element_names,
    load_vehicle,
    modes,
    sensor_column,
    sensor_columns,
    state_column,
    static_axle_loads,
    tyre_gains,
)

ELEMENT_NAMES = element_names()

_OBJ = {
    "body": mujoco.mjtObj.mjOBJ_BODY,
    "joint": mujoco.mjtObj.mjOBJ_JOINT,
    "geom": mujoco.mjtObj.mjOBJ_GEOM,
    "tendon": mujoco.mjtObj.mjOBJ_TENDON,
    "actuator": mujoco.mjtObj.mjOBJ_ACTUATOR,
    "sensor": mujoco.mjtObj.mjOBJ_SENSOR,
}


def with_unsprung(vehicle, front_kg=900.0, rear_kg=650.0):
    return dataclasses.replace(
        vehicle,
        front=dataclasses.replace(vehicle.front, unsprung_mass_kg=front_kg),
        rear=dataclasses.replace(vehicle.rear, unsprung_mass_kg=rear_kg, wheel_radius_m=0.65),
    )


@pytest.fixture(scope="module")
def base():
    return load_vehicle("base")


def test_every_element_is_named(base):
    model = build_model(with_unsprung(base))
    counts = {
        "body": model.nbody,
        "joint": model.njnt,
        "geom": model.ngeom,
        "tendon": model.ntendon,
        "actuator": model.nu,
        "sensor": model.nsensor,
    }
    for kind, n in counts.items():
        names = tuple(mujoco.mj_id2name(model, _OBJ[kind], i) for i in range(n))
        assert names == ELEMENT_NAMES[kind], kind


def test_visual_geoms_do_not_collide(base):
    model = build_model(base)
    assert np.all(model.geom_contype == 0) and np.all(model.geom_conaffinity == 0)
    wheel = model.geom("front_wheel")
    assert wheel.size[0] == base.front.wheel_radius_m


@pytest.mark.parametrize("unsprung", [False, True])
@pytest.mark.parametrize("pitch_rad", [0.0, 0.05])
def test_total_mass_cg_and_pitch_inertia_exact(base, unsprung, pitch_rad):
    v = with_unsprung(base) if unsprung else base
    model = build_model(v)
    data = mujoco.MjData(model)
    data.qpos[model.joint("pitch").qposadr[0]] = pitch_rad
    mujoco.mj_forward(model, data)
    chassis = model.body("chassis").id
    # Exact up to rounding (1e-12).
    assert model.body_subtreemass[chassis] == pytest.approx(v.m, rel=1e-12)
    np.testing.assert_allclose(data.subtree_com[chassis], data.xpos[chassis], atol=1e-12)
    mass_matrix = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, mass_matrix)
    # Joint-space inertia diag(m, J): bounce and pitch about the CG decouple exactly.
    np.testing.assert_allclose(mass_matrix, np.diag([v.m, v.J]), rtol=1e-12, atol=1e-9)
    # One rigid body per vehicle: the axles' unsprung mass is inside the file's totals.
    assert model.nbody == 2 and model.body("chassis").mass[0] == v.m


def test_too_small_inertia_for_the_wheels_is_refused(base):
    # The Fiala model's wheels are bodies of their own: the chassis keeps J less theirs.
    v = dataclasses.replace(with_unsprung(base, 3000.0, 3000.0), pitch_inertia_kg_m2=1000.0)
    with pytest.raises(ValueError, match="pitch_inertia_kg_m2"):
        build_mjcf(v, mode=Mode.FIALA)
    build_mjcf(v)  # the rigid rig has nothing to take off J


def test_bad_arguments_are_refused(base):
    with pytest.raises(ValueError, match="timestep_s"):
        build_mjcf(base, timestep_s=0.0)
    with pytest.raises(TypeError, match="Integrator"):
        build_mjcf(base, integrator="Euler")


def _rollout(model, qpos, ctrl_steps):
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    _, sensordata = rollout.rollout(model, data, state0[None], np.zeros((1, ctrl_steps, 2)))
    return sensordata[0]


def test_static_equilibrium_no_drift(base):
    v = with_unsprung(base)
    model = build_model(v)
    sd = _rollout(model, [0.0, 0.0], 20_000)  # 10 s on a flat road
    adr = {n: model.sensor(n).adr[0] for n in ELEMENT_NAMES["sensor"]}
    # Equilibrium is exact but for rounding of m g b / (a + b): drift stays at round-off.
    assert np.max(np.abs(sd[:, adr["bounce_m"]])) < 1e-12
    assert np.max(np.abs(sd[:, adr["pitch_rad"]])) < 1e-12
    loads = static_axle_loads(v)
    np.testing.assert_allclose(sd[:, adr["front_tyre_force_n"]], loads.front_n, rtol=1e-12)
    np.testing.assert_allclose(sd[:, adr["rear_tyre_force_n"]], loads.rear_n, rtol=1e-12)


def _free_frequency_hz(vehicle, integrator, dt, mode_index):
    """Measured frequency [Hz] of the undamped vehicle released from 1 mm along a linear
    mode (well inside the static deflection: no lift-off), flat road, 20 s, from the upward
    zero crossings (linearly interpolated) of its dominant coordinate."""
    md = modes(vehicle)
    model = build_model(vehicle, dt, integrator)
    zs, phi = md.shapes[:, mode_index]
    shape = md.shapes[:, mode_index] / max(abs(zs + vehicle.a * phi), abs(zs - vehicle.b * phi))
    sd = _rollout(model, 1e-3 * shape, round(20.0 / dt))
    coordinate = "pitch_rad" if abs(phi) * vehicle.wheelbase_m > abs(zs) else "bounce_m"
    z = sd[:, model.sensor(coordinate).adr[0]]
    up = np.flatnonzero((z[:-1] < 0.0) & (z[1:] >= 0.0))
    crossing = (up + z[up] / (z[up] - z[up + 1])) * dt
    return (up.size - 1) / (crossing[-1] - crossing[0])


@pytest.mark.parametrize("name", ["base", "v1"])
def test_free_vibration_frequencies(name):
    v = load_vehicle(name)
    undamped = v.with_axles(tyre_damping_n_s_m=0.0)
    md = modes(undamped)
    dt = DEFAULT_TIMESTEP_S
    for i in range(2):
        omega = 2.0 * math.pi * md.freq_hz[i]
        # Semi-implicit Euler maps omega to (2/dt) asin(omega dt / 2): a relative shift of
        # (omega dt)^2 / 24 (3-10e-6 here); crossings over ~40 periods add < 1e-7.
        f_euler = _free_frequency_hz(undamped, Integrator.EULER, dt, i)
        f_discrete = 2.0 / dt * math.asin(omega * dt / 2.0) / (2.0 * math.pi)
        assert f_euler == pytest.approx(f_discrete, rel=1e-6)
        assert f_euler == pytest.approx(md.freq_hz[i], rel=(omega * dt) ** 2 / 24 + 1e-6)
        # RK4 (the default) lags by (omega dt)^4 / 120 (0.6-5e-10 here); the crossings
        # measure to about 1e-10 (measured residuals 1e-11 to 1.2e-10): twice the lag.
        f_rk4 = _free_frequency_hz(undamped, Integrator.RK4, dt, i)
        assert f_rk4 == pytest.approx(md.freq_hz[i], rel=2.0 * (omega * dt) ** 4 / 120 + 1e-10)


@pytest.mark.parametrize("mode", list(Mode))
def test_one_sensor_list_for_every_mode(base, mode):
    model = build_model(base, mode=mode)
    names = tuple(model.sensor(i).name for i in range(model.nsensor))
    assert names == tuple(s.name for s in SENSORS if mode in s.modes)
    assert names == element_names(mode)["sensor"]
    if mode is not Mode.FIALA:  # the Fiala mode's tyres are its plugin's
        k, c = tyre_gains(model)
        assert list(k) == [base.k1, base.k2] and list(c) == [base.c1, base.c2]


def test_rig_refuses_drive_switches(base):
    with pytest.raises(ValueError, match="drive"):
        build_mjcf(base, drive=DriveOptions(wheel_radius=True))


_PASSIVE_OFF = mujoco.mjtDisableBit.mjDSBL_SPRING | mujoco.mjtDisableBit.mjDSBL_DAMPER


@pytest.mark.parametrize(
    ("mode", "drive"),
    [
        (Mode.RIG, DriveOptions()),
        (Mode.DRIVE, DriveOptions()),
        (Mode.DRIVE, DriveOptions(wheel_radius=True, horizontal_forces=True)),
        (Mode.DRIVE, DriveOptions(drive_at_ground=True)),
        (Mode.FIALA, DriveOptions()),
    ],
)
def test_rides_step_the_same_without_geoms_and_passive_forces(base, mode, drive):
    # What the rides step (sim.road_input, sim.ride): no visual geoms, no joint sensors and,
    # in the modes without passive elements, MuJoCo's passive forces off. The shown model
    # (visual, joint sensors, passive forces on) must ride the same to the bit, on a road
    # where the front tyre lifts off, and record the same numbers.
    from porpoise.roads import HarmonicRoad
    from porpoise.sim import RideConfig
    from porpoise.sim.road_input import control_time_s, road_input

    config = RideConfig(base, HarmonicRoad.from_frequency(1.79, 12.0, 0.015), 12.0, 2.0,
                        mode=mode, drive=drive)  # fmt: skip
    inp = road_input(config)
    stepped = inp.model
    shown = build_model(base, mode=mode, drive=drive)
    assert stepped.ngeom == 0 and shown.ngeom == len(element_names(mode, drive)["geom"]) > 0
    assert element_names(mode, drive, visual=False)["geom"] == ()
    passive_off = stepped.opt.disableflags & _PASSIVE_OFF
    if mode is Mode.FIALA:
        # The tyre plugin's forces are passive forces: they stay on.
        assert passive_off == 0
    else:
        assert passive_off == _PASSIVE_OFF
        # Nothing passive to drop: no joint or tendon spring or damper, no gravity
        # compensation, no plugin.
        for field in ("jnt_stiffness", "dof_damping", "tendon_stiffness", "tendon_damping",
                      "body_gravcomp"):  # fmt: skip
            assert not np.any(getattr(stepped, field)), field
        assert stepped.nplugin == 0
        shown.opt.disableflags &= ~_PASSIVE_OFF
    n = config.n_steps
    ctrl = inp.controls(control_time_s(config, 0, n))[None]
    state0 = inp.initial_state()[None]
    spec = inp.control_spec
    a = rollout.rollout(stepped, mujoco.MjData(stepped), state0, ctrl, control_spec=spec)
    b = rollout.rollout(shown, mujoco.MjData(shown), state0, ctrl, control_spec=spec)
    assert np.array_equal(a[0], b[0])
    # The stepped model has the shown one's sensors but the joint sensors, whose numbers are
    # the state at the step's start (state_column): row i - 1 of rollout's states.
    shown_columns, stepped_columns = sensor_columns(shown), sensor_columns(stepped)
    joint = [s.name for s in SENSORS if mode in s.modes and s.is_joint]
    assert set(shown_columns) - set(stepped_columns) == set(joint) and len(joint) >= 4
    assert element_names(mode, drive, joint_sensors=False)["sensor"] == tuple(
        stepped.sensor(i).name for i in range(stepped.nsensor)
    )
    for name, col in stepped_columns.items():
        assert np.array_equal(a[1][0, :, col], b[1][0, :, shown_columns[name]]), name
        assert sensor_column(stepped, name) == col
    with pytest.raises(KeyError, match="'pitch_rad' is not recorded by this model"):
        sensor_column(stepped, "pitch_rad")
    before = np.concatenate([state0[:, None], a[0][:, :-1]], axis=1)[0]
    for name in joint:
        recorded = b[1][0, :, shown_columns[name]]
        assert np.array_equal(before[:, state_column(stepped, name)], recorded), name
        assert np.ptp(recorded) > 0.0, name  # each one moves: the comparison compares
    bounce = before[:, state_column(stepped, "bounce_m")]
    assert np.max(np.abs(bounce)) < 0.1
    if mode is Mode.RIG:  # the road lifts the front tyre off: the unilateral branch is run
        assert np.min(a[1][0, :, stepped.sensor("front_tyre_force_n").adr[0]]) == 0.0
    if mode is Mode.FIALA:
        # ... and switching them off would drop the tyres: the vehicle falls (g t^2 / 2).
        shown.opt.disableflags |= _PASSIVE_OFF
        c = rollout.rollout(shown, mujoco.MjData(shown), state0, ctrl, control_spec=spec)
        assert np.min(c[1][0, :, shown.sensor("bounce_m").adr[0]]) < -1.0
