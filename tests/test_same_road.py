"""The linear response to the very road a ride saw: closed form, and MuJoCo's rig against it.

The MuJoCo test rides the paper campaign's 1 m/s random case (150 s, tyres on the road after
the start transient) once, about a second.
"""

from __future__ import annotations

import numpy as np
import pytest

from porpoise.models import load_vehicle, slowest_time_constant_s, transmittance
from porpoise.postproc.analysis import (
    CAMPAIGN_ESTIMATOR,
    LiftOffRecord,
    ThirdOctaveBands,
    compare_random,
    same_road_response,
    settling_time_s,
)
from porpoise.roads import HarmonicRoad
from porpoise.sim import CaseKind, load_campaign
from porpoise.sim.campaign_run import simulate_case


def test_harmonic_road_gives_the_transmittance():
    # On a sine road x1 = A sin(w t), x2 = x1 delayed by (a + b)/V, so the steady response is
    # |T(jw)| A at arg T (eq. 5). The FFT convolution is exact for the sampled input but for
    # the start (rest on a flat road before t = 0): after 12 slowest time constants the
    # transient is e^-12 = 6e-6 of the input's step, and the sine fit's own error ~1e-9.
    v = load_vehicle("base")
    speed, f_hz, amp = 6.0, 1.7, 0.015
    road = HarmonicRoad.from_frequency(f_hz, speed, amp)
    t = np.arange(0.0, 60.0, 0.01)
    r = same_road_response(v, road, speed, t, start_distance_m=v.wheelbase_m)
    keep = t >= 30.0
    tt = t[keep]
    # Least squares of pitch = p sin(w t) + q cos(w t) (the road is h = A sin(2 pi s/lambda),
    # s = a + b + V t, so the front input is A sin(w t + phase0)).
    w = 2 * np.pi * f_hz
    phase0 = 2 * np.pi * v.wheelbase_m / road.wavelength_m
    basis = np.column_stack([np.sin(w * tt + phase0), np.cos(w * tt + phase0)])
    (p, q), *_ = np.linalg.lstsq(basis, r.pitch_rad[keep], rcond=None)
    T = complex(transmittance(v, f_hz, speed))
    assert complex(p, q) == pytest.approx(complex(T.real, T.imag) * amp, rel=1e-5)
    # Acceleration is -w^2 pitch, up to the end of the record: the ramp out of the road
    # matches its height, rate and curvature (the latter by a one-sided difference, O(step)),
    # so what rings back into the last samples is ~1e-5 of the amplitude.
    acc = r.pitch_acc_rad_s2[keep]
    np.testing.assert_allclose(acc, -(w**2) * r.pitch_rad[keep], atol=1e-4 * np.max(np.abs(acc)))


def test_oversampled_equals_band_limited_input():
    # A road band-limited below the output's Nyquist frequency gives the same response from
    # output-rate samples as from step-rate samples (the picking then loses nothing).
    v = load_vehicle("base")
    config = load_campaign("quick")
    case = next(c for c in config.cases() if c.kind is CaseKind.RANDOM and c.speed_m_s == 4.0)
    road = case.road()
    t = np.arange(round(case.duration_s * case.output_rate_hz)) / case.output_rate_hz
    a = same_road_response(v, road, 4.0, t, case.start_distance_m, oversample=1)
    b = same_road_response(v, road, 4.0, t, case.start_distance_m, oversample=10)
    # Road content ends at V / lambda_min = 0.4 x 100 Hz = 40 Hz < 50 Hz, so the two sample
    # grids hold the same road. They differ in how the ramp in at t = 0 aliases, a transient
    # that decays with the slowest time constant tau: after the settle time (7 tau) 1e-3 of
    # the response, after 25 s (12 tau) below 1e-5 of it.
    tau = slowest_time_constant_s(v)
    late = t >= 12.0 * tau
    scale = np.std(a.pitch_rad[late])
    assert np.max(np.abs(a.pitch_rad[late] - b.pitch_rad[late])) < 1e-4 * scale
    keep = t >= settling_time_s(v, 1.0)
    assert np.max(np.abs(a.pitch_rad[keep] - b.pitch_rad[keep])) < 3e-3 * scale


