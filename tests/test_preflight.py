"""Validated before the first ride (issue 9, items 4, 8, 9, 10 and the low warnings).

Each input that passed validation on main and then crashed the report after every ride (or
wrote outside out/, merged vehicles, asked for terabytes) is refused at once: one line
naming the key, its value and what is allowed, exit 2, no ride.
"""

import dataclasses
import re
import time

import numpy as np
import pytest
from conftest import ROOT

from porpoise.postproc.studies import check_postprocessing
from porpoise.scripts import run_campaign as script
from porpoise.sim import (
    BUDGET_LIMITS,
    CampaignConfigError,
    campaign_warnings,
    count_cases,
    estimate_budget,
    load_campaign,
    parse_campaign,
)

BASE = {
    "name": "pre",
    "vehicles": ["base"],
    "speeds_m_s": [12.0],
    "output_rate_hz": 100.0,
    "harmonic": {"frequencies_hz": [1.0, 2.0], "steady_s": 4.0},
}
BASE_TOML = (ROOT / "models" / "vehicles" / "base.toml").read_text()


def _variant(old: str, new: str, name: str) -> str:
    """base.toml with ``old`` replaced by ``new``, named ``name`` (a changed vehicle named
    "base" is refused beside the bundled one)."""
    return BASE_TOML.replace(old, new).replace('name = "base"', f'name = "{name}"')


@pytest.fixture
def no_rides(monkeypatch):
    """The script's run_campaign replaced by one that fails the test: 'before any ride'."""

    def ride(*args, **kwargs):
        raise AssertionError("a ride started")

    monkeypatch.setattr(script, "run_campaign", ride)


def _refused(tmp_path, capsys, toml_text: str, *extra) -> str:
    toml = tmp_path / "c.toml"
    toml.write_text(toml_text)
    with pytest.raises(SystemExit) as stop:
        script.main(["--config", str(toml), "--out", str(tmp_path / "o"), *extra])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    return err


# -- item 4: what crashed the report after the rides ----------------------------------------
def test_input_at_or_above_the_output_nyquist_is_refused(tmp_path, capsys, no_rides):
    for f in ("50.0", "60.0"):
        err = _refused(
            tmp_path,
            capsys,
            f'name = "n"\nvehicles = ["base"]\nspeeds_m_s = [12.0]\noutput_rate_hz = 100.0\n'
            f"[harmonic]\nfrequencies_hz = [{f}]\nsteady_s = 1.0\n",
        )
        assert f"harmonic.frequencies_hz gives an input of {float(f):g} Hz" in err
        assert "Nyquist frequency 50 Hz" in err and "allowed: input frequencies below 50 Hz" in err
    # Wavelengths: the frequency at the fastest speed counts; onset searches too.
    with pytest.raises(CampaignConfigError, match=r"harmonic.wavelengths_m gives .* 60 Hz"):
        parse_campaign(BASE | {"harmonic": {"wavelengths_m": [0.2], "steady_s": 1.0}})
    with pytest.raises(CampaignConfigError, match="onset.frequencies_hz gives"):
        parse_campaign(BASE | {"onset": {"frequencies_hz": [55.0], "steady_s": 1.0}})
    parse_campaign(BASE | {"harmonic": {"frequencies_hz": [49.0], "steady_s": 1.0}})  # below


def test_short_random_ride_is_refused(tmp_path, capsys, no_rides):
    # A 1 s random ride crashed the report in third_octave.py (">= 2 samples").
    err = _refused(
        tmp_path,
        capsys,
        'name = "r"\nvehicles = ["base"]\nspeeds_m_s = [12.0]\n[random]\nduration_s = 1.0\n',
    )
    assert "random.duration_s = 1.0 leaves a record of 0 s" in err
    assert "allowed: random.duration_s >= 22.7" in err
    check_postprocessing(parse_campaign(BASE | {"random": {"duration_s": 22.7}}))


