"""The full multibody model (Mode.FIALA): rolling wheels on Fiala tyres, driven by torque.

Checked against drive mode in the limit the tyre reduces to it, against closed forms of the
rigid body on rolling wheels (pitch response, drawbar load transfer, steady slip, coast-down)
and against an independent multibody engine's lift-off case; and for robustness (1 m/s, a
1 s flight)."""

import dataclasses
import html
import json
import math
import re

import h5py
import numpy as np
import pytest
from test_drive import CASES

from porpoise.models import (
    DrivenAxles,
    DriveOptions,
    Mode,
    build_model,
    element_names,
    exact_geometry_transmittance,
    load_vehicle,
    slowest_time_constant_s,
    static_axle_loads,
)
from porpoise.models.tyre import ideal_wheels
from porpoise.postproc import fit_steady_sine
from porpoise.roads import HarmonicRoad, RampedRoad, RandomRoad
from porpoise.sim import RideConfig, read_ride, run_ride, run_rides, write_ride

EXACT = DriveOptions(wheel_radius=True, horizontal_forces=True)


@pytest.fixture(scope="module")
def base():
    return load_vehicle("base")


def _axles(vehicle, **kw):
    return vehicle.with_axles(**kw)


def _amp(r, f, settle_s):
    return fit_steady_sine(r.t_s, r.pitch_rad, f, settle_s, convergence_rtol=math.inf).amplitude


def test_names_mass_and_static_equilibrium(base):
    m = build_model(base, mode=Mode.FIALA)
    import mujoco

    names = element_names(Mode.FIALA)
    for kind, obj, n in (
        ("body", mujoco.mjtObj.mjOBJ_BODY, m.nbody),
        ("joint", mujoco.mjtObj.mjOBJ_JOINT, m.njnt),
        ("sensor", mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor),
    ):
        assert tuple(mujoco.mj_id2name(m, obj, i) for i in range(n)) == names[kind], kind
    d = mujoco.MjData(m)
    d.mocap_pos[:] = [[base.a, 0, 0], [-base.b, 0, 0]]
    mujoco.mj_forward(m, d)
    # Totals as the file: m in x and z, J about the CG (the wheels' spin inertia inside it).
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    assert full[1, 1] == pytest.approx(base.m, rel=1e-12)
    assert full[2, 2] == pytest.approx(base.J, rel=1e-12)
    assert full[3, 3] == pytest.approx(base.front.wheel_inertia_kg_m2, rel=1e-12)
    # At rest on a flat road: static equilibrium, tyre loads the file's.
    assert np.max(np.abs(d.qacc[1:3])) < 1e-9
    tyres = d.sensordata[m.sensor_adr[m.sensor("tyres").id] :][:2]
    loads = static_axle_loads(base)
    assert tyres == pytest.approx([loads.front_n, loads.rear_n], rel=1e-12)


@pytest.mark.parametrize(
    ("f", "speed", "amp"), [(1.79, 12.0, 0.015), *[(f, v, 1e-3) for f, v in CASES]]
)
def test_stiff_slip_without_gate_equals_drive_mode(base, f, speed, amp):
    # The Fiala tyre with the rig's law (gate off), rolling without slip, negligible spin
    # inertia and no rolling resistance is the drive mode with exact geometry: measured
    # within 3.4e-4: the spins leave J (about 1.1e-4 per kg m^2 of ideal_wheels' inertia, linear
    # in it: 1.0e-4, 3.4e-4, 1.1e-3 at 1, 3, 10 kg m^2, 15 m/s 1.8 Hz 1 mm).
    road = HarmonicRoad.from_frequency(f, speed, amp)
    kw = dict(stats_start_s=10.0)
    drv = run_ride(RideConfig(base, road, speed, 24.0, 200.0, mode=Mode.DRIVE, drive=EXACT, **kw))
    full = run_ride(
        RideConfig(
            ideal_wheels(base), road, speed, 24.0, 200.0, mode=Mode.FIALA,
            drive=DriveOptions(touch_only=False), **kw,
        )
    )  # fmt: skip
    assert _amp(full, f, 10.0) == pytest.approx(_amp(drv, f, 10.0), rel=5e-4)


