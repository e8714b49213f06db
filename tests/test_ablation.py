"""The ablation ladder: contributions add up to the total difference; the campaign end to end."""

import csv
import html
import json
import re
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

from porpoise.postproc import CampaignAnalysis, HarmonicTable, build_ladder, ladder_sentences
from porpoise.postproc.studies import TableBlock, report_campaign
from porpoise.sim.campaign import parse_campaign
from porpoise.sim.campaign_run import run_campaign
from porpoise.sim.store import ResultsStore


def _table(sim_amp, lifted_share):
    n = len(sim_amp)
    return HarmonicTable(
        key=[f"k{i}" for i in range(n)],
        vehicle=["base"] * n,
        start=["abrupt"] * n,
        branch=["single"] * n,
        speed_m_s=np.array([12.0, 12.0, 4.0][:n]),
        freq_hz=np.array([1.8, 2.4, 1.0][:n]),
        amplitude_m=np.full(n, 0.015),
        sim_amplitude_rad=np.asarray(sim_amp, dtype=float),
        sim_phase_rad=np.zeros(n),
        sim_half_range_rad=np.asarray(sim_amp, dtype=float),
        sim_peak_rad=np.asarray(sim_amp, dtype=float),
        bounce_amplitude_m=np.full(n, 0.01),
        strobe_spread=np.zeros(n),
        steady=np.ones(n, dtype=bool),
        sim_drift=np.zeros(n),
        bounce_drift=np.zeros(n),
        path_lag_wavelengths=np.zeros(n),
        lin_amplitude_rad=np.array([0.085, 0.012, 0.010][:n]),
        lin_phase_rad=np.zeros(n),
        share_off_ground=np.column_stack([lifted_share, np.zeros(n)]),
        longest_flight_s=np.zeros((n, 2)),
        min_force_ratio=np.ones((n, 2)),
        max_force_ratio=np.ones((n, 2)),
        lin_force_ratio=np.ones((n, 2)),
    )


def _analysis(sim_amp, share):
    return CampaignAnalysis(vehicles={}, harmonic=_table(sim_amp, share))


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
    assert text[0].startswith("base at 12 m/s, 1.80 Hz (abrupt start)")
    assert "95 % from lift-off (rig)" in text[0]


def test_missing_case_in_a_step_is_refused():
    steps = [
        ("rig", _analysis([0.031, 0.0119], [0.4, 0.0])),
        ("wheel_radius", _analysis([0.030], [0.38])),
    ]
    with pytest.raises(ValueError, match="wheel_radius"):
        build_ladder(steps)


