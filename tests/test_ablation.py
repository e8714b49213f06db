"""The ablation ladder's arithmetic: contributions add up to the total difference."""

import numpy as np
import pytest

from postproc.ablation import build_ladder, ladder_sentences
from postproc.campaign_analysis import CampaignAnalysis, HarmonicTable


def _table(sim_amp, lifted_share):
    n = len(sim_amp)
    return HarmonicTable(
        key=[f"k{i}" for i in range(n)],
        vehicle=["base"] * n,
        speed_m_s=np.array([12.0, 12.0, 4.0][:n]),
        freq_hz=np.array([1.8, 2.4, 1.0][:n]),
        amplitude_m=np.full(n, 0.015),
        sim_amplitude_rad=np.asarray(sim_amp, dtype=float),
        sim_phase_rad=np.zeros(n),
        sim_half_range_rad=np.asarray(sim_amp, dtype=float),
        steady=np.ones(n, dtype=bool),
        lin_amplitude_rad=np.array([0.085, 0.012, 0.010][:n]),
        lin_phase_rad=np.zeros(n),
        share_off_ground=np.column_stack([lifted_share, np.zeros(n)]),
        longest_flight_s=np.zeros((n, 2)),
        min_force_ratio=np.ones((n, 2)),
        lin_force_ratio=np.ones((n, 2)),
    )


def _analysis(sim_amp, share):
    return CampaignAnalysis(campaign={}, vehicles={}, harmonic=_table(sim_amp, share))


def test_contributions_sum_to_total_and_shares_to_one():
    steps = [
        ("rig", _analysis([0.031, 0.0119, 0.010], [0.4, 0.0, 0.0])),
        ("unsprung_mass", _analysis([0.031, 0.0119, 0.010], [0.4, 0.0, 0.0])),
        ("wheel_radius", _analysis([0.030, 0.0118, 0.010], [0.38, 0.0, 0.0])),
        ("horizontal_forces", _analysis([0.028, 0.0121, 0.010], [0.41, 0.0, 0.0])),
    ]
    ladder = build_ladder(steps)
    h = ladder.harmonic
    assert ladder.steps == ("linear", "rig", "unsprung_mass", "wheel_radius", "horizontal_forces")
    total = h.amplitude_rad[:, -1] - h.amplitude_rad[:, 0]
    np.testing.assert_allclose(h.contribution_rad.sum(axis=1), total, rtol=0, atol=1e-15)
    # Case 0: 0.085 -> 0.028, of which 0.054 from lift-off (rig): 54/57 = 94.7 %.
    assert h.share[0, 0] == pytest.approx(0.054 / 0.057, rel=1e-12)
    np.testing.assert_allclose(np.nansum(h.share[:2], axis=1), 1.0, rtol=1e-12)
    # Case 2 has no difference at all: its shares are undefined, not 0/0 garbage.
    assert np.all(np.isnan(h.share[2]))
    text = ladder_sentences(ladder)
    assert text[0].startswith("base at 12 m/s, 1.80 Hz") and "95 % from rig" in text[0]


def test_missing_case_in_a_step_is_refused():
    steps = [
        ("rig", _analysis([0.031, 0.0119], [0.4, 0.0])),
        ("wheel_radius", _analysis([0.030], [0.38])),
    ]
    with pytest.raises(ValueError, match="wheel_radius"):
        build_ladder(steps)