@pytest.mark.parametrize(("f", "speed"), CASES)
def test_small_amplitude_against_the_closed_form(base, f, speed):
    # 1 mm, rolling without slip: the first-order closed form with the m g (h - R) pitch term
    # and the slope moment (tests/test_drive.py). Measured 5e-4 at 1.8 Hz and 15 m/s (second
    # order of the 1 mm input, as in drive mode); the bound is the 0.1 %.
    r = run_ride(
        RideConfig(ideal_wheels(base), HarmonicRoad.from_frequency(f, speed, 1e-3), speed,
                   16.0, 100.0, mode=Mode.FIALA)
    )  # fmt: skip
    exact = abs(exact_geometry_transmittance(base, f, speed)) * 1e-3
    assert _amp(r, f, 8.0) == pytest.approx(exact, rel=1e-3)


@pytest.mark.parametrize(("f", "speed"), [(1.0, 2.0), (0.5, 5.0)])
def test_spin_inertia_leaves_the_pitch_inertia(base, f, speed):
    # Rolling wheels do not turn with the body: their spin follows the wheel centre's speed
    # along the road, V + (h - R) phi', so the pitch inertia the road sees is
    # J - sum I_w (1 - ((h - R) / R)^2). Below the resonances that is the whole effect
    # (measured 1.1e-5 and 4.4e-5; near them the rolling radius's variation with the deflection
    # adds spin accelerations of the same order, 1-2 %, which this closed form omits).
    v = _axles(base, rolling_resistance=0.0)
    h = v.cg_height_m
    dj = sum(
        a.wheel_inertia_kg_m2 * (1 - ((h - a.wheel_radius_m) / a.wheel_radius_m) ** 2)
        for a in (v.front, v.rear)
    )
    r = run_ride(
        RideConfig(v, HarmonicRoad.from_frequency(f, speed, 1e-3), speed, 24.0, 100.0,
                   mode=Mode.FIALA)
    )  # fmt: skip
    j_eff = dataclasses.replace(v, pitch_inertia_kg_m2=v.J - dj)
    assert _amp(r, f, 12.0) == pytest.approx(
        abs(exact_geometry_transmittance(j_eff, f, speed)) * 1e-3, rel=5e-4
    )


@pytest.mark.parametrize("axles", [DrivenAxles.REAR, DrivenAxles.BOTH])
def test_drawbar_pull_load_transfer_and_slip(base, axles):
    # A pull P at height h_d on a flat road, traction at the ground: the rear axle gains
    # P h_d / (a + b) from the front, the body pitches nose-up by that over both tyres'
    # stiffness; each driven tyre slips traction / C_s. Measured 0.28 % on both (the pitched
    # hitch and the tyre forces' tilt: second order) and 1e-7 in slip.
    v = _axles(base, rolling_resistance=0.0)
    pull, height = 20_000.0, 0.6
    opts = DriveOptions(driven_axles=axles, drawbar_pull_n=pull, drawbar_height_m=height)
    r = run_ride(RideConfig(v, HarmonicRoad(10.0, 0.0), 5.0, 20.0, 100.0, mode=Mode.FIALA,
                            drive=opts))  # fmt: skip
    keep = r.t_s > 15.0
    transfer = pull * height / v.wheelbase_m
    loads = static_axle_loads(v)
    fz = r.tyre_force_n[keep].mean(axis=0)
    assert fz[1] - loads.rear_n == pytest.approx(transfer, rel=5e-3)
    assert loads.front_n - fz[0] == pytest.approx(transfer, rel=5e-3)
    pitch = (transfer / v.k1 + transfer / v.k2) / v.wheelbase_m
    assert r.pitch_rad[keep].mean() == pytest.approx(pitch, rel=5e-3)
    fx = r.extra["tyre_fx_n"][keep].mean(axis=0)
    slip = r.extra["tyre_slip"][keep].mean(axis=0)
    assert fx.sum() == pytest.approx(pull, rel=1e-4)
    for j, axle in enumerate((v.front, v.rear)):
        assert slip[j] == pytest.approx(
            fx[j] / axle.longitudinal_slip_stiffness_n, abs=1e-4 * slip.max()
        )


@pytest.mark.parametrize("rr", [0.02, 0.05])
def test_coast_down_decelerates_by_rolling_resistance(base, rr):
    # No drive: the moments f F_z R slow the wheels, the slip force the vehicle:
    # a = f g m / (m + sum I_w / R^2) (the rotating inertia is 4 % of m here; f g alone
    # only for light wheels). Measured 2e-4.
    v = _axles(base, rolling_resistance=rr)
    opts = DriveOptions(driven_axles=DrivenAxles.NONE)
    r = run_ride(RideConfig(v, HarmonicRoad(10.0, 0.0), 10.0, 6.0, 100.0, mode=Mode.FIALA,
                            drive=opts))  # fmt: skip
    keep = r.t_s > 2.0
    decel = -np.polyfit(r.t_s[keep], r.extra["speed_m_s"][keep], 1)[0]
    rotating = sum(a.wheel_inertia_kg_m2 / a.wheel_radius_m**2 for a in (v.front, v.rear))
    assert decel == pytest.approx(rr * 9.81 * v.m / (v.m + rotating), rel=1e-2)