def test_short_random_ride_is_analysed_at_the_limit(tmp_path):
    from porpoise.postproc.analysis import verdict, verdict_findings
    from porpoise.postproc.studies import analyse_cases
    from porpoise.sim import ResultsStore, run_campaign

    cfg = parse_campaign(
        {"name": "r", "vehicles": ["base"], "speeds_m_s": [12.0], "random": {"duration_s": 22.7}}
    )
    store = ResultsStore(tmp_path)
    run_campaign(cfg, store, progress=False)
    an = analyse_cases(store, cfg.cases(), cfg.postproc)
    assert np.all(np.isfinite(an.random[0].sim_pitch_rms_rad))
    # The verdict's note on the record length in each of its forms (it read "only from the
    # - Hz band up" when no band was long enough, "from the 5 Hz band up" when the 8 Hz one
    # was not).
    case = an.random[0]
    labels = case.bands.labels

    def note(enough):
        need = np.where(enough, 0.0, 2.0 * case.record_s)
        changed = dataclasses.replace(
            an, random=[dataclasses.replace(case, required_record_s=need)]
        )
        (text,) = [t for t in verdict(changed) if t.startswith("A record of")]
        return text

    assert note(case.required_record_s <= case.record_s) == (
        "A record of 9 s is too short to give the band RMS to ±10 % (at 90 % confidence) in "
        "any band (0.5-20 Hz), as the paper suspected of its 150 s."
    )
    top = np.arange(len(labels)) >= labels.index("10")
    assert " only from the 10 Hz band up; in the bands 0.5, 0.63, " in note(top)
    gap = top | (np.array(labels) == "5")
    assert " only in the bands 5, 10, 12.5, 16, 20 Hz; in 0.5, " in note(gap)
    assert note(np.ones(len(labels), bool)) == "A record of 9 s gives every band RMS to ±10 %."
    # Two speeds whose needs differ: the 8 Hz band long enough at one, not the other; the note
    # said "too short in ... 8 Hz" while the band table showed one speed long enough.
    need_a = np.where(top, 0.0, 2.0 * case.record_s)
    need_b = np.where(top | (np.array(labels) == "8"), 0.0, 2.0 * case.record_s)
    two = dataclasses.replace(
        an,
        random=[
            dataclasses.replace(case, required_record_s=need_a),
            dataclasses.replace(case, speed_m_s=6.0, required_record_s=need_b),
        ],
    )
    (text,) = [t for t in verdict(two) if t.startswith("A record of")]
    assert "only from the 10 Hz band up; in the bands 0.5, " in text
    assert "at every speed in 0.5, 0.63" in text and ", 6.3 Hz, at some speeds only in 8 Hz" in text
    # A group inside its intervals whose record resolves few bands: said (it read as a
    # confirmation, with 193-1140 s needed below 10 Hz against 136 s ridden).
    inside = dataclasses.replace(
        case,
        pitch_ci_lo=np.zeros(len(labels)),
        pitch_ci_hi=np.full(len(labels), np.inf),
        required_record_s=np.where(top, 0.0, 2.0 * case.record_s),
        share_off_ground=np.zeros(2),  # tyres on: the group that can hold
    )
    (group,) = [
        t for t in verdict(dataclasses.replace(an, random=[inside])) if t.startswith("At 12 m/s")
    ]
    n = len(labels)
    assert f"{n} of {n} bands (100 %) within the interval" in group
    assert f"(in 4 of these {n} bands the record resolves the band RMS to ±10 %" in group
    # Rides named by speed alone while that is unique, with seed and vehicle where several
    # share a speed (the verdict read "at 2 m/s (0.5 %), 2 m/s (2.5 %)").
    lifted = dataclasses.replace(case, share_off_ground=np.array([0.2, 0.0]))
    assert lifted.lifted

    def sentences(rides):
        return [t for t in verdict(dataclasses.replace(an, random=rides)) if "m/s" in t]

    one = sentences([lifted])
    assert any(
        t.startswith("Tyres left the random road for >= 5 % of the time at 12 m/s (front 20.0 %);")
        for t in one
    )
    # Off the road briefly (0.7 %): a note, not "not valid" beside a group that holds.
    brief = dataclasses.replace(case, share_off_ground=np.array([0.001, 0.007]))
    notes = [
        f
        for f in verdict_findings(dataclasses.replace(an, random=[brief]))
        if f.text.startswith("Tyres left the random road")
    ]
    assert [f.kind for f in notes] == ["note"]
    assert notes[0].text.startswith(
        "Tyres left the random road briefly (< 5 % of the time) at 12 m/s (front 0.1 %, rear 0.7 %)"
    )
    assert any("At 12 m/s (tyres off the ground >= 5 %" in t for t in one)
    # A lifted group whose band coverage passes is a note, not "What holds" beside "Tyres
    # left the random road ... not valid" (it sat under "holds" at 19.8 % off the road).

    covered = dataclasses.replace(lifted, pitch_ci_lo=0.0 * case.pitch_ci_lo)
    covered = dataclasses.replace(covered, pitch_ci_hi=np.full(len(labels), np.inf))
    kinds = {
        f.kind
        for f in verdict_findings(dataclasses.replace(an, random=[covered]))
        if "(tyres off the ground >= 5 %" in f.text
    }
    assert kinds == {"note"}
    seeds = sentences([lifted, dataclasses.replace(lifted, seed=7, key="k7")])
    assert any("at 12 m/s seed 1 (front 20.0 %), 12 m/s seed 7 (front 20.0 %);" in t for t in seeds)
    assert any("At 12 m/s seed 1, 12 m/s seed 7 (tyres off" in t for t in seeds)
    assert any("per ride over the bands: 12 m/s seed 1 " in t for t in seeds)
    # A rigid-disc contact (drive with wheel_radius, fiala) filters the road: the ratio to the
    # same-road linear response is not "numerics only" where the tyres stay on.
    # (This ride lifts off at 12 m/s, its tyres here put on by hand: its same-road ratio is
    # not 1, and the sentence says so rather than "numerics only"; with the simulated band
    # RMS equal to the same-road one it is numerics only.)
    on_case = dataclasses.replace(case, share_off_ground=np.zeros(2))
    on = dataclasses.replace(an, random=[on_case])
    (model,) = [t for t in verdict(on) if t.startswith("Model error alone")]
    assert "numerics only" not in model and "more than the numerics alone give" in model
    exact = dataclasses.replace(on_case, sim_pitch_rms_rad=on_case.same_road_pitch_rms_rad)
    on = dataclasses.replace(an, random=[exact])
    (model,) = [t for t in verdict(on) if t.startswith("Model error alone")]
    assert "it is numerics only (< 0.5 %)" in model
    disc = dataclasses.replace(on, point_contact=False)
    (model,) = [t for t in verdict(disc) if t.startswith("Model error alone")]
    assert "numerics only" not in model and "as rigid discs, which filter" in model
    two = sentences([lifted, dataclasses.replace(lifted, vehicle="v1", key="k1")])
    assert any("at base 12 m/s (front 20.0 %), v1 12 m/s (front 20.0 %);" in t for t in two)


