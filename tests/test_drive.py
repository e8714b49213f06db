"""Drive mode: against the rig mode, closed forms of exact kinematics, a brute-force disc."""

import math

import mujoco
import numpy as np
import pytest

from porpoise.models import (
    DriveOptions,
    Mode,
    build_model,
    bundled_vehicle_names,
    element_names,
    load_vehicle,
)
from porpoise.models.linear import static_axle_loads, transmittance
from porpoise.postproc import fit_steady_sine
from porpoise.roads import HarmonicRoad, RandomRoad
from porpoise.roads.envelope import disc_envelope, wheel_path
from porpoise.sim import RideConfig, run_rides

AMPLITUDE_M = 1e-3
DURATION_S = 16.0
SETTLE_S = 8.0
CASES = [(1.8, 15.0), (3.0, 7.0), (1.0, 2.0)]


def _amp(r, f):
    return fit_steady_sine(r.t_s, r.pitch_rad, f, SETTLE_S, convergence_rtol=0.05).amplitude


def _rides(v, opts, mode=Mode.DRIVE):
    configs = [
        RideConfig(
            v,
            HarmonicRoad.from_frequency(f, speed, AMPLITUDE_M),
            speed,
            DURATION_S,
            100.0,
            mode=mode,
            drive=opts,
        )
        for f, speed in CASES
    ]
    return [_amp(r, f) for r, (f, _) in zip(run_rides(configs), CASES, strict=True)]


@pytest.mark.parametrize("name", bundled_vehicle_names())
def test_point_contact_drive_matches_rig(name):
    v = load_vehicle(name)
    rig = _rides(v, DriveOptions(), Mode.RIG)
    drv = _rides(v, DriveOptions())
    # Same equations (the rig's tendons and controls; the x DOF is decoupled and held exactly):
    # only the order of the control's products differs, measured 9e-16.
    assert drv == pytest.approx(rig, rel=1e-12)


def _exact_pitch_amplitude(v, f, speed, slope_moment):
    """|phi| / A of the 2-DOF model with exact lever arms: the tyre forces act at the wheel
    centres, which move forward by (h - R) phi, so the pitch stiffness loses
    F1 (h - R1) + F2 (h - R2) (= m g (h - R)); with a disc on a slope the force tilts by the
    slope h' at the contact, a longitudinal -F h' at (h - R) below the centre of gravity: the
    pitch moment -(h - R) F h'."""
    loads = static_axle_loads(v)
    h = v.cg_height_m
    arm = np.array(
        [loads.front_n * (h - v.front.wheel_radius_m), loads.rear_n * (h - v.rear.wheel_radius_m)]
    )
    w = 2 * math.pi * f
    k1, k2 = v.k1 + 1j * w * v.c1, v.k2 + 1j * w * v.c2
    a, b = v.a, v.b
    d = np.array(
        [
            [-w * w * v.m + k1 + k2, a * k1 - b * k2],
            [a * k1 - b * k2, -w * w * v.J + a * a * k1 + b * b * k2 - arm.sum()],
        ]
    )
    e = np.exp(-1j * w * (a + b) / speed)
    rhs = np.array([k1 + k2 * e, a * k1 - b * k2 * e], dtype=complex)
    if slope_moment:
        rhs[1] -= 1j * w / speed * (arm[0] + arm[1] * e)
    return abs(np.linalg.solve(d, rhs)[1])


@pytest.mark.parametrize("wheel_radius", [False, True])
def test_horizontal_forces_match_exact_kinematics(wheel_radius):
    v = load_vehicle("base")
    opts = DriveOptions(wheel_radius=wheel_radius, horizontal_forces=True)
    got = _rides(v, opts)
    for (f, speed), a in zip(CASES, got, strict=True):
        exact = _exact_pitch_amplitude(v, f, speed, wheel_radius)
        # Measured <= 0.05 % (second-order terms of the 1 mm input); the effect against the
        # rig's |T| is 0.5-3.4 % at these points, so the check tells the two apart.
        assert a == pytest.approx(AMPLITUDE_M * exact, rel=2e-3), (f, speed)
        assert abs(exact / abs(transmittance(v, f, speed)) - 1) > 4e-3