def test_coasting_only_on_a_flat_road(base):
    # The road reaches the tyres along s0 + V t; coasting, the vehicle falls behind that path
    # (85 m after 30 s at 12 m/s on the base vehicle): refused on any road with height.
    coast = DriveOptions(driven_axles=DrivenAxles.NONE)
    flat = RideConfig(base, HarmonicRoad(10.0, 0.0), 10.0, 1.0, mode=Mode.FIALA, drive=coast)
    assert flat.drive.driven_axles is DrivenAxles.NONE
    for road in (
        HarmonicRoad(10.0, 0.001),
        RampedRoad(HarmonicRoad(10.0, 0.015), 20.0),
        RandomRoad.paper(1, length_m=200.0),
    ):
        with pytest.raises(ValueError, match=r"driven_axles = 'none' is not allowed.*flat road"):
            RideConfig(base, road, 10.0, 1.0, mode=Mode.FIALA, drive=coast)
    # A driven vehicle stays on the path: 4.3 cm off it at most (15 mm, 12 m/s, 1.79 Hz, both
    # axles), where each tyre's tangent plane misses the sine by (k delta)^2 / 2 = 8e-4 of A
    # (its curvature term): bounded at 1e-3 of A, the budget of feeding the road that way.
    speed, f = 12.0, 1.79
    road = HarmonicRoad.from_frequency(f, speed, 0.015)
    both = DriveOptions(driven_axles=DrivenAxles.BOTH)
    r = run_ride(RideConfig(base, road, speed, 30.0, 100.0, mode=Mode.FIALA, drive=both))
    x = r.extra["position_m"]
    delta = np.max(np.abs(x - (x[0] + speed * r.t_s)))
    k = 2.0 * math.pi / road.wavelength_m
    assert 0.01 < delta and 0.5 * (k * delta) ** 2 < 1e-3


def test_liftoff_case_against_an_independent_engine(base):
    # 12 m/s, 1.79 Hz, 15 mm, 30 s ride: an independent multibody engine (rigid spheres
    # rolling on the exact road on touch-only compliant contacts, dt -> 0) gives 30.42 mrad
    # and the front tyre off 39.5 % of the ride. Its assumptions (rolling without slip,
    # negligible spin inertia, no rolling resistance) measured 30.44 mrad and 39.51 %; the
    # file's wheels rolling freely (spin inertia and slip, no resistance) 30.61 and 39.83 %.
    # The bounds: 1 % and 1.5 points. Fitted after the campaign's settle time.
    speed, f = 12.0, 1.79
    settle = math.ceil(10 * (base.wheelbase_m / speed + 7 * slowest_time_constant_s(base))) / 10
    road = HarmonicRoad.from_frequency(f, speed, 0.015)
    rides = run_rides(
        [RideConfig(v, road, speed, 30.0, 200.0, mode=Mode.FIALA)
         for v in (ideal_wheels(base), _axles(base, rolling_resistance=0.0))]
    )  # fmt: skip
    for r in rides:
        assert _amp(r, f, settle) == pytest.approx(0.03042, rel=0.01)
        assert abs(r.liftoff.share_off_ground[0] - 0.395) < 0.015
    # The touch-only law is what moves it from the rig's law (measured -1.1 %).
    clamp = run_ride(RideConfig(ideal_wheels(base), road, speed, 30.0, 200.0, mode=Mode.FIALA,
                                drive=DriveOptions(touch_only=False)))  # fmt: skip
    assert _amp(clamp, f, settle) / _amp(rides[0], f, settle) == pytest.approx(1.011, abs=0.004)


def test_drive_torque_is_limited_by_the_static_traction(base):
    # The drivetrain delivers at most mu_s F_static R per axle. A drawbar pull of 0.9 m g is
    # more than the 0.8 m g the tyres can hold: the torque sits at that limit (both axles), the
    # wheels spin and the vehicle cannot keep its speed. At 0.5 m g the limit is not reached
    # (measured 0.67 of it).
    loads = static_axle_loads(base)
    axles = ((base.front, loads.front_n), (base.rear, loads.rear_n))
    limit = np.array([a.friction_static * f * a.wheel_radius_m for a, f in axles])
    peak = {}
    for share in (0.5, 0.9):
        opts = DriveOptions(driven_axles=DrivenAxles.BOTH, drawbar_pull_n=share * base.m * 9.81,
                            drawbar_height_m=0.6)  # fmt: skip
        r = run_ride(RideConfig(base, HarmonicRoad(10.0, 0.0), 5.0, 6.0, 200.0, mode=Mode.FIALA,
                                drive=opts))  # fmt: skip
        peak[share] = np.abs(r.extra["wheel_torque_n_m"]).max(axis=0) / limit
        speed_end = r.extra["speed_m_s"][-1]
    assert peak[0.9] == pytest.approx([1.0, 1.0], rel=1e-12) and speed_end < 4.0
    assert np.all(peak[0.5] < 0.7)


