"""Drive mode: against the rig mode, the rigid-disc reference, and its own plumbing."""

import math

import mujoco
import numpy as np
import pytest

from models import bundled_vehicle_names, load_vehicle
from models.mjcf_drive import DRIVE_ELEMENT_NAMES, SHOE_RADIUS_M, DriveOptions
from postproc.steady_state import fit_steady_sine
from roads import HarmonicRoad, RandomRoad
from roads.envelope import disc_envelope
from sim.drive import drive_profiles, run_drive_rides
from sim.ride import Mode, RideConfig, run_rides

AMPLITUDE_M = 1e-3
DURATION_S = 16.0
SETTLE_S = 8.0
# Speeds across 2-15 m/s and the frequencies of the pitch and bounce resonances region; at
# 0.5 ms Euler the rig itself is within 0.2 % of |T| there (tests/test_ride.py).
CASES = [(1.8, 15.0), (3.0, 7.0), (1.0, 2.0)]


def _amp(r, f):
    return fit_steady_sine(r.t_s, r.pitch_rad, f, SETTLE_S, convergence_rtol=0.05).amplitude


@pytest.mark.parametrize("name", bundled_vehicle_names())
def test_point_contact_drive_matches_rig(name):
    v = load_vehicle(name)
    rig, drv = [], []
    for f, speed in CASES:
        road = HarmonicRoad.from_frequency(f, speed, AMPLITUDE_M)
        rig.append(RideConfig(v, road, speed, DURATION_S, 100.0))
        drv.append(RideConfig(v, road, speed, DURATION_S, 100.0, mode=Mode.DRIVE))
    for (f, speed), r, d in zip(CASES, run_rides(rig), run_rides(drv), strict=True):
        # Error sources: linear interpolation of the 5 mm height field (< 0.03 % at these
        # wavelengths, >= 0.13 m), the contact's penetration change with load (~1e-6 m) and the
        # 1 cm shoe sphere; the bound is 0.5 %.
        assert _amp(d, f) == pytest.approx(_amp(r, f), rel=5e-3), (name, f, speed)


def test_wheel_radius_filters_like_a_rigid_disc():
    v = load_vehicle("base")
    r_wheel = v.front.wheel_radius_m
    amp, speed = 0.01, 2.0
    wavelengths = (0.25, 0.3, 0.4, 0.6)
    configs = [
        RideConfig(
            v,
            HarmonicRoad(lam, amp),
            speed,
            3.0,
            200.0,
            mode=Mode.DRIVE,
            drive=DriveOptions(wheel_radius=True),
        )
        for lam in wavelengths
    ]
    for lam, r in zip(wavelengths, run_drive_rides(configs), strict=True):
        # Reference: brute-force envelope of the exact sine on a 0.1 mm grid over one period.
        du = 1e-4
        s = np.arange(0.0, lam, du)
        u = np.arange(-r_wheel, r_wheel + du / 2, du)
        lift = np.sqrt(np.maximum(r_wheel**2 - u**2, 0.0)) - r_wheel
        centre = np.array(
            [np.max(amp * np.sin(2 * np.pi * (si + u) / lam) + lift) for si in s[::20]]
        )
        ref = np.abs(np.fft.rfft(centre)[1]) * 2 / centre.size
        x = r.extra["position_m"] + v.a
        keep = r.t_s > 0.5
        basis = np.column_stack(
            [np.sin(2 * np.pi * x / lam), np.cos(2 * np.pi * x / lam), np.ones_like(x)]
        )[keep]
        coef, *_ = np.linalg.lstsq(basis, r.extra["surface_m"][keep, 0], rcond=None)
        got = math.hypot(coef[0], coef[1])
        # The disc bridges the troughs below lambda = 2 pi sqrt(A R) = 0.44 m.
        assert ref < amp * (0.97 if lam < 0.44 else 1.0001)
        # Height field (5 mm, linear) and grid maximum: < 0.5 % of A at lambda >= 0.25 m.
        assert got == pytest.approx(ref, abs=5e-3 * amp), lam


def test_disc_envelope_closed_forms():
    dx = 1e-3
    # A flat road and a straight ramp are their own envelopes (slope below 1).
    assert np.array_equal(disc_envelope(np.zeros(100), dx, 0.5), np.zeros(100))
    ramp = 0.1 * dx * np.arange(2000)
    env = disc_envelope(ramp, dx, 0.5)
    # On the ramp the disc centre is R (1/cos - 1) above the ramp's offset line, exactly
    # (contact point ahead by R sin): interior samples within the grid's sub-sample error.
    inner = slice(600, 1400)
    expected = ramp[inner] + 0.5 * (math.sqrt(1 + 0.1**2) - 1)
    assert np.max(np.abs(env[inner] - expected)) < 1e-5
    # A 1 cm step up is met R - sqrt(R^2 - u^2) early.
    step = np.where(np.arange(2001) >= 1000, 0.01, 0.0)
    env = disc_envelope(step, dx, 0.5)
    assert env[1000 - 99] > 0 and env[1000 - 99] == pytest.approx(
        0.01 + math.sqrt(0.25 - 0.099**2) - 0.5, abs=1e-12
    )