def test_vehicle_name_that_is_a_path_is_refused(tmp_path, capsys, no_rides):
    # name = "a/b" crashed the report writing figures/fig6_amplitude_a/b.png.
    (tmp_path / "slash.toml").write_text(BASE_TOML.replace('name = "base"', 'name = "a/b"'))
    err = _refused(
        tmp_path,
        capsys,
        f'name = "v"\nvehicles = ["{tmp_path / "slash.toml"}"]\nspeeds_m_s = [12.0]\n'
        "[harmonic]\nfrequencies_hz = [1.0]\nsteady_s = 4.0\n",
    )
    assert "vehicle name = 'a/b' is not allowed; allowed: a file name" in err


def test_vehicle_named_like_a_bundled_one_is_refused_with_the_bundled(tmp_path, capsys, no_rides):
    # v1 with another k1, still named "v1": the report drew it as the bundled v1 in Fig. 4
    # and its sensitivity table held two "v1" columns.
    v1 = (ROOT / "models" / "vehicles" / "v1.toml").read_text()
    changed = re.sub(r"(?m)^(\s*tyre_stiffness_n_m\s*=\s*)[0-9.e+]+", r"\g<1>1.5e6", v1, count=1)
    assert changed != v1
    (tmp_path / "v1mod.toml").write_text(changed)
    (tmp_path / "v1copy.toml").write_text(v1)
    campaign = (
        'name = "v"\nvehicles = ["{}"]\nspeeds_m_s = [4.0]\n'
        "[harmonic]\nfrequencies_hz = [1.2]\nsteady_s = 4.0\n"
    )
    err = _refused(tmp_path, capsys, campaign.format(tmp_path / "v1mod.toml"))
    assert "v1mod.toml is named 'v1' like the bundled vehicle v1 but differs from it" in err
    assert "allowed: another name in that file, or postproc.bundled = false" in err
    # Without the bundled vehicles, or as an exact copy, it is the campaign's own v1.
    parse_campaign(
        BASE | {"vehicles": [str(tmp_path / "v1mod.toml")], "postproc": {"bundled": False}}
    )
    parse_campaign(BASE | {"vehicles": [str(tmp_path / "v1copy.toml")]})