def test_driven_wheels_at_walking_pace_through_liftoff(base):
    # The case that diverged before the tread damping and the rolling-radius bound: 2 m/s,
    # 1.8 Hz, 15 mm, the rear axle driven, the rear tyre off the road about 38 % of the time.
    # The wheels spin up in every flight (slip up to about 5: the vehicle hops on its driven
    # axle), but the ride stays finite and the speed controller holds the mean speed.
    rear = DriveOptions(driven_axles=DrivenAxles.REAR)
    road = HarmonicRoad.from_frequency(1.8, 2.0, 0.015)
    r = run_ride(RideConfig(base, road, 2.0, 20.0, 200.0, mode=Mode.FIALA, drive=rear))
    assert r.liftoff.share_off_ground[1] > 0.3
    assert np.all(np.isfinite(r.extra["tyre_slip"]))
    assert r.extra["speed_m_s"][r.t_s > 10.0].mean() == pytest.approx(2.0, rel=2e-3)


def test_slow_ride_and_a_one_second_flight(base, tmp_path):
    # 1 m/s on the paper's road, both axles driven: no divergence, a finite slip.
    slow = run_ride(
        RideConfig(base, RandomRoad.paper(1, length_m=40.0), 1.0, 20.0, 100.0,
                   start_distance_m=base.wheelbase_m, mode=Mode.FIALA,
                   drive=DriveOptions(driven_axles=DrivenAxles.BOTH))
    )  # fmt: skip
    assert np.all(np.isfinite(slow.pitch_rad)) and np.max(np.abs(slow.extra["tyre_slip"])) < 0.5
    # 9 cm at 1.25 Hz and 12 m/s throws the rear axle off the road for more than 1 s; in the
    # air its wheels keep their spin (no force, no rolling resistance, no drive torque).
    r = run_ride(RideConfig(base, HarmonicRoad.from_frequency(1.25, 12.0, 0.09), 12.0, 12.0,
                            1000.0, mode=Mode.FIALA))  # fmt: skip
    assert r.liftoff.longest_flight_s[1] > 1.0
    off = ~r.in_contact[:, 1]
    edges = np.flatnonzero(np.diff(np.concatenate([[0], off.astype(int), [0]])))
    start, end = max(zip(edges[0::2], edges[1::2], strict=True), key=lambda e: e[1] - e[0])
    spin = r.extra["wheel_spin_rad_s"][start + 1 : end, 1]
    assert np.ptp(spin) < 1e-9 * np.abs(spin).max()
    assert np.all(r.extra["tyre_fx_n"][start + 1 : end, 1] == 0.0)
    back = read_ride(write_ride(tmp_path / "fiala.h5", r))
    assert back.units["tyre_slip"] == "1" and back.units["wheel_torque_n_m"] == "N m"


