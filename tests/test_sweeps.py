"""Ride starts and frequency sweeps: ramped roads, phase-continuous splices, continued rides,
sweep chains in campaigns (serial = parallel = Dask, resumed where a kill stopped them)."""

import math

import h5py
import numpy as np
import pytest

from porpoise.models import load_vehicle, simulate_nonlinear
from porpoise.roads import (
    HarmonicRoad,
    RampedRoad,
    RandomRoad,
    SplicedRoad,
    Start,
    started_road,
    sweep_continuation,
)
from porpoise.sim import (
    Branch,
    ResultsStore,
    RideConfig,
    Sweep,
    parse_campaign,
    run_campaign,
    run_ride,
    run_rides,
)

SWEEP = {
    "name": "sweep",
    "vehicles": ["base"],
    "speeds_m_s": [6.0, 12.0],
    "output_rate_hz": 100.0,
    "timestep_s": 0.001,
    "harmonic": {
        "amplitude_m": 0.015,
        "frequencies_hz": [1.5, 1.8, 2.1],
        "settle_s": 1.0,
        "steady_s": 3.0,
        "sweep": "up-down",
    },
}


@pytest.fixture(scope="module")
def base():
    return load_vehicle("base")


def test_ramp_envelope_closed_form():
    road = RampedRoad(HarmonicRoad(4.0, 0.01), ramp_m=40.0)
    s = np.array([-1.0, 0.0, 10.0, 20.0, 40.0, 55.0])
    e = np.array([0.0, 0.0, 0.5 - 0.5 * math.cos(math.pi / 4), 0.5, 1.0, 1.0])
    np.testing.assert_allclose(road.height_m(s), e * road.road.height_m(s), rtol=0, atol=1e-18)
    # The slope is the derivative of the height: central differences at 1e-6 m agree to
    # their truncation error, h''' dx^2 / 6 ~ (2 pi / 4)^3 0.01 1e-12 / 6 ~ 1e-14.
    x = np.linspace(0.5, 45.0, 91)
    dx = 1e-6
    fd = (road.height_m(x + dx) - road.height_m(x - dx)) / (2 * dx)
    np.testing.assert_allclose(road.slope(x), fd, rtol=0, atol=1e-8)
    assert started_road(road.road, Start.ABRUPT, 20.0, 2.0) is road.road
    assert started_road(road.road, Start.RAMP, 20.0, 2.0) == RampedRoad(road.road, 40.0)


def test_sweep_splice_is_phase_continuous():
    first = HarmonicRoad(5.0, 0.015)
    at = 13.7
    road = sweep_continuation(first, 3.0, at_m=at, keep_m=4.0)
    eps = 1e-9
    assert road.height_m(at - eps) == pytest.approx(road.height_m(at), abs=1e-10)
    # After the joint the new wavelength with the old phase; before it the old road.
    s = at + np.linspace(0.0, 9.0, 10)
    phase = 2 * math.pi * at / 5.0
    np.testing.assert_allclose(
        road.height_m(s), 0.015 * np.sin(phase + 2 * math.pi * (s - at) / 3.0), atol=1e-15
    )
    assert road.height_m(at - 2.0) == first.height_m(at - 2.0)
    # Chains stay shallow: what lies more than keep_m behind the newest joint is dropped.
    second = sweep_continuation(road, 2.0, at_m=at + 20.0, keep_m=4.0)
    assert isinstance(second.before, HarmonicRoad) and second.before.wavelength_m == 3.0
    ramped = sweep_continuation(RampedRoad(first, 50.0), 3.0, at_m=at, keep_m=4.0)
    assert isinstance(ramped.after, RampedRoad) and ramped.after.ramp_m == 50.0
    assert ramped.height_m(at - eps) == pytest.approx(ramped.height_m(at), abs=1e-10)
    with pytest.raises(TypeError, match="HarmonicRoad"):
        sweep_continuation(SplicedRoad(first, RandomRoad.paper(1, length_m=50.0), 5.0), 1, 9, 1)