@pytest.fixture(scope="module")
def paper_1_m_s():
    """The paper campaign's random case at 1 m/s, ridden, and its comparison."""
    config = load_campaign("paper")
    case = next(c for c in config.cases() if c.kind is CaseKind.RANDOM and c.speed_m_s == 1.0)
    ride = simulate_case(case)
    s = ride["series"]
    lo = ride["attrs"]["liftoff"]
    liftoff = LiftOffRecord(
        np.asarray(lo["share_off_ground"]),
        np.asarray(lo["longest_flight_s"]),
        np.asarray(lo["min_tyre_force_n"]),
        np.asarray(lo["max_tyre_force_n"]),
    )
    post = config.postproc
    c = compare_random(
        case.key,
        case.vehicle,
        case.road(),
        case.speed_m_s,
        s["t_s"],
        s["pitch_rad"],
        s["pitch_acc_rad_s2"],
        ThirdOctaveBands.standard(post.band_lo_hz, post.band_hi_hz),
        post.confidence,
        post.welch_segment_s,
        liftoff,
        spectrum=case.spectrum,
        start_distance_m=case.start_distance_m,
        oversample=round(1.0 / (case.timestep_s * case.output_rate_hz)),
    )
    return case, s, c


def test_rig_without_liftoff_matches_same_road_linear(paper_1_m_s):
    # Issue 12's done-when: the rig without lift-off (1 m/s on the paper road), simulated
    # over same-road linear band RMS, is 1 within 0.5 % in every band. Both series go
    # through the same estimator over the same window, so the record's finite length, its
    # edges and the window's leakage cancel; left are the ride's numerics: RK4 holds each
    # step's control, a sinc(pi f dt) filter of the road, 1 - (pi f dt)^2 / 6 = -8.3e-4 at the
    # top band's upper edge (22.4 Hz, dt = 1 ms), the integrator's truncation (< 1e-5), and the
    # start transients' remainder after 7 time constants under the taper (< 1e-5).
    # "Without lift-off" as the campaign counts it: each tyre off the road for less than one
    # step in 10^4 (here two flights of 13 and 14 ms, at 36.5 s and 51.7 s, too short to
    # move a band RMS by 1e-4).
    case, s, c = paper_1_m_s
    assert not c.lifted
    pitch = c.pitch_ratio_same_road
    acc = c.acc_ratio_same_road
    assert np.all(np.abs(pitch - 1.0) < 0.005), pitch
    assert np.all(np.abs(acc - 1.0) < 0.005), acc
    # The error budget itself: the sinc of the control hold at each band's upper edge, plus
    # 2e-4 for the rest; pitch acceleration, MuJoCo's qacc at the step's start, reads a
    # further +6.4e-4 in every band (measured 6.0e-4 .. 8.6e-4).
    sinc = (np.pi * c.bands.upper_hz * case.timestep_s) ** 2 / 6.0
    assert np.all(np.abs(pitch - 1.0) < sinc + 2e-4), pitch - 1.0
    assert np.all(np.abs(acc - 1.0) < sinc + 1e-3), acc - 1.0


def test_same_road_ratio_is_free_of_chance(paper_1_m_s):
    # The ensemble comparison of the same ride scatters by the road's chance (several %
    # in the low bands of one 136 s record); the same-road linear carries that same chance.
    _, _, c = paper_1_m_s
    chance = np.abs(c.same_road_over_ensemble - 1.0)
    model = np.abs(c.pitch_ratio_same_road - 1.0)
    assert np.max(chance) > 10 * np.max(model)
    assert c.estimator == CAMPAIGN_ESTIMATOR.label


def test_same_road_sentence_claims_numerics_only_where_they_hold():
    # A measured profile's ride with both tyres on differed by 0.54 % in one band while the
    # sentence said "numerics only (< 0.5 %)"; it now gives what it measured.
    from types import SimpleNamespace

    from porpoise.postproc.analysis.metrics import _same_road_sentence

    def ride(worst):
        return SimpleNamespace(
            vehicle="base", speed_m_s=4.0, seed=0, road_label="profile road.csv", lifted=False,
            pitch_ratio_same_road=np.array([1.0, 1.0 + worst, 0.999]),
            has_road_content=np.array([True, True, True]), share_off_ground=np.zeros(2),
        )  # fmt: skip

    clean = _same_road_sentence(SimpleNamespace(random=[ride(0.001)], point_contact=True))
    assert "4 m/s within 0.1 %" in clean and "numerics only (< 0.5 %)" in clean
    off = _same_road_sentence(SimpleNamespace(random=[ride(0.0054)], point_contact=True))
    assert "numerics only" not in off
    assert "the rides differ by up to 0.54 %, more than the numerics alone give" in off