def test_models_campaign_separates_liftoff_from_the_simplifications(tmp_path):
    # The rig and the full model on the same roads: the verdict tells what lift-off changes
    # (linear -> rig) apart from what the paper's simplifications cost (rig -> full).
    from porpoise.postproc.studies import report_campaign
    from porpoise.sim import ResultsStore, parse_campaign, run_campaign

    cfg = parse_campaign(
        {
            "name": "models",
            "vehicles": ["base"],
            "speeds_m_s": [12.0],
            "models": ["rig", "fiala"],
            "drive": {"driven_axles": "both"},
            "harmonic": {"frequencies_hz": [1.0, 1.8], "settle_s": 3.0, "steady_s": 4.0},
            # 23 s: the shortest record whose 0.5 Hz band the report can analyse.
            "random": {"duration_s": 23.0, "seeds": [1]},
            "postproc": {"bundled": False},  # the bundled versions: the bundled report's test
        }
    )
    store = ResultsStore(tmp_path / "out")
    assert not run_campaign(cfg, store, workers=2, progress=False).failures
    out = report_campaign(store, cfg)
    page = out.report.read_text()
    assert "full multibody model against lift-off (rig)" in page
    assert "lift-off (rig) against linear model" in page
    # The full model's contact geometry is told apart from what else it adds (its discs and
    # forces along the road normal, predicted by the linear model with that geometry).
    said = re.search(
        r"In this model rigid discs filter the road .*? and the tyre forces act at the wheel "
        r"centres .*? the median of \|difference\| from ([\d.]+) % to ([\d.]+) %",
        html.unescape(page),
    )
    assert said, "no geometry sentence for the full model"
    # At 12 m/s, 1 Hz (tyres on): measured 0.74 % -> 0.16 %; the rest is the rolling wheels'
    # slip and the drive torque (the ablation splits it).
    before, after = (float(x) for x in said.groups())
    assert before > 0.3 and after < before / 3, (before, after)
    assert "Models on the same roads" in page
    # The verdict's findings are the rig's (the first model): the page says so.
    assert (
        "The harmonic and random findings are of the campaign's first model, lift-off (rig); what "
        "the others change is in the section 'Models on the same roads' and the notes below."
    ) in html.unescape(page)
    with h5py.File(store.path) as f:
        modes = {json.loads(g.attrs["ride"])["mode"] for g in f["cases"].values()}
    assert modes == {"RIG", "FIALA"}


def test_a_ride_that_strays_from_its_path_is_named(tmp_path):
    # The road reaches the full model's tyres along its constant-speed path. With lift-off at
    # 1 m/s, 1.5 Hz (both axles driven) the vehicle falls behind it by a sizeable part of the
    # 0.67 m wavelength (the paper campaign: up to 0.36 m); at 12 m/s, 1.5 Hz it stays within
    # 1 % of its 8 m wavelength. The models sentence counts and names the strays.
    from porpoise.postproc.analysis import PATH_LAG_LIMIT, build_ladder, step_sentences
    from porpoise.postproc.studies import analyse_cases
    from porpoise.sim import ResultsStore, parse_campaign, run_campaign

    cfg = parse_campaign(
        {
            "name": "strays",
            "vehicles": ["base"],
            "speeds_m_s": [1.0, 12.0],
            "models": ["rig", "fiala"],
            "drive": {"driven_axles": "both"},
            "harmonic": {"frequencies_hz": [1.5], "settle_s": 3.0, "steady_s": 6.0},
            "postproc": {"bundled": False},
        }
    )
    store = ResultsStore(tmp_path / "out")
    assert not run_campaign(cfg, store, workers=1, progress=False).failures
    steps = [(name, analyse_cases(store, cases, cfg.postproc)) for name, cases in
             cfg.step_cases().items()]  # fmt: skip
    rig, full = (an.harmonic for _, an in steps)
    assert np.all(rig.path_lag_wavelengths == 0.0)
    lag = dict(zip(full.speed_m_s, full.path_lag_wavelengths, strict=True))
    assert lag[1.0] > 10 * PATH_LAG_LIMIT and lag[12.0] < PATH_LAG_LIMIT, lag
    text = step_sentences(build_ladder(steps))[1]
    assert (
        "In 1 of 2 rides the vehicle strayed from its constant-speed path by more than 1 %" in text
    )
    assert "at 1 m/s, 1.50 Hz" in text.split("strayed")[1], text


def test_the_largest_drawbar_pull_is_what_a_level_ride_holds(base):
    # models.max_drawbar_pull_n (each driven tyre's peak force at its load under the pull,
    # within the drivetrain's torque limit, less the rolling resistance) against level rides
    # at 5 m/s: at 92 % of it the speed holds, at 103 % it is lost; so the bound is within
    # 8 % of what holds (the start transient's slip passes the tyre's peak at 97 %). The pull
    # moves load off the front: front drive holds less than rear drive.
    from porpoise.models import max_drawbar_pull_n

    limits = {ax: max_drawbar_pull_n(base, ax, 0.5) for ax in (DrivenAxles.FRONT, DrivenAxles.REAR)}
    assert limits[DrivenAxles.FRONT] < limits[DrivenAxles.REAR]
    for ax, limit in limits.items():
        for share, holds in ((0.92, True), (1.03, False)):
            opts = DriveOptions(driven_axles=ax, drawbar_pull_n=share * limit, drawbar_height_m=0.5)
            r = run_ride(RideConfig(base, HarmonicRoad(10.0, 0.0), 5.0, 20.0, 100.0,
                                    mode=Mode.FIALA, drive=opts))  # fmt: skip
            assert bool(r.extra["speed_m_s"][-1] > 4.95) is holds, (ax, share)