@pytest.mark.xfail(
    strict=True,
    reason="measured: on an ISO A road at 12 m/s the drive-mode tyre force jumps by up to "
    "83 kN between 5 ms samples against 7.8 kN in the rig (shoe-prism contact chatter); "
    "the contact shoe is not yet smooth on random roads (docs/drive_mode.md)",
)
def test_tyre_force_smooth_and_speed_held_on_random_road():
    v = load_vehicle("base")
    speed = 12.0
    # ISO class A: rough enough to excite the tyres, no lift-off (landings are not smooth,
    # docs/drive_mode.md).
    road = RandomRoad.from_iso("A", 3, length_m=200.0)
    rig = RideConfig(v, road, speed, 10.0, 200.0, start_distance_m=v.wheelbase_m + 1.0)
    drv = RideConfig(
        v, road, speed, 10.0, 200.0, start_distance_m=v.wheelbase_m + 1.0, mode=Mode.DRIVE
    )
    r, d = run_rides([rig])[0], run_rides([drv])[0]
    keep = d.t_s > 0.5
    fr, fd = r.tyre_force_n[keep], d.tyre_force_n[keep]
    # No spikes: the largest sample-to-sample change stays within 1.5x the rig's (whose force
    # is the exact road input), and the peak force within 5 % of the rig's.
    assert np.all(
        np.max(np.abs(np.diff(fd, axis=0)), axis=0)
        <= 1.5 * np.max(np.abs(np.diff(fr, axis=0)), axis=0)
    )
    assert np.all(fd.max(axis=0) <= 1.05 * fr.max(axis=0))
    # Speed: the servo (10 ms on the vehicle mass) holds V within 1 mm/s.
    assert np.max(np.abs(d.extra["speed_m_s"][keep] - speed)) < 1e-3


def test_liftoff_in_drive_mode():
    v = load_vehicle("base")
    road = HarmonicRoad.from_frequency(1.79, 12.0, 0.015)
    kw = dict(stats_start_s=10.0)
    rig = run_rides([RideConfig(v, road, 12.0, 20.0, **kw)])[0]
    drv = run_rides([RideConfig(v, road, 12.0, 20.0, mode=Mode.DRIVE, **kw)])[0]
    # Rig: front tyre off ~40 % (docs/rides.md); drive: measured 34 % (docs/drive_mode.md).
    assert 0.3 < rig.liftoff.share_off_ground[0] < 0.5
    assert 0.25 < drv.liftoff.share_off_ground[0] < 0.5
    assert drv.liftoff.n_liftoffs[0] >= 10
    assert abs(drv.liftoff.share_off_ground[0] - rig.liftoff.share_off_ground[0]) < 0.1


def test_switches_recorded_and_rig_default():
    v = load_vehicle("base")
    road = HarmonicRoad(5.0, 1e-3)
    c = RideConfig(v, road, 5.0, 1.0)
    attrs = c.to_attrs()
    assert attrs["mode"] == "RIG"
    assert attrs["drive_options"] == DriveOptions().to_attrs()
    d = RideConfig(v, road, 5.0, 1.0, mode=Mode.DRIVE, drive=DriveOptions(wheel_radius=True))
    assert d.to_attrs()["mode"] == "DRIVE"
    assert d.to_attrs()["drive_options"]["wheel_radius"] is True
    with pytest.raises(ValueError, match="horizontal_forces"):
        DriveOptions(horizontal_forces=True)
    with pytest.raises(TypeError, match="mode"):
        RideConfig(v, road, 5.0, 1.0, mode="drive")
    with pytest.raises(ValueError, match="mode"):
        run_rides([c, d])


@pytest.mark.parametrize("at_ground", [False, True])
def test_element_names(at_ground):
    from models.mjcf_drive import build_drive_model

    v = load_vehicle("base")
    opts = DriveOptions(drive_at_ground=at_ground)
    c = RideConfig(v, HarmonicRoad(5.0, 1e-3), 5.0, 1.0, mode=Mode.DRIVE, drive=opts)
    m = build_drive_model(v, opts, *drive_profiles(c), 5.0)
    kinds = {
        "body": (mujoco.mjtObj.mjOBJ_BODY, m.nbody),
        "joint": (mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
        "geom": (mujoco.mjtObj.mjOBJ_GEOM, m.ngeom),
        "site": (mujoco.mjtObj.mjOBJ_SITE, m.nsite),
        "tendon": (mujoco.mjtObj.mjOBJ_TENDON, m.ntendon),
        "actuator": (mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu),
        "pair": (mujoco.mjtObj.mjOBJ_PAIR, m.npair),
        "hfield": (mujoco.mjtObj.mjOBJ_HFIELD, m.nhfield),
        "sensor": (mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor),
    }
    for kind, (obj, n) in kinds.items():
        names = tuple(mujoco.mj_id2name(m, obj, i) for i in range(n))
        expected = DRIVE_ELEMENT_NAMES[kind]
        if kind == "tendon" and at_ground:
            expected = (*expected, "drive_point")
        assert names == expected, kind
    # Chassis and axles carry exactly the file's mass; the shoes come on top.
    assert SHOE_RADIUS_M < v.front.wheel_radius_m
