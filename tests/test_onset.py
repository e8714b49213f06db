"""Lift-off onset: the linear critical amplitude against a closed form, the bisection logic,
and the simulated onset of a small campaign against the linear line."""

import dataclasses
import math

import numpy as np
import pytest

from porpoise.models import GRAVITY_M_S2, critical_amplitude_m, load_vehicle
from porpoise.roads import Start
from porpoise.sim import CampaignConfigError, ResultsStore, parse_campaign, run_campaign
from porpoise.sim.campaign_run import _stored_lifted
from porpoise.sim.onset import OnsetSearch, OnsetSpec, OnsetStatus


def test_critical_amplitude_one_axle_closed_form():
    # A symmetric vehicle (a = b, k1 = k2, c1 = c2) at f = n V / (a + b) sees the same input
    # at both axles in phase: pure bounce, each axle a mass m/2 on K = k + j w c over a
    # moving base. Its dynamic force per metre of road is |F/X| = |K| (m/2) w^2 / |K - (m/2)
    # w^2|, so the force reaches the static load (m/2) g at A_crit = g |K - (m/2) w^2| /
    # (w^2 |K|), whatever J is.
    base = load_vehicle("base")
    half = 1.5
    axle = dataclasses.replace(
        base.front, distance_m=half, tyre_stiffness_n_m=1.1e6, tyre_damping_n_s_m=12e3
    )
    sym = dataclasses.replace(base, front=axle, rear=axle)
    speed = 6.0
    for n in (1, 2, 3):
        f = n * speed / (2 * half)
        w = 2 * math.pi * f
        k = complex(1.1e6, w * 12e3)
        expected = GRAVITY_M_S2 * abs(k - 0.5 * sym.m * w * w) / (w * w * abs(k))
        # Same algebra in another order: round-off only.
        assert critical_amplitude_m(sym, f, speed) == pytest.approx(expected, rel=1e-10)


def _search(true_onset_m, spec=None):
    spec = spec or OnsetSpec(frequencies_hz=(1.8,), amplitude_min_m=1e-3, amplitude_max_m=0.05)
    v = load_vehicle("base")
    return OnsetSearch(v, 8.0, 1.8, Start.ABRUPT, spec, make_case=lambda a: a)


def test_bisection_brackets_a_threshold_and_replays():
    for true in (0.004, 0.0059, 0.0061, 0.011, 0.02):
        s = _search(true)
        n = 0
        while (amp := s.advance(lambda c: None)) is not None:
            s.record(amp, amp >= true)
            n += 1
        r = s.result()
        assert r.status is OnsetStatus.FOUND and r.lo_m < true <= r.hi_m
        # The last bracket: 6 geometric halvings of the first one (2.1 wide) or of a moved one
        # (a factor of 2).
        assert r.hi_m / r.lo_m in (pytest.approx(2.1 ** (1 / 64)), pytest.approx(2 ** (1 / 64)))
        assert r.rides == n
        # Replaying the same outcomes asks for nothing more and ends the same way.
        again = _search(true)
        assert again.advance(lambda c, s=s: s.outcomes.get(c)) is None
        assert again.result() == r


def test_bisection_out_of_range():
    s = _search(0.0)
    while (amp := s.advance(lambda c: None)) is not None:
        s.record(amp, True)
    assert s.result().status is OnsetStatus.BELOW_RANGE and s.result().hi_m == 1e-3
    s = _search(1.0)
    while (amp := s.advance(lambda c: None)) is not None:
        s.record(amp, False)
    assert s.result().status is OnsetStatus.ABOVE_RANGE and s.result().lo_m == 0.05
    assert math.isnan(s.result().estimate_m)


ONSET = {
    "name": "onset",
    "vehicles": ["base"],
    "speeds_m_s": [8.0],
    "output_rate_hz": 100.0,
    "timestep_s": 0.001,
    "onset": {
        "frequencies_hz": [1.8],
        "starts": ["abrupt", "ramp"],
        "ramp_s": 6.0,
        "steps": 3,
        "steady_s": 4.0,
        "amplitude_max_m": 0.03,
    },
}


