"""Coexisting steady states under lift-off: found and flagged by a campaign, each matching the
independent scipy model with the same start; branch logic on synthetic states."""

import csv
import dataclasses
import math

import numpy as np
import pytest

from porpoise.models import simulate_nonlinear
from porpoise.postproc import (
    SteadyState,
    coexistence,
    fit_steady_sine,
    states_differ,
    stroboscopic_spread,
)
from porpoise.postproc.studies import analyse_cases, report_campaign
from porpoise.sim import ResultsStore, parse_campaign, run_campaign

TWO_STARTS = {
    "name": "two_starts",
    "vehicles": ["base"],
    "speeds_m_s": [12.0],
    "output_rate_hz": 100.0,
    "timestep_s": 0.001,
    "harmonic": {
        "amplitude_m": 0.015,
        "frequencies_hz": [1.6, 2.0],
        "steady_s": 14.0,
        "start": ["abrupt", "ramp"],
        "ramp_s": 20.0,
    },
    # The campaign's vehicle only in the linear study: the bundled versions' Figs. 4-5 and
    # sensitivity are the bundled report's test (tests/test_campaign_report.py).
    "postproc": {"bundled": False},
}


@pytest.mark.slow
def test_both_states_at_12_m_s_flagged_and_matching_scipy(tmp_path):
    # The table (an independent scipy model, base vehicle, 12 m/s, 15 mm):
    # 1.6 Hz: abrupt 49 % front off, 42.8 mrad; ramped 10 %, 42.1 mrad; 2.0 Hz: abrupt 0 %
    # front (the rear lifts), 29.1 mrad; ramped 28 %, 27.6 mrad.
    cfg = parse_campaign(TWO_STARTS)
    store = ResultsStore(tmp_path / "out")
    run = run_campaign(cfg, store, workers=2, progress=False)
    assert not run.failures
    cases = cfg.cases()
    h = analyse_cases(store, cases, cfg.postproc).harmonic
    assert sorted(h.start) == ["abrupt", "abrupt", "ramp", "ramp"]
    assert np.all(h.coexisting) and np.all(h.lifted)
    for i, case in enumerate(cases):
        ref = simulate_nonlinear(
            case.vehicle,
            case.road(),
            case.speed_m_s,
            case.duration_s,
            100.0,
            stats_start_s=case.settle_s,
        )
        f = case.input_frequency_hz
        fit = fit_steady_sine(ref.t_s, ref.pitch_rad, f, case.settle_s, convergence_rtol=math.inf)
        # The bounds: 5 % in pitch amplitude, 3 points of time off the road. Both are
        # the same equations with the same start, so the agreement is much closer (the
        # integrators' errors, and the step-counted lift-off, measured below 1e-3).
        assert h.sim_amplitude_rad[i] == pytest.approx(fit.amplitude, rel=0.05), case.label
        assert np.max(np.abs(h.share_off_ground[i] - ref.share_off_ground)) < 0.03, case.label
    by = {(round(float(h.freq_hz[i]), 3), h.start[i]): i for i in range(len(h))}
    # The two states differ as the table says: at 1.6 Hz in bounce and time off the road.
    assert h.share_off_ground[by[(1.6, "abrupt")], 0] > 0.4
    assert h.share_off_ground[by[(1.6, "ramp")], 0] < 0.2
    # At 2.0 Hz the abrupt start lifts the rear tyre, the ramped one the front.
    assert (
        h.share_off_ground[by[(2.0, "abrupt")], 0]
        < 0.01
        < h.share_off_ground[by[(2.0, "abrupt")], 1]
    )
    assert h.share_off_ground[by[(2.0, "ramp")], 0] > 0.2
    # The report shows both states: summary.csv has the new columns, Fig. 6 a marker per
    # start and its CSV both rows, the section names the coexistence and the time histories.
    out = report_campaign(store, cfg)
    with out.summary_csv.open() as fh:
        rows = list(csv.DictReader(fh))
    for col in (
        "start",
        "branch",
        "half_peak_to_peak_rad",
        "peak_rad",
        "bounce_amp_m",
        "max_force_ratio_front",
        "max_force_ratio_rear",
        "periodic",
        "coexisting",
    ):
        assert col in rows[0], col
    assert {r["coexisting"] for r in rows} == {"True"}
    assert all(float(r["max_force_ratio_front"]) > 1.0 for r in rows)  # landings
    with (store.out_dir / "figures" / "fig6_amplitude_base.csv").open() as fh:
        fig6 = list(csv.DictReader(fh))
    assert sorted(r["start"] for r in fig6) == ["abrupt", "abrupt", "ramp", "ramp"]
    page = out.report.read_text()
    assert "two or more steady states coexist" in page
    assert (store.out_dir / "figures" / "time_histories.png").is_file()
    assert (store.out_dir / "figures" / "time_histories_2.csv").is_file()  # the pair