# -- item 8: the campaign name is never a path ----------------------------------------------
@pytest.mark.parametrize("name", ["../../x", "/tmp/abs", "a/b", "..", ".hidden", ""])
def test_campaign_name_that_is_a_path_is_refused(tmp_path, capsys, monkeypatch, no_rides, name):
    monkeypatch.chdir(tmp_path)  # without --out the name would be out/<name>
    toml = tmp_path / "c.toml"
    toml.write_text(
        f'name = "{name}"\nvehicles = ["base"]\nspeeds_m_s = [12.0]\n'
        "[harmonic]\nfrequencies_hz = [1.0]\nsteady_s = 4.0\n"
    )
    with pytest.raises(SystemExit) as stop:
        script.main(["--config", str(toml)])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert f"name = {name!r} is not allowed; allowed: a file name" in err
    assert list(tmp_path.iterdir()) == [toml]  # nothing written anywhere


def test_names_with_spaces_dots_and_dashes_are_fine():
    for name in ("paper", "my campaign", "v1.2-final", "_x"):
        assert parse_campaign(BASE | {"name": name}).name == name


# -- item 9: vehicles that share a name ----------------------------------------------------
def test_vehicles_sharing_a_name_are_refused(tmp_path):
    with pytest.raises(CampaignConfigError, match="the same vehicle listed twice named 'base'"):
        parse_campaign(BASE | {"vehicles": ["base", "base"]})
    (tmp_path / "other.toml").write_text(BASE_TOML.replace("11053.0", "12000.0"))
    with pytest.raises(CampaignConfigError, match="two vehicles named 'base'"):
        parse_campaign(BASE | {"vehicles": ["base", str(tmp_path / "other.toml")]})


# -- item 10: the budget ----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("change", "what"),
    [
        ({"speeds_m_s": [1e-6]}, "simulates about 828 h, over the limit of 1 h per case"),
        ({"harmonic": {"frequencies_hz": [1.0], "steady_s": 1e9}}, "simulates about"),
        ({"harmonic": None, "random": {"duration_s": 1e9}}, "needs a memory of about"),
        ({"harmonic": None, "random": {"min_wavelength_m": 1e-7}}, "needs a memory of about"),
    ],
)
def test_over_budget_is_refused_unless_forced(tmp_path, capsys, no_rides, change, what):
    data = {k: v for k, v in (BASE | change).items() if v is not None}
    cfg = parse_campaign(data)
    with pytest.raises(ValueError, match=what):
        estimate_budget(cfg, 2).check()
    estimate_budget(cfg, 2).check(force=True)  # forced: no error


def test_million_cases_refused_at_once(tmp_path, capsys, no_rides):
    # Main expanded the million cases (minutes) and started a 43 h run without a question.
    speeds = ", ".join(f"{v:.4f}" for v in np.linspace(1.0, 12.0, 1000))
    freqs = ", ".join(f"{f:.5f}" for f in np.linspace(4.0, 5.0, 1000))
    t0 = time.perf_counter()
    err = _refused(
        tmp_path,
        capsys,
        f'name = "big"\nvehicles = ["base"]\nspeeds_m_s = [{speeds}]\n'
        f"[harmonic]\nfrequencies_hz = [{freqs}]\nsteady_s = 10.0\n",
        "--workers",
        "2",
    )
    assert time.perf_counter() - t0 < 30.0  # generous: it is a sum over 1000 speeds
    assert "over budget: the campaign (1000000 cases) takes a wall time of about" in err
    assert "--force" in err


def test_budget_is_printed_and_forced_runs(tmp_path, monkeypatch, capsys):
    # --force runs a campaign over a limit (here one made tiny on purpose).
    from porpoise.sim import CampaignRun

    monkeypatch.setitem(BUDGET_LIMITS, "total_wall_s", 1e-3)
    toml = tmp_path / "c.toml"
    toml.write_text(
        'name = "f"\nvehicles = ["base"]\nspeeds_m_s = [8.0]\n[harmonic]\n'
        "frequencies_hz = [1.5]\nsteady_s = 2.7\n"
    )
    argv = ["--config", str(toml), "--out", str(tmp_path / "o"), "--no-progress"]
    with pytest.raises(SystemExit):
        script.main(argv)
    assert "over the limit of 0.001 s" in capsys.readouterr().err
    started = []

    def run(config, store, **kwargs):
        started.append(config.name)
        return CampaignRun(n_cases=1, n_skipped=0, failures=[(config.cases()[0], "stub")])

    monkeypatch.setattr(script, "run_campaign", run)
    assert script.main([*argv, "--force"]) == 1 and started == ["f"]
    assert "budget: 1 cases" in capsys.readouterr().out


