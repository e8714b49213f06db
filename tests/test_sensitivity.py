"""Sensitivity study: closed-form identities, step convergence, Tab. 2 family, ranking, MuJoCo.

Speeds are a handful of values across 1-15 m/s so the linear tests take well under a second
each; the simulation test rides 2 x 60 s (about half a second).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from porpoise.models import load_vehicle
from porpoise.models.linear import coupling_coefficient
from porpoise.postproc import (
    SENSITIVITY_SPEEDS_M_S,
    Elasticities,
    Parameter,
    ThirdOctaveBands,
    coupling_family,
    coupling_scale,
    elasticities,
    perturbed,
    speed_elasticity,
)
from porpoise.postproc.studies import simulated_elasticity
from porpoise.roads.iso8608 import RoadSpectrum

P = Parameter
SPEEDS = np.array([1.5, 3.0, 6.0, 9.0, 12.0, 15.0])
BANDS = ThirdOctaveBands.standard(0.8, 5.0)  # the bands around the 1.7 Hz pitch resonance
MASS_LIKE = (P.M, P.J, P.K1, P.K2, P.C1, P.C2)


@pytest.fixture(scope="module")
def base():
    return load_vehicle("base")


@pytest.fixture(scope="module")
def elast(base) -> Elasticities:
    return elasticities(base, RoadSpectrum.paper(), SPEEDS, BANDS)


def test_tab2_family_reproduces_versions_1_and_2(base):
    # Tab. 2 gives s to 0.01, i.e. +-0.005: k1 = (P + b s J)/(a (a + b)) then moves by up to
    # 0.005 J b / (a (a + b)) = 66 N/m (k2 by 0.005 J a / (b (a + b)) = 63 N/m); c_i = k_i c/k
    # by 0.7 N s/m, plus the table's rounding to 1 N s/m.
    assert coupling_coefficient(base) == pytest.approx(-0.859, abs=1e-3)
    for name, s in (("v1", 38.72), ("v2", -42.06)):
        paper = load_vehicle(name)
        fam = coupling_family(base, s)
        for attr, tol in (("k1", 70.0), ("k2", 70.0), ("c1", 1.5), ("c2", 1.5)):
            assert getattr(fam, attr) == pytest.approx(getattr(paper, attr), abs=tol), attr
        pitch = fam.k1 * fam.a**2 + fam.k2 * fam.b**2
        assert pitch == pytest.approx(base.k1 * base.a**2 + base.k2 * base.b**2, rel=1e-12)
        assert coupling_coefficient(fam) == pytest.approx(s, rel=1e-12)
    # s_ref: each axle's term of eq. (7); versions 1 and 2 are about +-1 s_ref away.
    assert coupling_scale(base) == pytest.approx(42.669, abs=1e-3)


def test_coupling_family_refuses_negative_stiffness(base):
    p = base.k1 * base.a**2 + base.k2 * base.b**2
    with pytest.raises(ValueError, match="coupling_s"):
        coupling_family(base, 1.01 * p / (base.a * base.J))


def test_perturbed_changes_only_its_parameter(base):
    v = perturbed(base, (P.C1, P.C2), np.log(1.3))
    assert (v.c1, v.c2) == pytest.approx((14820.0, 14820.0))  # version 5 of Tab. 3
    assert (v.k1, v.k2, v.m, v.J, v.a, v.b) == (base.k1, base.k2, base.m, base.J, base.a, base.b)
    s = perturbed(base, P.S, 0.5)
    assert coupling_coefficient(s) == pytest.approx(
        coupling_coefficient(base) + 0.5 * coupling_scale(base), rel=1e-12
    )


def test_mass_scaling_law_elasticities_sum_to_zero(elast):
    # m, J, k, c all times lambda leave T(jw) unchanged (D and the right-hand side both scale),
    # so the six elasticities sum to zero exactly; what remains is the central difference's
    # truncation (h^2/6 E''' < 1e-5 at h = 2.5e-4, measured below 4e-6).
    rows = [elast.row(p) for p in MASS_LIKE]
    for name in ("peak_psd", "broadband_rms", "band_rms"):
        total = getattr(elast, name)[rows].sum(axis=0)
        assert np.max(np.abs(total)) < 1e-5, name


def test_dimensional_analysis_lengths_inertia_speed(base, elast):
    # a, b x lambda, J x lambda^2, V x lambda: T -> T / lambda, road PSD x lambda^(w - 1), so
    # E_a + E_b + 2 E_J + E_V = w - 3 for the PSD and (w - 3) / 2 for the RMS (w = 2).
    road = RoadSpectrum.paper()
    ev = speed_elasticity(base, road, SPEEDS, BANDS)
    a, b, j = (elast.row(p) for p in (P.A, P.B, P.J))
    for k, name, expected in ((0, "peak_psd", -1.0), (1, "broadband_rms", -0.5)):
        e = getattr(elast, name)
        assert np.max(np.abs(e[a] + e[b] + 2 * e[j] + ev[k] - expected)) < 1e-5, name
    # Per band the truncation is larger (up to 5e-4 at h = 2.5e-4, test_step_size_convergence).
    band = elast.band_rms
    assert np.max(np.abs(band[a] + band[b] + 2 * band[j] + ev[2] + 0.5)) < 1e-3


def test_step_size_convergence(base, elast):
    # Central differences err by c h^2: the default h = 2.5e-4 and 2h differ by 3 c h^2.
    # Measured c h^2 < 2e-5 for peak and broadband, < 1e-3 in the worst band (a band at 1 m/s
    # whose integrand has many wheelbase zeros); round-off is ~1e-13 / h = 4e-10.
    e2 = elasticities(base, RoadSpectrum.paper(), SPEEDS, BANDS, log_step=2 * elast.log_step)
    assert np.max(np.abs(e2.peak_psd - elast.peak_psd)) < 1e-4
    assert np.max(np.abs(e2.broadband_rms - elast.broadband_rms)) < 1e-4
    assert np.max(np.abs(e2.band_rms - elast.band_rms)) < 3e-3


def test_road_level_does_not_change_elasticities(base, elast):
    # Every quantity is proportional to G_d(n0): elasticities depend on the waviness only.
    smooth = elasticities(base, RoadSpectrum.iso("A"), SPEEDS, BANDS)
    np.testing.assert_allclose(smooth.peak_psd, elast.peak_psd, atol=1e-9)
    np.testing.assert_allclose(smooth.broadband_rms, elast.broadband_rms, atol=1e-9)


def test_ranking_numbers(elast):
    # The numbers this study reports (docs/sensitivity.md): J and the tyre damping of both
    # axles (the paper's c, E_c1 + E_c2) well above m and s; the axle positions a, b above J.
    r = elast.ranking()
    mean = dict(zip(r.parameters, r.mean_abs_peak_psd, strict=True))
    c = np.mean(np.abs(elast.peak_psd[elast.row(P.C1)] + elast.peak_psd[elast.row(P.C2)]))
    assert min(mean[P.J], c) > 4.0 * max(mean[P.M], mean[P.S])
    assert mean[P.M] < 0.05
    assert r.rank_of(P.A) < r.rank_of(P.J) and r.rank_of(P.B) < r.rank_of(P.J)
    assert r.parameters[-1] is P.M
    # Near resonance and away from the wheelbase cancellation (V = 12, 15 m/s) the peak PSD
    # goes as 1/c^2 (E_c1 + E_c2 ~ -2), and is proportional to J (~ +1.5).
    far = SPEEDS >= 12.0
    assert np.all(
        np.abs(
            c_far := (elast.peak_psd[elast.row(P.C1)] + elast.peak_psd[elast.row(P.C2)])[far] + 2.0
        )
        < 0.1
    ), c_far
    assert np.all(elast.peak_psd[elast.row(P.J)][far] > 1.2)


def test_simulation_agrees_with_linear_elasticity(base):
    # MuJoCo on a class-B road (tyres stay on: checked), J +-10 %, the same road for both.
    # Against the linear response to the same road the only error is the simulation's
    # (Euler 1 ms: 0.1 % amplitude, max_rms_error; mostly common to both rides): an RMS error
    # e per ride moves the secant by up to 2 e / (2 ln 1.1) = 0.014 at e = 1.3e-3; measured
    # 6.5e-3 in the 2 Hz band, 4e-4 broadband. Against the ensemble secant the finite 43 s
    # record adds scatter (0.04 at 180 s over seeds, growing as 1/sqrt(T)): |dE| < 0.15.
    r = simulated_elasticity(base, P.J, 8.0, seeds=(1,), duration_s=60.0, bands=BANDS)
    assert r.share_off_ground == 0.0
    assert r.max_rms_error < 5e-3
    assert np.max(np.abs(r.simulated - r.same_road)) < 0.014
    b = r.broadband()
    assert abs(b["simulated"] - b["same_road"]) < 3e-3
    assert abs(b["simulated"] - b["ensemble"]) < 0.15
    assert abs(b["ensemble"] - b["derivative"]) < 0.02  # curvature over +-10 %


def test_simulation_check_rides_long_enough_for_a_slow_vehicle(base):
    # Soft tyres (20 kN/m, 2000 N s/m): the check's 10 slowest time constants are 95 s, so a
    # 60 s ride held no record (sensitivity.py --quick crashed); its rides are the transient
    # plus half the nominal length. The base vehicle keeps the nominal 60 s and 300 s.
    from porpoise.postproc.studies.sensitivity_sim import default_transient_s
    from porpoise.postproc.studies.sensitivity_study import sim_duration_s

    soft = base.with_axles(tyre_stiffness_n_m=2e4, tyre_damping_n_s_m=2e3)
    transient = default_transient_s(soft, P.J)
    assert 90.0 < transient < 100.0
    assert sim_duration_s(soft, P.J, 60.0) == math.ceil(transient + 30.0)
    assert sim_duration_s(soft, P.J, 300.0) == 300.0
    assert default_transient_s(base, P.J) < 30.0
    assert sim_duration_s(base, P.J, 60.0) == 60.0


# -- the geometric families (issue 12): CG position, wheelbase, a at fixed pitch frequency ---

GEOMETRY = (P.A, P.B, P.J, P.CG_POSITION, P.WHEELBASE, P.PITCH_INERTIA_FIXED_FREQUENCY)


@pytest.fixture(scope="module")
def geometry(base) -> Elasticities:
    return elasticities(base, RoadSpectrum.paper(), SPEEDS, BANDS, parameters=GEOMETRY)


def test_geometric_families_keep_their_invariants(base):
    x = np.log(1.1)
    cg = perturbed(base, P.CG_POSITION, x)
    assert cg.a == pytest.approx(1.1 * base.a) and cg.a + cg.b == pytest.approx(base.wheelbase_m)
    assert (cg.J, cg.k1, cg.m) == (base.J, base.k1, base.m)
    wb = perturbed(base, P.WHEELBASE, x)
    assert wb.wheelbase_m == pytest.approx(1.1 * base.wheelbase_m)
    assert wb.a / wb.b == pytest.approx(base.a / base.b) and wb.J == base.J
    ff = perturbed(base, P.PITCH_INERTIA_FIXED_FREQUENCY, x)
    assert (ff.a, ff.b) == pytest.approx((1.1 * base.a, base.b))

    def uncoupled_pitch_hz(v):
        return np.sqrt((v.k1 * v.a**2 + v.k2 * v.b**2) / v.J) / (2 * np.pi)

    assert uncoupled_pitch_hz(ff) == pytest.approx(uncoupled_pitch_hz(base), rel=1e-14)
    assert ff.J > base.J


def test_geometric_families_by_the_chain_rule(base, geometry):
    # Each family is a direction in (a, b, J): along it d ln a, d ln b, d ln J are fixed
    # multiples of the step, so its elasticity is the same combination of E_a, E_b, E_J,
    # exactly. CG at fixed a + b: d ln b = -(a/b) d ln a. Wheelbase: d ln a = d ln b. Fixed
    # uncoupled pitch frequency: d ln J = d ln (k1 a^2 + k2 b^2) = 2 k1 a^2 / P d ln a. Left:
    # each central difference's truncation, c h^2 < 1e-5 (peak, broadband; < 1e-3 in a band,
    # test_step_size_convergence).
    e = geometry
    a, b, j = (e.row(p) for p in (P.A, P.B, P.J))
    pitch = base.k1 * base.a**2 + base.k2 * base.b**2
    expected = {
        P.CG_POSITION: lambda x: x[a] - base.a / base.b * x[b],
        P.WHEELBASE: lambda x: x[a] + x[b],
        P.PITCH_INERTIA_FIXED_FREQUENCY: lambda x: x[a] + 2 * base.k1 * base.a**2 / pitch * x[j],
    }
    for p, combine in expected.items():
        for name, tol in (("peak_psd", 2e-5), ("broadband_rms", 2e-5), ("band_rms", 2e-3)):
            values = getattr(e, name)
            assert np.max(np.abs(values[e.row(p)] - combine(values))) < tol, (p, name)


def test_wheelbase_dimensional_analysis(base, geometry):
    # a, b x lambda (the wheelbase family), J x lambda^2, V x lambda: E_L + 2 E_J + E_V = w - 3
    # for the peak PSD (w = 2), (w - 3)/2 for the RMS; truncation as above.
    ev = speed_elasticity(base, RoadSpectrum.paper(), SPEEDS, BANDS)
    wb, j = geometry.row(P.WHEELBASE), geometry.row(P.J)
    for k, name, expected in ((0, "peak_psd", -1.0), (1, "broadband_rms", -0.5)):
        e = getattr(geometry, name)
        assert np.max(np.abs(e[wb] + 2 * e[j] + ev[k] - expected)) < 2e-5, name


def test_vectorised_peak_equals_brent():
    # The fast path (golden section on every speed at once) against the simple one (Brent's
    # method per speed): the same maximum, to the searches' tolerances (1e-9 Hz; the value's
    # error is quadratic in it).
    from porpoise.postproc.analysis.sensitivity import _peak, _peaks

    v, road = load_vehicle("v1"), RoadSpectrum.paper()
    grid = np.linspace(0.5, 20.0, 3901)
    speeds = np.array([1.0, 2.25, 2.75, 5.5, 12.0])
    brent = np.array([_peak(v, road, s, grid) for s in speeds])
    fast = _peaks(v, road, speeds, grid)
    np.testing.assert_allclose(fast[:, 0], brent[:, 0], atol=1e-7)
    np.testing.assert_allclose(fast[:, 1], brent[:, 1], rtol=1e-12)


def test_reproduces_the_issue_measurements():
    # Issue 12 quotes independent measurements on 1-15 m/s every 0.25 m/s (the grid that
    # reproduces them): moving the CG at fixed wheelbase 0.52 (0.28 at 8-15 m/s), scaling
    # the wheelbase alone 9.4, a with J adjusted to keep the pitch frequency 2.25 (the
    # uncoupled one, sqrt((k1 a^2 + k2 b^2) / J): with the coupled mode's frequency held it
    # is 2.17), v1's mean |E_m| 0.55. Quoted to two digits: +-0.005 (+-0.05 for 9.4).
    speeds = np.array(SENSITIVITY_SPEEDS_M_S)
    assert speeds[0] == 1.0 and speeds[-1] == 15.0 and np.allclose(np.diff(speeds), 0.25)
    road = RoadSpectrum.paper()
    params = (P.CG_POSITION, P.WHEELBASE, P.PITCH_INERTIA_FIXED_FREQUENCY)
    e = elasticities(load_vehicle("base"), road, speeds, BANDS, parameters=params)
    mean = np.mean(np.abs(e.peak_psd), axis=1)
    assert mean[0] == pytest.approx(0.52, abs=0.005)
    assert np.mean(np.abs(e.peak_psd[0][speeds >= 8.0])) == pytest.approx(0.28, abs=0.005)
    assert mean[1] == pytest.approx(9.4, abs=0.05)
    assert mean[2] == pytest.approx(2.25, abs=0.005)
    m = elasticities(load_vehicle("v1"), road, speeds, BANDS, parameters=(P.M,))
    assert np.mean(np.abs(m.peak_psd[0])) == pytest.approx(0.55, abs=0.01)


def test_table_groups_and_csv(tmp_path):
    # c1+c2 is one row whose elasticity is E_c1 + E_c2 (both changed by one factor); the CSV
    # has the issue's columns and every row for every vehicle.
    from porpoise.postproc import SensitivityTable, sensitivity_table
    from porpoise.postproc.studies import write_sensitivity_table

    vehicles = [load_vehicle("base"), load_vehicle("v1")]
    t: SensitivityTable = sensitivity_table(vehicles, RoadSpectrum.paper(), SPEEDS, BANDS)
    i = t.parameters.index
    np.testing.assert_allclose(
        t.peak_psd[:, i("c1+c2")], t.peak_psd[:, i("c1")] + t.peak_psd[:, i("c2")], atol=1e-12
    )
    assert {"cg_position", "wheelbase", "pitch_inertia_fixed_frequency", "c1+c2"} <= set(
        t.parameters
    )
    write_sensitivity_table(t, tmp_path)
    lines = (tmp_path / "sensitivity_table.csv").read_text().splitlines()
    assert lines[0] == "vehicle,parameter,mean_abs_elasticity,max_abs_elasticity"
    assert len(lines) == 1 + 2 * len(t.parameters)
    verdict = (tmp_path / "sensitivity_verdict.txt").read_text()
    assert verdict.count("v1") >= 3
    # A margin below a factor 2 is said to be narrow (it read "holds for v1 (1.2x)").
    mean = t.mean_abs()
    for k, name in enumerate(("base", "v1")):
        ratio = min(mean[k, i("J")], mean[k, i("c1+c2")]) / max(mean[k, i("m")], mean[k, i("s")])
        narrow = ", narrowly" if 0.5 < ratio < 2.0 else ""
        assert f"{name} ({ratio:.1f}x{narrow})" in verdict, (name, ratio)
    # ... and only within a factor 2 either way: a soft-tyred vehicle failing at 0.37x is not
    # a narrow failure (it read "fails for soft (0.4x, narrowly)").
    soft = load_vehicle("base").with_axles(tyre_stiffness_n_m=2e4, tyre_damping_n_s_m=500.0)
    soft = dataclasses.replace(soft, name="soft")
    table = sensitivity_table([soft], RoadSpectrum.paper(), SPEEDS, BANDS)
    m = table.mean_abs()
    col = {p: j for j, p in enumerate(table.parameters)}
    ratio = min(m[0, col["J"]], m[0, col["c1+c2"]]) / max(m[0, col["m"]], m[0, col["s"]])
    assert ratio < 0.5
    from porpoise.postproc import sensitivity_verdict

    assert f"it fails for soft ({ratio:.1f}x)." in " ".join(sensitivity_verdict(table))


def test_cached_grid_psd_equals_pitch_psd():
    # The table reuses the road PSD and the wheelbase delay across vehicles (fast path); it
    # must be the simple path's pitch_psd bit for bit, also after the caches have filled
    # with other vehicles of other wheelbases.
    from porpoise.postproc import pitch_psd
    from porpoise.postproc.analysis.sensitivity import _grid_psd

    road, f = RoadSpectrum.paper(), np.linspace(0.5, 20.0, 801)
    for name in ("base", "v1", "v2", "base"):
        v = load_vehicle(name)
        for x in (0.0, 0.01):
            veh = perturbed(v, P.WHEELBASE, x)
            assert np.array_equal(
                _grid_psd(veh, road, f, SPEEDS), pitch_psd(veh, road, f[None, :], SPEEDS[:, None])
            )


def test_table_keeps_each_vehicles_elasticities_for_later_tables():
    # A report asks for the table of the same vehicles on the same road again: the kept
    # elasticities are those computed afresh, a different vehicle, road, grid or bands is not
    # served from them, and nobody can change what a later table gets.
    from porpoise.postproc import sensitivity_table
    from porpoise.postproc.analysis import sensitivity as S

    base, v1 = load_vehicle("base"), load_vehicle("v1")
    road = RoadSpectrum.paper()
    speeds = SPEEDS.copy()
    S._ELASTICITIES.clear()
    calls = []

    def counting_map(fn, jobs):
        jobs = list(jobs)
        calls.append([job[0].name for job in jobs])
        return map(fn, jobs)

    first = sensitivity_table([base], road, speeds, BANDS, map_fn=counting_map)
    again = sensitivity_table([v1, base], road, speeds, BANDS, map_fn=counting_map)
    assert calls == [["base"], ["v1"]]  # only v1 is new
    assert again.per_vehicle[1] is first.per_vehicle[0]
    fresh = elasticities(base, road, SPEEDS, BANDS, parameters=first.per_vehicle[0].parameters)
    assert np.array_equal(first.per_vehicle[0].band_rms, fresh.band_rms)
    assert np.array_equal(first.peak_psd[0], again.peak_psd[1])
    # Other inputs are other keys.
    for args in (
        ([perturbed(base, P.J, 0.01)], road, speeds, BANDS),
        ([base], RoadSpectrum(road.gd_omega0_m3, 2.5), speeds, BANDS),
        ([base], road, speeds[:-1], BANDS),
        ([base], road, speeds, ThirdOctaveBands.standard(1.0, 5.0)),
    ):
        calls.clear()
        sensitivity_table(*args, map_fn=counting_map)
        assert len(calls) == 1 and len(calls[0]) == 1, args
    # Read-only kept arrays; the caller's speed grid stays its own (writeable).
    with pytest.raises(ValueError, match="read-only"):
        first.per_vehicle[0].peak_psd[0, 0] = 0.0
    with pytest.raises(ValueError, match="read-only"):
        first.per_vehicle[0].base.band_rms_rad[0, 0] = 0.0
    speeds[0] = 1.0


def test_verdict_tells_cancelled_resonances_from_counter_examples(base):
    # Where the wheelbase filter cancels the 1.78 Hz resonance (V = 1.78 Hz x 2.98 m / n:
    # 2.65 m/s, 5.3 m/s) the peak PSD sits at the 0.5 Hz end of the search, where J, c, m, s
    # hardly act (|E| <= 0.0025 but J's 0.17): the verdict listed 2.75 and 5-5.75 m/s as speeds
    # where "min(|E_J|, |E_c|) <= max(|E_m|, |E_s|)", beside 4 m/s, a real counter-example
    # (E_s = 0.37 > E_J = -0.35).
    from porpoise.postproc.studies import paper_verdict_parts

    speeds = np.array([2.75, 3.0, 4.0, 5.0, 5.5, 12.0])
    e = elasticities(
        base, RoadSpectrum.paper(), speeds, BANDS, parameters=(P.M, P.J, P.C1, P.C2, P.S)
    )
    np.testing.assert_array_equal(e.base.peak_at_range_end, [True, False, False, True, True, False])
    assert np.all(e.base.peak_freq_hz[e.base.peak_at_range_end] == 0.5)
    _, lines = paper_verdict_parts(e)
    assert (
        "Speeds [m/s] where min(|E_J|, |E_c|) <= max(|E_m|, |E_s|) for the peak PSD at the "
        "resonance: 4" in lines
    )
    (end,) = [t for t in lines if "cancels the resonance" in t]
    assert end.endswith("): 2.75, 5, 5.5") and "(0.5 Hz;" in end