def _state(pitch, bounce, front, rear=0.0):
    return SteadyState(pitch, bounce, (front, rear), max(front, rear) > 1e-4)


def test_branch_tolerances():
    a = _state(0.030, 0.010, 0.0)
    assert not states_differ(a, _state(0.0304, 0.0105, 0.0))  # 1.3 %, 5 %: same branch
    assert states_differ(a, _state(0.050, 0.010, 0.0))  # pitch
    assert states_differ(a, _state(0.030, 0.012, 0.0))  # bounce
    assert states_differ(a, _state(0.030, 0.010, 0.01))  # one lifts, the other not
    assert states_differ(_state(0.03, 0.01, 0.40), _state(0.03, 0.01, 0.30))  # 10 points
    assert not states_differ(_state(0.03, 0.01, 0.40), _state(0.03, 0.01, 0.38))
    # A fit that has not settled is known to within its drift: 8 % apart with drifts of 39 %
    # and 23 % (8 m/s, 1.8 Hz over a 4 s window: one modulated state, 0.45 % apart over 30 s)
    # is one state; settled fits (drift < 0.2 %) 8 % apart are two; a tyre lifting in one and
    # not the other, or 10 points off the road, still tells them apart.
    drifting = dataclasses.replace(_state(0.0271, 0.0397, 0.0, 0.377), pitch_drift=0.39)
    other = dataclasses.replace(_state(0.0249, 0.0428, 0.0, 0.414), pitch_drift=0.23)
    assert not states_differ(drifting, other)
    assert states_differ(_state(0.0271, 0.0397, 0.0, 0.377), _state(0.0249, 0.0397, 0.0, 0.377))
    assert states_differ(drifting, dataclasses.replace(other, share_off_ground=(0.0, 0.277)))
    assert states_differ(_state(0.03, 0.0397, 0.0), _state(0.03, 0.0460, 0.0))  # bounce 14 %
    assert not states_differ(
        _state(0.03, 0.0397, 0.0), dataclasses.replace(_state(0.03, 0.0460, 0.0), bounce_drift=0.1)
    )


def test_coexistence_intervals_and_jumps():
    f = [1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, 2.0]
    c = coexistence("base", 12.0, f, [False, False, True, True, False, False, True, False])
    assert c.intervals_hz == [(1.5, 1.6), (1.9, 1.9)]
    assert c.up_jumps_hz == [(1.6, 1.7), (1.9, 2.0)]
    assert c.down_jumps_hz == [(1.4, 1.5), (1.8, 1.9)]
    edge = coexistence("base", 12.0, [1.0, 1.1], [True, True])
    assert edge.intervals_hz == [(1.0, 1.1)] and not edge.up_jumps_hz and not edge.down_jumps_hz


def test_stroboscopic_spread_tells_periodic_from_modulated():
    t = np.arange(0.0, 30.0, 0.01)
    f = 1.8
    periodic = 0.02 * np.sin(2 * np.pi * f * t) + 0.005 * np.sin(4 * np.pi * f * t + 0.3)
    # A beat at 0.1 Hz: the envelope moves by 20 % over the window.
    beating = 0.02 * (1 + 0.2 * np.sin(2 * np.pi * 0.1 * t)) * np.sin(2 * np.pi * f * t)
    half = 0.02 * np.sin(2 * np.pi * f * t) + 0.004 * np.sin(np.pi * f * t)  # sub-harmonic
    # The spline between 100 Hz samples errs by (5/384) (w dt)^4 of a sine's amplitude:
    # 2e-6 at 1.8 Hz, 3.4e-5 of the quarter-amplitude second harmonic: below 2.1e-5 in all
    # (linear interpolation's (w dt)^2 / 8 was 1.6e-3).
    assert stroboscopic_spread(t, periodic, f, 10.0, 0.02) < 2.1e-5
    assert stroboscopic_spread(t, beating, f, 10.0, 0.02) > 0.1
    assert stroboscopic_spread(t, half, f, 10.0, 0.02) > 0.1


def test_stroboscopic_spread_of_a_fast_sine_is_its_interpolation_error():
    # 8.3 Hz from 100 Hz samples: linear interpolation erred by (w dt)^2 / 8 = 3.4e-2 of the
    # amplitude, above PERIODIC_SPREAD (a linear ride was "not periodic"); the spline's bound
    # (5/384) (w dt)^4 = 9.6e-4 holds, up to 16 Hz the spread stays below PERIODIC_SPREAD.
    from porpoise.postproc.analysis.branches import PERIODIC_SPREAD

    t = np.arange(0.0, 30.0, 0.01)
    for f in (8.3, 13.7, 16.0):
        w_dt = 2 * np.pi * f * 0.01
        spread = stroboscopic_spread(t, 0.02 * np.sin(2 * np.pi * f * t + 0.3), f, 10.0, 0.02)
        assert spread < min(5 / 384 * w_dt**4, PERIODIC_SPREAD), f