def test_simulated_onset_on_the_linear_line(tmp_path):
    # At the pitch resonance the response stays on one branch for both starts: the rig is
    # the linear model until a tyre force first reaches zero, so the onset is A_crit within
    # one bisection step (2.1^(1/8) = 9.7 % after 3 halvings).
    cfg = parse_campaign(ONSET)
    store = ResultsStore(tmp_path / "onset")
    run = run_campaign(cfg, store, workers=2, progress=False)
    # Each search: both ends of the first bracket, then 3 halvings.
    assert not run.failures and run.n_run == 2 * (2 + 3)
    finished = store.finished_keys()
    for search in cfg.onset_searches():
        assert search.advance(lambda c: _stored_lifted(store, c, finished)) is None
        r = search.result()
        step = 2.1 ** (1 / 8)
        assert r.status is OnsetStatus.FOUND
        assert r.lo_m / step <= r.linear_m <= r.hi_m * step, (r.start, r.lo_m, r.hi_m)
    # Everything stays in the store, and a rerun has nothing left to do.
    again = run_campaign(cfg, store, workers=1, progress=False)
    assert again.n_run == 0 and again.n_skipped == 10
    assert len(store.consolidated_keys()) == 10
    assert np.isfinite(r.estimate_m)


def test_onset_with_several_models_is_refused():
    # models = ["rig", "fiala"] with [onset] ran the searches on the rig only, silently; the
    # ablation's ladder the same on its first step.
    base = {
        "name": "o",
        "vehicles": ["base"],
        "speeds_m_s": [8.0],
        "onset": {"frequencies_hz": [1.8], "steady_s": 3.0},
    }
    with pytest.raises(CampaignConfigError) as refused:
        parse_campaign(base | {"models": ["rig", "fiala"]})
    assert str(refused.value) == (
        '<in memory>: [onset] with models = ["rig", "fiala"]: the onset searches ride one '
        "model (they would run on the first only); allowed: [onset] with one mode (a campaign "
        'per model), or models = ["rig", "fiala"] without [onset]'
    )
    with pytest.raises(CampaignConfigError, match=r"\[onset\] with \[ablation\]"):
        parse_campaign(base | {"ablation": {"steps": ["rig", "wheel_radius"]}})
    fiala = parse_campaign(base | {"mode": "fiala"})  # one model: its searches ride it
    assert {s.make_case(0.01).mode for s in fiala.onset_searches()} == {fiala.mode}


def test_onset_sentence_names_the_starts_that_differ():
    # The lift-off campaign's pattern: ramped starts on A_crit, abrupt ones lifting earlier at
    # 1.5 Hz (the start's transient). The verdict said "in 21 of 24" and no more.
    from porpoise.postproc.analysis import OnsetPoint, onset_sentence

    a = 0.042
    points = [
        OnsetPoint("base", 4.0, 1.5, "abrupt", "found", 0.0312, 0.0315, a),
        OnsetPoint("base", 4.0, 1.8, "abrupt", "found", 0.99 * a, 1.002 * a, a),
        OnsetPoint("base", 4.0, 1.5, "ramp", "found", 0.993 * a, 1.002 * a, a),
        OnsetPoint("base", 4.0, 2.4, "ramp", "below_range", 0.0, 0.001, a),
    ]
    text = onset_sentence(points)
    assert text.startswith("Onset of lift-off: 4 bisection searches; where an onset was found (3)")
    assert "lies within one bisection step of the simulated one in 2." in text
    # sqrt(31.2 x 31.5) / 42 = 0.75; 0.996; 0.997.
    assert (
        "abrupt starts 1 of 2 (simulated onset 0.75-1.00 times A_crit; differs at 1.50 Hz: 0.75)"
        in text
    )
    assert "ramp starts 1 of 1 (simulated onset 1.00 times A_crit)" in text
    assert text.endswith(
        "1 found no onset in the searched amplitudes (1 lifted already at the smallest); A_crit "
        "lies on the same side of the range in 0 of them."
    )  # lifted at 1 mm, A_crit 42 mm: the linear model does not predict that
    # Out of range on A_crit's side is consistent with it (the table said "differs"):
    assert OnsetPoint("base", 8.0, 1.8, "abrupt", "below_range", 0.0, 0.03, 0.006).agrees
    assert OnsetPoint("base", 8.0, 3.0, "ramp", "above_range", 0.01, np.inf, 0.0224).agrees
    assert not OnsetPoint("base", 8.0, 3.0, "ramp", "above_range", 0.03, np.inf, 0.0224).agrees
    assert onset_sentence(points[3:]).startswith(
        "Onset of lift-off: 1 bisection search; none found an onset in its amplitudes. 1 found"
    )
    # One start, all agreeing: the short sentence alone.
    assert onset_sentence(points[2:3]).endswith("simulated one in 1.")
