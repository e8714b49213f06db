"""Drive mode: against the rig mode, closed forms of exact kinematics, a brute-force disc."""

import dataclasses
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
from porpoise.models.linear import exact_geometry_transmittance, static_axle_loads, transmittance
from porpoise.postproc import fit_steady_sine
from porpoise.postproc.analysis import geometry_ratio
from porpoise.roads import HarmonicRoad, RandomRoad, harmonic_disc_gain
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


@pytest.mark.parametrize("wheel_radius", [False, True])
def test_horizontal_forces_match_exact_kinematics(wheel_radius):
    v = load_vehicle("base")
    opts = DriveOptions(wheel_radius=wheel_radius, horizontal_forces=True)
    got = _rides(v, opts)
    for (f, speed), a in zip(CASES, got, strict=True):
        # The 2-DOF model with exact lever arms (exact_geometry_transmittance: the forces at
        # the wheel centres, which move forward by (h - R) phi; on a disc's slope tilted along
        # the road normal, a longitudinal -F h' at h - R below the centre of gravity).
        exact = abs(exact_geometry_transmittance(v, f, speed, slope_moment=wheel_radius))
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


def test_exact_geometry_without_lever_arms_is_the_transmittance():
    # With the centre of gravity at the wheel centres' height the lever arms (h - R) vanish,
    # and with them the slope moment: eq. (5) exactly, up to round-off of the 2x2 solve.
    v = load_vehicle("base")
    flat = dataclasses.replace(v, cg_height_m=0.8)
    for f, speed in CASES:
        for slope in (False, True):
            got = exact_geometry_transmittance(flat, f, speed, slope_moment=slope)
            assert got == pytest.approx(complex(transmittance(v, f, speed)), rel=1e-12)
    # Unit gains on both wheels are the road itself; gains scale each wheel's input alone.
    g = exact_geometry_transmittance(v, 1.8, 7.0, input_gains=(0.5, 0.5))
    assert g == pytest.approx(0.5 * exact_geometry_transmittance(v, 1.8, 7.0), rel=1e-12)


def _offset_curve_gain(amp, lam, r, n=1 << 16):
    """First harmonic of a disc's centre path over a sine it never bridges (curvature below
    1 / R), from the offset curve in parametric form: x = t - R h' / q, c = h + R / q,
    q = sqrt(1 + h'^2), integrated over one period (spectrally exact for periodic data)."""
    k = 2 * math.pi / lam
    t = np.arange(n) * lam / n
    hp, hpp = amp * k * np.cos(k * t), -amp * k * k * np.sin(k * t)
    q = np.sqrt(1 + hp * hp)
    x, c = t - r * hp / q, amp * np.sin(k * t) + r / q - r
    dxdt = 1 - r * hpp / q**3
    return 2 / lam * np.sum(c * np.sin(k * x) * dxdt) * (lam / n) / amp


def test_harmonic_disc_gain_against_closed_forms():
    amp, r = 0.015, 0.8
    # No bridging above lambda = 2 pi sqrt(A R) = 0.69 m: the offset curve is the envelope.
    # Measured 2e-12: the contact refined by a parabola on the exact road and the envelope's
    # 512 samples per period (a smooth periodic function: the sum is spectrally accurate).
    for lam in (1.0, 2.0, 10.0):
        assert harmonic_disc_gain(amp, lam, r) == pytest.approx(
            _offset_curve_gain(amp, lam, r), abs=1e-8
        )
    # Bridged: the definition, max over |u| <= R of h(s + u) + sqrt(R^2 - u^2), brute force at
    # the gain's own 512 centre positions on a grid of 0.1 mm (its error: f'' du^2 / 8 with
    # f'' <= A k^2 + 1/R, 2e-8 m = 1.3e-6 A at 0.2 m; the envelope's 1.4e-7 m, 1e-5 A).
    du = 1e-4
    u = np.arange(-0.4, 0.4 + du / 2, du)
    lift = np.sqrt(r * r - u * u) - r
    for lam in (0.2, 0.36):
        s = np.arange(512) * lam / 512
        ref = np.array([np.max(amp * np.sin(2 * np.pi * (si + u) / lam) + lift) for si in s])
        b1 = 2 * np.mean(ref * np.sin(2 * np.pi * s / lam)) / amp
        assert harmonic_disc_gain(amp, lam, r) == pytest.approx(b1, abs=2e-5)
        assert b1 < 0.5  # the disc keeps 16 % and 43 % of these sines: a real filter
    # Limits: a point follower and a flat road keep everything; a disc on a short sine rests
    # on its crests, whose first harmonic tends to 0.
    assert harmonic_disc_gain(amp, 0.3, 0.0) == 1.0 and harmonic_disc_gain(0.0, 0.3, r) == 1.0
    assert harmonic_disc_gain(amp, 0.05, r) < 0.02
    for kw, field in (
        (dict(amplitude_m=-1e-3), "amplitude_m"),
        (dict(wavelength_m=0.0), "wavelength_m"),
        (dict(radius_m=math.nan), "radius_m"),
    ):
        args = dict(amplitude_m=amp, wavelength_m=1.0, radius_m=r) | kw
        with pytest.raises(ValueError, match=field):
            harmonic_disc_gain(**args)


def test_disc_filter_predicts_the_drive_modes_rides():
    # The drive mode with wheel_radius (vertical forces) is the rig on the disc's effective
    # road: at the input frequency the linear model on that road's first harmonic,
    # geometry_ratio x |T| A, is its steady amplitude. 15 mm sines the discs bridge (0.4-0.8
    # m), both tyres on: the filter takes 8-50 % off |T| A; measured within 0.07-0.13 % (the
    # rig's own 1 ms RK4 error, 0.06 %, and the envelope's higher harmonics in 8 s of fit).
    v, amp = load_vehicle("base"), 0.015
    cases = [(2.5, 1.0), (1.3, 1.0), (4.0, 2.0)]
    configs = [
        RideConfig(v, HarmonicRoad.from_frequency(f, speed, amp), speed, DURATION_S, 100.0,
                   mode=Mode.DRIVE, drive=DriveOptions(wheel_radius=True))
        for f, speed in cases
    ]  # fmt: skip
    for r, (f, speed) in zip(run_rides(configs), cases, strict=True):
        assert not r.liftoff.share_off_ground.any()
        ratio = geometry_ratio(v, f, speed, amp, disc=True)
        assert ratio < 0.93
        got = fit_steady_sine(r.t_s, r.pitch_rad, f, SETTLE_S, convergence_rtol=0.05).amplitude
        assert got == pytest.approx(ratio * abs(transmittance(v, f, speed)) * amp, rel=2.5e-3)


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