def test_ablation_campaign_end_to_end(tmp_path):
    root = Path(__file__).resolve().parent.parent
    cfg = parse_campaign(
        {
            "name": "abl",
            "vehicles": [str(root / "campaigns" / "vehicles" / "base_axles.toml")],
            "speeds_m_s": [12.0],
            "harmonic": {
                "amplitude_m": 0.015,
                "frequencies_hz": [1.0, 1.79],
                "settle_s": 6.0,
                "steady_s": 6.0,
            },
            "ablation": {"steps": ["rig", "unsprung_mass", "wheel_radius", "horizontal_forces"]},
            "postproc": {"bundled": False},  # the bundled versions: the bundled report's test
        }
    )
    store = ResultsStore(tmp_path)
    run = run_campaign(cfg, store, workers=1, progress=False)
    assert run.n_run == 8 and not run.failures
    out = report_campaign(store, cfg)
    page = out.report.read_text()
    assert "Assumption ablation" in page
    # Which code simulated the rides, every step's: all 8 by this one.
    from porpoise.sim import code_version

    assert f"porpoise {code_version()} (8 rides)" in html.unescape(page)
    # One start, no sweeps: coexistence not looked for (it read "0 of 8 rides sit on one of
    # several coexisting steady states", as if tested); the verdict names the first model.
    assert "Coexisting steady states are not looked for: every input is ridden one way" in page
    assert "findings are of the campaign&#x27;s first step, lift-off (rig);" in page
    # At the pitch resonance nearly all of the difference from the linear model is lift-off
    # (the rig step); the unsprung mass changes nothing (it is part of m and J).
    share_rig = re.search(
        r"1\.79 Hz \(abrupt start\): .*? of that difference (-?\d+) % from lift-off", page
    )
    assert share_rig and 95 <= int(share_rig.group(1)) <= 105
    # The section's table of each step's largest change [mrad], as data.
    (section,) = [s for s in out.sections if s.title.startswith("Assumption ablation")]
    tables = [b for b in section.blocks if isinstance(b, TableBlock)]
    largest = next(t for t in tables if t.columns[0].label == "step")
    change = {row[0]: row[1] for row in largest.rows}
    assert change["unsprung mass"] < 1e-6
    # ... and where: the ride, its amplitude before and after the step (their difference).
    for step, mrad, speed, f, how, before, after, _ in largest.rows:
        if mrad == 0.0:  # a step that changes nothing names no ride (unsprung mass here)
            assert (speed, f, how, before, after) == (None,) * 5, step
            continue
        assert speed == 12.0 and f in (1.0, 1.79) and how == "single, abrupt", step
        assert abs(after - before) == pytest.approx(mrad, rel=1e-12, abs=1e-15), step
    assert '<td class="l">unsprung mass</td>' in page
    # Each geometry step against the linear model with its contact geometry: the horizontal
    # forces' change at 12 m/s, 1 Hz (tyres on) is predicted by exact_geometry_transmittance
    # to first order in the slope: measured 0.60 % -> 0.014 % (the ablation campaign's 54
    # rides: 2.4 % -> 0.058 % in the median).
    text = html.unescape(page)
    said = re.search(
        r"In this step the tyre forces act at the wheel centres along the road normal .*? the "
        r"median of \|difference\| from ([\d.]+) % to ([\d.]+) %",
        text,
    )
    assert said, "no geometry sentence for the horizontal forces step"
    before, after = (float(x) for x in said.groups())
    assert before > 0.3 and after < before / 10, (before, after)
    assert "In this step rigid discs filter the road" in text
    # Each step's prediction names what it models: the disc step has no forces' lever arms.
    assert "contact geometry (the disc's effective road exact) predicts" in text
    # The ladder's CSV: each ride's sweep and start, each step's geometry ratio (1: the rig).
    with open(tmp_path / "figures" / "ablation_harmonic.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert {(r["branch"], r["start"]) for r in rows} == {("single", "abrupt")}
    assert all(float(r["geometry_ratio_rig"]) == 1.0 for r in rows)
    assert all(0.99 < float(r["geometry_ratio_wheel_radius"]) <= 1.0 for r in rows)
    # Every switch is recorded with each result.
    with h5py.File(store.path, "r") as f:
        steps = set()
        for g in f["cases"].values():
            ride = json.loads(g.attrs["ride"])
            assert {"mode", "drive_options"} <= set(ride)
            steps.add(
                (
                    json.loads(g.attrs["config"])["ablation_step"],
                    ride["mode"].lower(),
                    ride["drive_options"]["wheel_radius"],
                    ride["drive_options"]["horizontal_forces"],
                )
            )
    assert steps == {
        ("rig", "rig", False, False),
        ("unsprung_mass", "rig", False, False),
        ("wheel_radius", "drive", True, False),
        ("horizontal_forces", "drive", True, True),
    }
    # Every step's rides read and compared on a pool of two (start_analysis): the same tables.
    pooled = tmp_path.parent / f"{tmp_path.name}_pooled"
    shutil.copytree(tmp_path, pooled, ignore=shutil.ignore_patterns("figures"))
    report_campaign(ResultsStore(pooled), cfg, workers=2)
    # The report's files are listed for the next report in the folder (which deletes those it
    # does not write again: campaign_report.prune_stale_outputs).
    from porpoise.postproc.studies.campaign_report import WRITTEN_MANIFEST

    listed = json.loads((tmp_path / "figures" / WRITTEN_MANIFEST).read_text())
    assert {"ablation_harmonic.csv", "ablation_amplitude_base_axles.png"} <= set(listed)
    tables = sorted(p.name for p in (tmp_path / "figures").glob("*.csv"))
    assert {"ablation_harmonic.csv", "fig6_amplitude_base_axles.csv"} <= set(tables)
    for name in tables:
        assert (pooled / "figures" / name).read_text() == (tmp_path / "figures" / name).read_text()


def test_verdict_sentences_read_for_one_case_and_equal_ends():
    # "1 cases ... around the pitch and bounce resonances" (at 49 Hz), "0.0 mrad against 0.0
    # mrad", "1 of 2 rides are", ranges "+3.4 % to +3.4 %", "0.927-0.927".
    import dataclasses

    from porpoise.postproc.analysis import verdict
    from porpoise.postproc.analysis.ablation import _pct_range

    an = _analysis([0.000031, 0.0119], [0.4, 0.0])
    h = dataclasses.replace(an.harmonic, strobe_spread=np.array([0.5, 0.0]))
    text = " ".join(verdict(dataclasses.replace(an, harmonic=h)))
    assert "It fails where a tyre leaves the road: 1 case, at 12 m/s and 1.80 Hz. " in text
    assert "resonances" not in text
    assert "Largest difference at 12 m/s, 1.80 Hz: 0.0310 mrad against 85.0 mrad linear" in text
    assert "1 of 2 rides is not periodic" in text
    assert _pct_range(np.array([1.034, 1.034])) == "+3.4 %"
    assert _pct_range(np.array([0.98, 1.034])) == "-2.0 % to +3.4 %"


def test_ladder_sentences_never_minus_zero_and_random_steps_in_mrad():
    import dataclasses

    from porpoise.postproc.analysis.ablation import AblationLadder, RandomLadder, ladder_sentences

    # A step that moves the amplitude by +0.01 mrad of a -57 mrad total: "-0 %" before.
    steps = [
        ("rig", _analysis([0.031], [0.4])),
        ("unsprung_mass", _analysis([0.03101], [0.4])),
    ]
    (text,) = ladder_sentences(build_ladder(steps))
    assert "0 % from unsprung mass" in text and "-0 %" not in text
    # A random case whose net change is small: each step's change in mrad alone (its share
    # of the +0.5 mrad net change, 500 % and -400 %, read as nonsense).
    names = ("linear", "rig", "fiala")
    rms = np.array([[0.010, 0.0], [0.0125, 0.0], [0.0105, 0.0]])  # one band carries it all
    row = RandomLadder(names, "base", 10.0, 1, ("1", "2"), rms, rms, np.zeros((3, 2)))
    ladder = dataclasses.replace(build_ladder(steps), steps=names, harmonic=None, random=[row])
    assert isinstance(ladder, AblationLadder)
    (text,) = ladder_sentences(ladder)
    assert "+2.50 mrad from lift-off (rig), -2.00 mrad from full multibody model." in text
    assert "%" not in text and "(seed 1)" in text


def test_step_sentences_read_for_edge_cases():
    from porpoise.postproc.analysis import step_sentences

    # Every ride off the road: there is no "where both keep their tyres on" range (it read
    # "differ by - where both keep their tyres on the road").
    lifted = [
        ("rig", _analysis([0.031, 0.02], [0.4, 0.3])),
        ("drive", _analysis([0.03, 0.021], [0.4, 0.3])),
    ]
    text = step_sentences(build_ladder(lifted))[1]
    assert "differ by -3.2 % to +5.0 %, a tyre off the road in every ride" in text
    assert "where both keep" not in text and " - " not in text
    # A change of -0.019 % keeps its sign and size (it read "+0.0 %"); a step that changes
    # nothing says so (its "largest change" was the first row of zeros: "13.4 -> 13.4").
    on = [
        ("rig", _analysis([0.010], [0.0])),
        ("unsprung_mass", _analysis([0.010], [0.0])),
        ("touch_only", _analysis([0.010 * (1 - 1.9e-4)], [0.0])),
    ]
    first, second = step_sentences(build_ladder(on))[1:]
    assert "no ride changes at all." in first
    assert "differ by -0.019 % where both keep" in second
    assert "(10.0000 -> 9.9981 mrad)" in second  # the change shows (it read "10.0 -> 10.0")
    # Round-off reads as none (it read "differ by -0.00000000000013 % to -0.000000000000056 %"
    # and "(26.417630 -> 26.417630 mrad)": the drive mode against the rig, the same physics).
    same = [
        ("rig", _analysis([0.026417630, 0.02], [0.0, 0.0])),
        ("drive", _analysis([0.026417630 * (1 - 1.3e-15), 0.02 * (1 - 5.6e-16)], [0.0, 0.0])),
    ]
    text = step_sentences(build_ladder(same))[1]
    assert "differ by 0.0 % where both keep" in text, text
    assert "no ride changes by more than round-off (largest relative change 1e-15" in text
    assert "mrad)" not in text.split("round-off")[1]


def test_random_ladder_starts_from_the_rides_own_road(tmp_path):
    # The random ladder's linear value was the ensemble one, so the first step carried the
    # chance of the road: "-0.27 mrad from lift-off (rig)" at 4 m/s on class B, where no tyre
    # leaves the road. From the linear response to the very road, the rig step is numerics.
    from porpoise.postproc.studies import analyse_cases

    cfg = parse_campaign(
        {
            "name": "r",
            "vehicles": ["base"],
            "speeds_m_s": [4.0],
            "random": {"iso_class": "B", "duration_s": 23.0, "seeds": [1]},
            "ablation": {"steps": ["rig", "wheel_radius"]},
        }
    )
    store = ResultsStore(tmp_path)
    assert not run_campaign(cfg, store, workers=2, progress=False).failures
    steps = [(s, analyse_cases(store, c, cfg.postproc)) for s, c in cfg.step_cases().items()]
    ladder = build_ladder(steps)
    (r,) = ladder.random
    case = steps[0][1].random[0]
    assert not case.lifted
    np.testing.assert_array_equal(r.pitch_rms_rad[0], case.same_road_pitch_rms_rad)
    q = r.broadband_pitch_rms_rad()
    # Numerics of the rig against the same-road response: measured 9.4e-6 (the bands' bound
    # 7e-4, tests/test_random_profiles.py); against the ensemble value the same ride is 16 %
    # low (the chance of one 23 s road), which the rig step carried before.
    assert abs(q[1] / q[0] - 1.0) < 1e-4, q
    ensemble = np.sqrt(np.sum(case.lin_pitch_rms_rad**2))
    assert abs(q[1] / ensemble - 1.0) > 0.05


def test_ladder_sentence_says_when_a_ride_is_not_periodic():
    # The shares of a modulated ride's first-harmonic fits (1-2 % of drive torque or drawbar
    # pull) were given as if resolved; the same rig ride's fit moved by 1.4-2.4 % between a
    # 10 s and a 14 s window.
    import dataclasses

    def modulated(amp, share, spread):
        an = _analysis(amp, share)
        return dataclasses.replace(
            an, harmonic=dataclasses.replace(an.harmonic, strobe_spread=np.array([spread]))
        )

    steps = [("rig", modulated([0.031], [0.4], 0.3)), ("drive", modulated([0.030], [0.4], 0.005))]
    (text,) = ladder_sentences(build_ladder(steps))
    assert "The ride is not periodic at 1 of 2 steps" in text
    assert "spread over up to 30 % of the amplitude" in text
    steady = [("rig", modulated([0.031], [0.4], 0.0)), ("drive", modulated([0.030], [0.4], 0.0))]
    assert "not periodic" not in ladder_sentences(build_ladder(steady))[0]