def test_wheel_path_matches_brute_force_disc():
    r_wheel, amp = 0.8, 0.01
    for lam in (0.25, 0.6, 3.0):
        road = HarmonicRoad(lam, amp)
        s = np.linspace(0.0, 2 * lam, 41)
        path = wheel_path(road, s, r_wheel)
        du = 1e-5
        u = np.arange(-r_wheel, r_wheel + du / 2, du)
        lift = np.sqrt(np.maximum(r_wheel**2 - u**2, 0.0))
        ref = np.array([np.max(road.height_m(si + u) + lift) for si in s])
        # Sub-grid parabola on the exact road: measured 1.4e-7 m; the brute force's own grid
        # error is (1e-5)^2 / (8 R) ~ 1e-11 m.
        assert np.max(np.abs(path.centre_m - ref)) < 1e-6, lam
        # The force line: from the contact point (on the road) through the centre, length R.
        px, pz = path.contact_m
        assert np.allclose(pz, road.height_m(px), atol=1e-6)
        assert np.allclose(np.hypot(s - px, path.centre_m - pz), r_wheel, atol=1e-9)
        # The disc bridges the troughs below lambda = 2 pi sqrt(A R) = 0.56 m.
        fund = np.abs(np.fft.rfft(path.surface_m[:-1])[2]) * 2 / 40
        assert fund < amp * (0.97 if lam < 0.56 else 1.0001)


def test_disc_envelope_closed_forms():
    dx = 1e-3
    assert np.array_equal(disc_envelope(np.zeros(100), dx, 0.5), np.zeros(100))
    ramp = 0.1 * dx * np.arange(2000)
    env = disc_envelope(ramp, dx, 0.5)
    # On a ramp the disc centre is R (1/cos - 1) above the ramp's offset line.
    inner = slice(600, 1400)
    expected = ramp[inner] + 0.5 * (math.sqrt(1 + 0.1**2) - 1)
    assert np.max(np.abs(env[inner] - expected)) < 1e-5


@pytest.mark.parametrize(
    "opts",
    [DriveOptions(), DriveOptions(wheel_radius=True, horizontal_forces=True)],
    ids=["point", "disc_exact"],
)
def test_tyre_force_smooth_and_speed_held_on_random_road(opts):
    v = load_vehicle("base")
    speed = 12.0
    road = RandomRoad.from_iso("A", 3, length_m=200.0)
    kw = dict(start_distance_m=v.wheelbase_m + 1.0)
    rig = RideConfig(v, road, speed, 10.0, 200.0, **kw)
    drv = RideConfig(v, road, speed, 10.0, 200.0, mode=Mode.DRIVE, drive=opts, **kw)
    r, d = run_rides([rig])[0], run_rides([drv])[0]
    keep = d.t_s > 0.5
    fr, fd = r.tyre_force_n[keep], d.tyre_force_n[keep]
    # No spikes: sample-to-sample changes within 1.5x the rig's (measured 1.00x point, 1.06x
    # disc: the disc's contact jumps between road crests), peak force within 5 % (0.5 %).
    jump = np.max(np.abs(np.diff(fd, axis=0)), axis=0)
    assert np.all(jump <= 1.5 * np.max(np.abs(np.diff(fr, axis=0)), axis=0))
    assert np.all(fd.max(axis=0) <= 1.05 * fr.max(axis=0))
    # Speed: the PD servo (2 ms) holds V within 1 mm/s (measured 3e-4 disc, 0 point) and the
    # nominal path within 0.1 mm (measured 1.4e-6 m): the contact geometry is the path's.
    assert np.max(np.abs(d.extra["speed_m_s"][keep] - speed)) < 1e-3
    x_nom = d.config.start_distance_m - v.a + speed * d.t_s
    assert np.max(np.abs(d.extra["position_m"] - x_nom)) < 1e-4