@pytest.mark.parametrize("name", ["paper", "quick", "ablation"])
def test_count_without_expanding_equals_the_expansion(name):
    cfg = load_campaign(name)
    assert count_cases(cfg) == len(cfg.cases())


def test_count_of_sweeps_singles_ramps_and_ablation():
    h = {"frequencies_hz": [1.0, 1.5, 2.0], "steady_s": 4.0, "start": ["abrupt", "ramp"]}
    for harmonic in (
        h,
        h | {"sweep": "up-down"},
        h | {"sweep": "up", "singles": [1.5]},
        {"wavelengths_m": [6.0, 8.0], "steady_s": 6.0, "sweep": "down"},
    ):
        data = BASE | {"speeds_m_s": [6.0, 12.0], "harmonic": harmonic}
        data |= {"random": {"duration_s": 30.0, "seeds": [1, 2]}}
        for extra in ({}, {"ablation": {"steps": ["rig", "wheel_radius"]}}):
            cfg = parse_campaign(data | extra)
            assert count_cases(cfg) == len(cfg.cases()), (harmonic, extra)


def test_paper_campaign_is_within_budget():
    cfg = load_campaign("paper")
    b = estimate_budget(cfg, 2)
    assert not b.violations() and b.n_cases == len(cfg.cases())
    # Measured about 1-2 minutes on 2 cores; the estimate is rounded up, not a schedule.
    assert b.wall_s < 3600.0


# -- low: questionable settings warn, and the run goes on -----------------------------------
def test_questionable_campaign_settings_warn(tmp_path):
    assert campaign_warnings(parse_campaign(BASE)) == []
    # A settle time shorter than a ride's transient (helper's finding: settle_s = 3 at 4 m/s
    # gave a 5 % error and "not periodic" without a word); the automatic one, or longer: none.
    short = {"frequencies_hz": [1.5], "settle_s": 3.0, "steady_s": 4.0}
    (text,) = campaign_warnings(
        parse_campaign(BASE | {"speeds_m_s": [4.0, 12.0], "harmonic": short})
    )
    assert text == (
        "<in memory>: harmonic.settle_s = 3 s is shorter than the transient of vehicle base "
        "at 4 m/s (11.4 s: the rear input's delay and 7 slowest time constants, what "
        "settle_s = 0 gives); its steady fit holds what is left of the transient"
    )
    # Fewer than 8 output samples per input period: the periodicity test cannot judge (a
    # linear ride at 23.3 Hz from 100 Hz samples was called "not periodic").
    fast = {"frequencies_hz": [1.0, 12.5, 23.3], "steady_s": 4.0}
    (text,) = campaign_warnings(parse_campaign(BASE | {"harmonic": fast}))
    assert text.startswith(
        "<in memory>: harmonic.frequencies_hz gives an input of 23.3 Hz, 4.29 output samples "
        "per period (output_rate_hz = 100): the test of periodicity errs by up to 6 %"
    )
    assert text.endswith("allowed without this warning: output_rate_hz >= 186.4")
    assert (
        campaign_warnings(parse_campaign(BASE | {"harmonic": fast | {"frequencies_hz": [12.5]}}))
        == []
    )
    long = short | {"settle_s": 11.4}
    assert campaign_warnings(parse_campaign(BASE | {"speeds_m_s": [4.0], "harmonic": long})) == []
    onset = {"frequencies_hz": [1.8], "settle_s": 1.0, "steady_s": 3.0}
    no_harmonic = {k: v for k, v in BASE.items() if k != "harmonic"}
    (text,) = campaign_warnings(parse_campaign(no_harmonic | {"onset": onset}))
    assert text.startswith("<in memory>: onset.settle_s = 1 s is shorter than the transient")
    coarse = parse_campaign(
        BASE | {"timestep_s": 0.05, "output_rate_hz": 20.0, "postproc": {"band_hi_hz": 8.0}}
    )
    assert any("steps per period" in w for w in campaign_warnings(coarse))
    (tmp_path / "k9.toml").write_text(_variant("1.1e6", "1e9", "k9"))
    stiff = parse_campaign(BASE | {"vehicles": [str(tmp_path / "k9.toml")]})
    assert any("steps per period" in w for w in campaign_warnings(stiff))
    fast = parse_campaign(
        BASE | {"output_rate_hz": 1000.0, "harmonic": {"frequencies_hz": [400.0], "steady_s": 1.0}}
    )
    assert any("amplitude is lost" in w for w in campaign_warnings(fast))