def test_continued_ride_equals_one_long_ride(base):
    # A ride from the final state of another, on the road it left, is the same ride: equal
    # to the round-off of the shifted time base (t + s0 / V instead of t).
    road = HarmonicRoad.from_frequency(1.79, 12.0, 0.015)
    whole = run_ride(RideConfig(base, road, 12.0, 6.0, output_rate_hz=100.0))
    first = run_ride(RideConfig(base, road, 12.0, 3.0, output_rate_hz=100.0))
    second = run_rides(
        [RideConfig(base, road, 12.0, 3.0, output_rate_hz=100.0, start_distance_m=36.0)],
        initial_states=[first.final_state],
    )[0]
    joined = np.concatenate([first.pitch_rad, second.pitch_rad])
    peak = np.max(np.abs(whole.pitch_rad))
    np.testing.assert_allclose(joined, whole.pitch_rad, rtol=0, atol=1e-10 * peak)
    assert first.final_state[0] == pytest.approx(3.0)
    with pytest.raises(ValueError, match="initial_states"):
        run_rides([RideConfig(base, road, 12.0, 1.0)], initial_states=[np.zeros(3)])


def test_scipy_reference_continues_too(base):
    road = HarmonicRoad.from_frequency(1.6, 12.0, 0.015)
    whole = simulate_nonlinear(base, road, 12.0, 8.0, 100.0)
    first = simulate_nonlinear(base, road, 12.0, 4.0, 100.0)
    second = simulate_nonlinear(
        base, road, 12.0, 4.0, 100.0, start_distance_m=48.0, initial_state=first.final_state
    )
    joined = np.concatenate([first.pitch_rad, second.pitch_rad])
    # Both halves integrate to rtol 1e-9; the restart adds one more local error of that size.
    np.testing.assert_allclose(joined, whole.pitch_rad, rtol=0, atol=1e-7)


def test_sweep_cases_chain_in_frequency_order():
    cfg = parse_campaign(SWEEP)
    cases = cfg.cases()
    assert cfg.harmonic.sweep is Sweep.UP_DOWN
    assert len(cases) == 2 * 2 * 3 and all(c.branch is not Branch.SINGLE for c in cases)
    up = [c for c in cases if c.branch is Branch.UP and c.speed_m_s == 6.0]
    assert [round(c.input_frequency_hz, 9) for c in up] == [1.5, 1.8, 2.1]
    assert up[0].previous is None and up[1].previous is up[0] and up[2].previous is up[1]
    assert up[1].start_distance_m == pytest.approx(6.0 * up[0].duration_s)
    assert len({c.key for c in cases}) == len(cases)
    # A change early in a chain changes every key after it.
    changed = parse_campaign(
        SWEEP | {"harmonic": SWEEP["harmonic"] | {"frequencies_hz": [1.4, 1.8, 2.1]}}
    )
    up2 = [c for c in changed.cases() if c.branch is Branch.UP and c.speed_m_s == 6.0]
    assert all(a.key != b.key for a, b in zip(up, up2, strict=True))
    down = [c for c in cases if c.branch is Branch.DOWN and c.speed_m_s == 6.0]
    assert [round(c.input_frequency_hz, 9) for c in down] == [2.1, 1.8, 1.5]
    singles = parse_campaign(SWEEP | {"harmonic": SWEEP["harmonic"] | {"singles": [1.8]}})
    extra = [c for c in singles.cases() if c.branch is Branch.SINGLE]
    assert [round(c.input_frequency_hz, 9) for c in extra] == [1.8, 1.8]


def _series(path):
    with h5py.File(path, "r") as f:
        return {
            k: {n: g[n][()] for n in g if isinstance(g[n], h5py.Dataset)}
            for k, g in f["cases"].items()
        }