def test_liftoff_in_drive_mode():
    v = load_vehicle("base")
    road = HarmonicRoad.from_frequency(1.79, 12.0, 0.015)
    kw = dict(stats_start_s=10.0)
    rig = run_rides([RideConfig(v, road, 12.0, 20.0, **kw)])[0]
    drv = run_rides([RideConfig(v, road, 12.0, 20.0, mode=Mode.DRIVE, **kw)])[0]
    exact = DriveOptions(wheel_radius=True, horizontal_forces=True)
    ex = run_rides([RideConfig(v, road, 12.0, 20.0, mode=Mode.DRIVE, drive=exact, **kw)])[0]
    # Point contact, everything off: the rig's lift-off, step for step.
    assert np.array_equal(drv.liftoff.share_off_ground, rig.liftoff.share_off_ground)
    assert 0.3 < rig.liftoff.share_off_ground[0] < 0.5
    # Exact geometry: measured 39.1 % against 39.5 %; landings without chatter (no contacts):
    # the largest force change between samples is the rig's within 5 %.
    assert abs(ex.liftoff.share_off_ground[0] - rig.liftoff.share_off_ground[0]) < 0.02
    k = ex.t_s > 10.0
    jump = np.max(np.abs(np.diff(ex.tyre_force_n[k], axis=0)))
    assert jump <= 1.05 * np.max(np.abs(np.diff(rig.tyre_force_n[k], axis=0)))
    assert np.max(np.abs(ex.extra["drive_force_n"][k])) < 5e3


def test_switches_recorded_and_rig_default():
    v = load_vehicle("base")
    road = HarmonicRoad(5.0, 1e-3)
    c = RideConfig(v, road, 5.0, 1.0)
    attrs = c.to_attrs()
    assert attrs["mode"] == "RIG"
    assert attrs["drive_options"] == DriveOptions().to_attrs()
    opts = DriveOptions(wheel_radius=True, horizontal_forces=True, drive_at_ground=True)
    d = RideConfig(v, road, 5.0, 1.0, mode=Mode.DRIVE, drive=opts)
    assert d.to_attrs()["drive_options"] == {
        "wheel_radius": True,
        "horizontal_forces": True,
        "drive_at_ground": True,
        "spacing_m": 0.005,
        "driven_axles": "cg",
        "touch_only": True,
        "drawbar_pull_n": 0.0,
        "drawbar_height_m": 0.5,
    }
    with pytest.raises(TypeError, match="wheel_radius"):
        DriveOptions(wheel_radius=1)
    with pytest.raises(TypeError, match="mode"):
        RideConfig(v, road, 5.0, 1.0, mode="drive")
    with pytest.raises(ValueError, match="mode"):
        run_rides([c, d])
    other = RideConfig(v, road, 5.0, 1.0, mode=Mode.DRIVE)
    with pytest.raises(ValueError, match="drive"):
        run_rides([d, other])


@pytest.mark.parametrize("horizontal", [False, True])
@pytest.mark.parametrize("at_ground", [False, True])
def test_element_names(horizontal, at_ground):
    v = load_vehicle("base")
    opts = DriveOptions(horizontal_forces=horizontal, drive_at_ground=at_ground)
    m = build_model(v, mode=Mode.DRIVE, drive=opts)
    kinds = {
        "body": (mujoco.mjtObj.mjOBJ_BODY, m.nbody),
        "joint": (mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
        "geom": (mujoco.mjtObj.mjOBJ_GEOM, m.ngeom),
        "site": (mujoco.mjtObj.mjOBJ_SITE, m.nsite),
        "actuator": (mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu),
        "sensor": (mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor),
    }
    for kind, (obj, n) in kinds.items():
        names = tuple(mujoco.mj_id2name(m, obj, i) for i in range(n))
        assert names == element_names(Mode.DRIVE, opts)[kind], kind
    tendons = tuple(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_TENDON, i) for i in range(m.ntendon))
    expected = () if horizontal else ("front_tyre", "rear_tyre")
    assert tendons == expected + (("drive_point",) if at_ground else ())
    # At rest on a flat road: static equilibrium (no acceleration), tyre loads the file's.
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert np.max(np.abs(d.qacc)) < 1e-9
    loads = static_axle_loads(v)
    assert d.actuator_force[:2] == pytest.approx([loads.front_n, loads.rear_n], rel=1e-12)