def test_unstable_step_is_refused_before_any_ride(tmp_path):
    (tmp_path / "c9.toml").write_text(_variant("11400.0", "1e9", "c9"))
    with pytest.raises(CampaignConfigError, match=r"timestep_s = 0.001 is unstable for vehicle"):
        parse_campaign(BASE | {"vehicles": [str(tmp_path / "c9.toml")]})
    # implicitfast integrates the tyre damping implicitly: allowed (with a warning).
    parse_campaign(BASE | {"vehicles": [str(tmp_path / "c9.toml")], "integrator": "implicitfast"})


@pytest.mark.filterwarnings("default::porpoise.sim.SettingWarning")
def test_warning_is_one_line_on_the_command_line(tmp_path, capsys, monkeypatch):
    # 25 ms: 17.8 steps per period of the base vehicle's 2.25 Hz bounce mode. The warning is
    # one line and the run goes on (here into a stub whose one case fails).
    camp = tmp_path / "w.toml"
    camp.write_text(
        'name = "w"\nvehicles = ["base"]\nspeeds_m_s = [8.0]\ntimestep_s = 0.025\n'
        "output_rate_hz = 40.0\n[harmonic]\nfrequencies_hz = [1.5]\n"
        "steady_s = 2.7\n[postproc]\nband_hi_hz = 15.0\n"
    )

    from porpoise.sim import CampaignRun

    def stop(config, store, **kwargs):
        return CampaignRun(n_cases=1, n_skipped=0, failures=[(config.cases()[0], "stub")])

    monkeypatch.setattr(script, "run_campaign", stop)
    status = script.main(["--config", str(camp), "--out", str(tmp_path / "o")])
    assert status == 1
    err = capsys.readouterr().err
    warned = [line for line in err.splitlines() if "warning:" in line]
    assert len(warned) == 1 and warned[0].startswith(f"{script._parser().prog}: warning: ")
    assert "17.8 steps per period" in warned[0]
    assert "Traceback" not in err and "warnings.warn" not in err


def test_band_range_without_a_band_is_refused(tmp_path, capsys, no_rides):
    # 0.52-0.6 Hz holds no nominal centre (0.5, 0.63): the harmonic analysis crashed after
    # the rides (ThirdOctaveBands.standard), the random check before them with a traceback.
    for table in ("[harmonic]\nfrequencies_hz = [1.5]\nsteady_s = 3.0\n", "[random]\n"):
        err = _refused(
            tmp_path,
            capsys,
            'name = "b"\nvehicles = ["base"]\nspeeds_m_s = [4.0]\n'
            f"{table}[postproc]\nband_lo_hz = 0.52\nband_hi_hz = 0.6\n",
        )
        assert "postproc.band_lo_hz = 0.52 .. band_hi_hz = 0.6 holds no third-octave" in err
        assert "allowed: a range holding at least one" in err
    # One centre is enough: 0.5 Hz.
    check_postprocessing(
        parse_campaign(BASE | {"postproc": {"band_lo_hz": 0.45, "band_hi_hz": 0.55}})
    )


def test_welch_segment_coarser_than_the_lowest_band_is_refused(tmp_path, capsys, no_rides):
    # 0.05 s segments put the Welch lines 20 Hz apart: the PSD map (Fig. 7, 0.2-10 Hz) was
    # empty and its figure crashed after the rides.
    err = _refused(
        tmp_path,
        capsys,
        'name = "w"\nvehicles = ["base"]\nspeeds_m_s = [4.0]\n[random]\nduration_s = 25.0\n'
        "[postproc]\nwelch_segment_s = 0.05\n",
    )
    assert "postproc.welch_segment_s = 0.05 puts the random roads' PSD lines 20 Hz apart" in err
    assert "allowed: postproc.welch_segment_s >= 2 s" in err
    random = {"random": {"duration_s": 25.0}}
    for seg_s, band_lo_hz in ((2.0, 0.5), (1.0, 1.0)):  # at the limit: one line per centre
        check_postprocessing(
            parse_campaign(
                BASE | random | {"postproc": {"welch_segment_s": seg_s, "band_lo_hz": band_lo_hz}}
            )
        )
    with pytest.raises(CampaignConfigError, match=r"welch_segment_s >= 1 s"):
        check_postprocessing(
            parse_campaign(
                BASE | random | {"postproc": {"welch_segment_s": 0.9, "band_lo_hz": 1.0}}
            )
        )
    # Harmonic campaigns have no Welch PSD: any segment.
    check_postprocessing(parse_campaign(BASE | {"postproc": {"welch_segment_s": 0.05}}))