def test_sweep_serial_parallel_and_resume_identical(tmp_path):
    cfg = parse_campaign(SWEEP)
    serial = run_campaign(cfg, ResultsStore(tmp_path / "serial"), workers=1, progress=False)
    assert serial.n_run == 12 and not serial.failures
    par = run_campaign(cfg, ResultsStore(tmp_path / "par"), workers=2, progress=False)
    assert not par.failures
    a, b = _series(tmp_path / "serial" / "results.h5"), _series(tmp_path / "par" / "results.h5")
    assert a.keys() == b.keys()
    for key in a:
        for name in a[key]:
            assert np.array_equal(a[key][name], b[key][name]), (key, name)
    # A sweep case continues its predecessor: the state it ended with is where it starts.
    case = next(c for c in cfg.cases() if c.previous is not None)
    assert a[case.previous.key]["final_state"].shape == a[case.key]["final_state"].shape
    # Resume: drop the last two cases of one chain (as a kill after its first case would) and
    # rerun; the chain goes on from the stored state, bit for bit as the uninterrupted run.
    chain = [c for c in cfg.cases() if c.branch is Branch.DOWN and c.speed_m_s == 12.0]
    store = ResultsStore(tmp_path / "resume")
    cut = parse_campaign(SWEEP)
    run_campaign(cut, store, workers=1, progress=False)
    with h5py.File(store.path, "r+") as f:
        for c in chain[1:]:
            del f["cases"][c.key]
            (store.case_dir / f"{c.key}.h5").unlink()  # the shards are the truth
    again = run_campaign(cut, store, workers=2, progress=False)
    assert (again.n_run, again.n_skipped) == (2, 10) and not again.failures
    c = _series(store.path)
    for key in a:
        for name in a[key]:
            assert np.array_equal(a[key][name], c[key][name]), (key, name)


def test_sweep_cases_are_phased_against_their_own_road(tmp_path):
    # A sweep case's road continues the phase of the case before it, so x1 does not start at
    # phase 0: the pitch phase is taken against x1's own. Main gave +-180 deg on half the
    # sweep cases of the paper campaign while their amplitudes agreed to 0.06 %.
    from porpoise.postproc.studies import analyse_cases

    spec = SWEEP | {
        "speeds_m_s": [6.0],
        "harmonic": SWEEP["harmonic"]
        | {
            "amplitude_m": 0.001,
            "frequencies_hz": [1.0, 2.55, 3.3],
            "steady_s": 4.0,
            "settle_s": 0.0,
        },  # automatic: 7 slowest time constants
    }
    cfg = parse_campaign(spec)
    store = ResultsStore(tmp_path / "out")
    assert not run_campaign(cfg, store, workers=1, progress=False).failures
    table = analyse_cases(store, cfg.cases(), cfg.postproc).harmonic
    assert not table.lifted.any()
    # RK4 at 1 ms: phase within 0.002 deg of T at 1 mm (docs/mjcf_model.md); 0.01 deg bound.
    assert np.max(np.abs(table.phase_error_deg)) < 0.01
    assert np.max(np.abs(table.amplitude_ratio - 1.0)) < 1e-3


@pytest.mark.parametrize("end_s", [16.67, 17.7, 20.0])
def test_road_phase_uses_the_pitch_fits_window(base, end_s):
    # The road's fit takes the pitch fit's whole periods also when the window starts between
    # samples (the paper campaign's report crashed: 3 periods found where the pitch had 4).
    from porpoise.postproc.analysis import LiftOffRecord, compare_harmonic

    f, amp, phase = 0.3, 0.015, 1.1
    t = np.arange(0.0, end_s, 0.01)
    road = amp * np.sin(2 * np.pi * f * t + phase)
    pitch = 1e-3 * np.sin(2 * np.pi * f * t + phase + 0.4)
    off = LiftOffRecord(np.zeros(2), np.zeros(2), np.full(2, 1e4), np.full(2, 1e5))
    row = compare_harmonic("k", base, 8.0, f, amp, t, pitch, 2.9, off, 0 * t, road_front_m=road)
    assert abs(row.sim_phase_rad[0] - 0.4) < 1e-9  # pitch against x1: exactly the lead
