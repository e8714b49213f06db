"""Campaign files: expansion into cases, case keys, and bad configs refused before any run."""

import pytest

from porpoise.models import DrivenAxles, DriveOptions, Integrator, Mode
from porpoise.models.tyre import IDEAL_WHEEL_INERTIA_KG_M2, ideal_wheels
from porpoise.sim.campaign import CampaignConfigError, CaseKind, load_campaign, parse_campaign

GOOD = {
    "name": "t",
    "vehicles": ["base"],
    "speeds_m_s": [4.0, 12.0],
    "output_rate_hz": 100.0,
    "timestep_s": 0.001,
    "harmonic": {"amplitude_m": 0.015, "frequencies_hz": [1.0, 2.0], "steady_s": 5.0},
    "random": {"gd_omega0_m3": 1.55e-4, "duration_s": 20.0, "seeds": [1, 2]},
}


def test_paper_campaign_reproduces_the_paper():
    c = load_campaign()
    assert [v.name for v in c.vehicles] == ["base"]
    assert min(c.speeds_m_s) <= 1.0 and max(c.speeds_m_s) >= 12.0
    assert c.harmonic.amplitude_m == 0.015
    assert c.random.duration_s == 150.0
    # The paper's road, G_d(Omega0 = 1 rad/m) = 1.55e-4 m^3, w = 2.
    assert c.random.spectrum.gd_omega0_m3 == pytest.approx(1.55e-4, rel=1e-12)
    # Resonance (about 1.78 Hz) resolved to 0.1 Hz.
    f = sorted(c.harmonic.frequencies_hz)
    assert any(abs(x - 1.78) <= 0.05 for x in f)


def test_expansion_and_keys():
    c = parse_campaign(GOOD)
    cases = c.cases()
    assert len(cases) == 2 * 2 + 2 * 2
    harm = [x for x in cases if x.kind is CaseKind.HARMONIC]
    assert {round(x.input_frequency_hz, 12) for x in harm} == {1.0, 2.0}
    assert len({x.key for x in cases}) == len(cases)
    # Same config -> same keys; a change that changes a result -> a new key for that case only.
    again = parse_campaign(GOOD).cases()
    assert [x.key for x in again] == [x.key for x in cases]
    changed = dict(GOOD, harmonic=dict(GOOD["harmonic"], amplitude_m=0.010))
    new = parse_campaign(changed).cases()
    assert {x.key for x in new if x.kind is CaseKind.RANDOM} == {
        x.key for x in cases if x.kind is CaseKind.RANDOM
    }
    assert not {x.key for x in new if x.kind is CaseKind.HARMONIC} & {x.key for x in harm}


def test_automatic_settle_time_covers_slowest_mode():
    c = parse_campaign(GOOD)
    case = c.cases()[0]
    # The rear input starts (a + b)/V = 2.98 m / 4 m/s = 0.745 s late; then 7 time constants
    # of the slowest mode: the base vehicle's pitch mode decays at about
    # sigma = (c1 a^2 + c2 b^2) / (2 J) = 0.66 1/s (light-damping estimate), so 10.6 s.
    assert case.speed_m_s == 4.0
    assert case.settle_s == pytest.approx(0.745 + 10.6, abs=0.3)
    assert case.duration_s == pytest.approx(case.settle_s + 5.0)


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"speedz_m_s": [1.0]}, ["unknown key speedz_m_s"]),
        ({"speeds_m_s": [-1.0]}, ["speeds_m_s[0]", "-1.0", "> 0 m/s"]),
        ({"speeds_m_s": []}, ["speeds_m_s", "non-empty"]),
        ({"vehicles": ["v9"]}, ["unknown vehicle", "v9"]),
        ({"timestep_s": 0.0}, ["timestep_s", "> 0"]),
        ({"output_rate_hz": 300.0}, ["output_rate_hz", "whole number"]),
        ({"output_rate_hz": 20.0}, ["output_rate_hz", "top third-octave"]),
        ({"harmonic": {"frequencies_hz": [1.0], "wavelengths_m": [3.0]}}, ["exactly one"]),
        ({"harmonic": {"frequencies_hz": [1.0], "amplitude": 1}}, ["harmonic.amplitude"]),
        ({"random": {"seeds": [1, 1]}}, ["random.seeds"]),
        ({"random": {"iso_class": "Z"}}, ["iso_class", "'Z'", "A, B"]),
        ({"random": {"gd_n0_m3": 1e-3, "iso_class": "C"}}, ["at most one"]),
        ({"postproc": {"confidence": 1.5}}, ["confidence"]),
    ],
)
def test_bad_configs_fail_with_the_reason(change, words):
    data = dict(GOOD) | change
    with pytest.raises(CampaignConfigError) as err:
        parse_campaign(data, "bad.toml")
    for w in words:
        assert w in str(err.value)


def test_missing_file():
    with pytest.raises(CampaignConfigError, match="not found"):
        load_campaign("no/such/campaign.toml")


def test_steady_window_must_hold_four_periods():
    data = GOOD | {"harmonic": {"frequencies_hz": [0.3, 1.0], "steady_s": 10.0}}
    with pytest.raises(CampaignConfigError, match="4 periods"):
        parse_campaign(data)


def test_integrator_enters_the_case_key():
    rk4 = parse_campaign(GOOD).cases()
    euler = parse_campaign(GOOD | {"integrator": "Euler"}).cases()
    assert rk4[0].integrator is Integrator.RK4 and euler[0].integrator is Integrator.EULER
    assert not {c.key for c in rk4} & {c.key for c in euler}
    with pytest.raises(CampaignConfigError, match="integrator"):
        parse_campaign(GOOD | {"integrator": "leapfrog"})


def test_drive_mode_keys_enter_the_case_key():
    rig = parse_campaign(GOOD).cases()
    drive = parse_campaign(GOOD | {"mode": "drive"}).cases()
    disc = parse_campaign(GOOD | {"mode": "drive", "drive": {"wheel_radius": True}}).cases()
    assert rig[0].mode is Mode.RIG and drive[0].mode is Mode.DRIVE and disc[0].drive.wheel_radius
    assert "mode" not in rig[0].to_attrs()  # rig keys as before: stored results stay valid
    assert disc[0].to_attrs()["drive"]["wheel_radius"] is True
    keys = [{c.key for c in cases} for cases in (rig, drive, disc)]
    assert not keys[0] & keys[1] and not keys[1] & keys[2] and not keys[0] & keys[2]
    cfg = parse_campaign(GOOD | {"mode": "drive", "drive": {"horizontal_forces": True}})
    assert cfg.to_attrs()["drive"]["horizontal_forces"] is True


def test_the_tyre_plugin_source_enters_full_model_keys(monkeypatch):
    # A full-model ride stored with another version of models/tyre/fiala.c is run again;
    # the rig's keys do not depend on it (its stored rides stay valid).
    import hashlib

    import porpoise.models.tyre.fiala as fiala
    import porpoise.sim.campaign as campaign

    rig = [c.key for c in parse_campaign(GOOD).cases()]
    full = parse_campaign(GOOD | {"mode": "fiala"}).cases()
    full_keys = {c.key for c in full}
    source = hashlib.sha256(fiala._SOURCE.read_bytes()).hexdigest()[:16]
    assert full[0].to_attrs()["tyre_plugin_sha256"] == source
    assert "tyre_plugin_sha256" not in parse_campaign(GOOD).cases()[0].to_attrs()
    monkeypatch.setattr(campaign, "plugin_source_sha256", lambda: "another source")
    other = {c.key for c in parse_campaign(GOOD | {"mode": "fiala"}).cases()}
    assert len(other) == len(full_keys) and other.isdisjoint(full_keys)
    assert [c.key for c in parse_campaign(GOOD).cases()] == rig


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"mode": "road"}, ["mode", "'road'", "'rig' or 'drive'"]),
        ({"mode": "drive", "drive": {"radius": True}}, ["unknown key drive.radius"]),
        ({"mode": "drive", "drive": {"wheel_radius": 1}}, ["drive.wheel_radius", "true or false"]),
        ({"mode": "drive", "drive": 3}, ["drive", "a table"]),
        ({"drive": {"wheel_radius": True}}, ["[drive]", "mode 'rig'"]),
        ({"mode": "drive", "drive": {"driven_axles": "rear"}}, ["unknown key drive.driven_axles"]),
        ({"mode": "fiala", "drive": {"wheel_radius": True}}, ["unknown key drive.wheel_radius"]),
        ({"mode": "fiala", "drive": {"driven_axles": "all"}}, ["drive.driven_axles", "'both'"]),
        # a pull beyond the driven tyres' traction: the vehicle would slow down (RideConfig too)
        (
            {"mode": "fiala", "drive": {"driven_axles": "rear", "drawbar_pull_n": 5e4}},
            ["drive.drawbar_pull_n", "50000.0", "vehicle base", "allowed: < 40446 N"],
        ),
        (
            {"ablation": {"steps": ["rig", "drawbar_pull"], "drawbar_pull_n": 1e5}},
            ["ablation.drawbar_pull_n", "100000.0", "both axle(s)"],
        ),
        # a coasting vehicle would leave the path its road is fed along (RideConfig too)
        (
            {"models": ["rig", "fiala"], "drive": {"driven_axles": "none"}},
            ["drive.driven_axles", "'none'", "constant speed", "--amplitude 0"],
        ),
        ({"mode": "fiala", "drive": {"drawbar_pull_n": -1.0}}, ["drive.drawbar_pull_n", ">= 0"]),
        ({"models": ["rig"]}, ["models", "two or more"]),
        ({"models": ["rig", "fiala"], "mode": "rig"}, ["mode and models"]),
    ],
)
def test_bad_drive_keys_fail_with_the_reason(change, words):
    with pytest.raises(CampaignConfigError) as err:
        parse_campaign(GOOD | change, "bad.toml")
    for w in words:
        assert w in str(err.value)


def test_models_ride_the_same_roads():
    cfg = parse_campaign(
        GOOD | {"models": ["rig", "fiala"], "drive": {"driven_axles": "rear", "touch_only": True}}
    )
    per_step = cfg.step_cases()
    assert list(per_step) == ["rig", "fiala"]
    rig, full = per_step["rig"], per_step["fiala"]
    assert len(rig) == len(full) and {c.mode for c in full} == {Mode.FIALA}
    assert {c.drive for c in rig} == {DriveOptions()}
    assert {c.drive.driven_axles for c in full} == {DrivenAxles.REAR}
    # The same roads: case for case, the same speed, wavelength and seed.
    for a, b in zip(rig, full, strict=True):
        assert (a.speed_m_s, a.wavelength_m, a.seed) == (b.speed_m_s, b.wavelength_m, b.seed)
    assert cfg.to_attrs()["models"] == ["rig", "fiala"]


def test_ablation_ladder_reaches_the_full_model():
    steps = ["rig", "horizontal_forces", "touch_only", "rolling_wheels", "drive_torque"]
    data = GOOD | {"ablation": {"steps": [*steps, "drawbar_pull"], "drawbar_pull_n": 1e4}}
    cfg = parse_campaign(data)
    by = {s.name: s for s in cfg.steps()}
    assert by["touch_only"].mode is Mode.FIALA and by["touch_only"].drive == DriveOptions()
    ideal = by["touch_only"].vehicle(cfg.vehicles[0])
    assert ideal == ideal_wheels(cfg.vehicles[0]) and ideal.front.rolling_resistance == 0.0
    assert ideal.front.wheel_inertia_kg_m2 == IDEAL_WHEEL_INERTIA_KG_M2
    assert by["drive_torque"].drive.driven_axles is DrivenAxles.BOTH
    assert by["drive_torque"].drive.drawbar_pull_n == 0.0
    assert by["drawbar_pull"].drive.drawbar_pull_n == 1e4
    with pytest.raises(CampaignConfigError, match="drawbar_pull_n"):
        parse_campaign(GOOD | {"ablation": {"steps": ["rig", "drawbar_pull"]}})
    with pytest.raises(CampaignConfigError, match="ablation.driven_axles"):
        parse_campaign(GOOD | {"ablation": {"steps": ["rig"], "driven_axles": "cg"}})


def test_ablation_steps_expand_per_step_and_validate():
    data = GOOD | {"ablation": {"steps": ["rig", "wheel_radius"]}}
    cfg = parse_campaign(data)
    per_step = cfg.step_cases()
    assert list(per_step) == ["rig", "wheel_radius"]
    assert len(cfg.cases()) == 2 * len(parse_campaign(GOOD).cases())
    assert {c.mode for c in per_step["rig"]} == {Mode.RIG}
    assert {c.mode for c in per_step["wheel_radius"]} == {Mode.DRIVE}
    assert all(c.drive.wheel_radius for c in per_step["wheel_radius"])
    keys = [c.key for c in cfg.cases()]
    assert len(set(keys)) == len(keys)
    for bad in (["wheel_radius", "rig"], ["rig", "rig"], ["rig", "bogus"], []):
        with pytest.raises(CampaignConfigError, match="ablation.steps"):
            parse_campaign(GOOD | {"ablation": {"steps": bad}})
    with pytest.raises(CampaignConfigError, match="both given"):
        parse_campaign(data | {"mode": "drive"})


def test_random_amplitudes_key_reaches_the_road():
    cfg = parse_campaign(GOOD | {"random": GOOD["random"] | {"amplitudes": "random_phase"}})
    case = [c for c in cfg.cases() if c.kind is CaseKind.RANDOM][0]
    assert case.road().amplitudes.value == "random_phase"


def test_iso_class_in_either_case():
    # "h" was refused while RandomRoad.from_iso("h") takes it; both cases give class H.
    from porpoise.roads import IsoClass

    base = {"name": "i", "vehicles": ["base"], "speeds_m_s": [4.0]}
    for given in ("H", "h"):
        cfg = parse_campaign(base | {"random": {"iso_class": given, "duration_s": 30.0}})
        assert cfg.random.spectrum.gd_n0_m3 == IsoClass.H.gd_n0_m3
    with pytest.raises(CampaignConfigError, match=r"random.iso_class = 3"):
        parse_campaign(base | {"random": {"iso_class": 3}})


def test_output_rate_need_of_the_bands_is_the_random_roads():
    # A harmonic campaign at 20 Hz output was refused over postproc.band_hi_hz, a random-road
    # setting it does not use; its inputs (1-2 Hz) are far below the 10 Hz Nyquist frequency.
    harmonic = {k: v for k, v in GOOD.items() if k != "random"} | {"output_rate_hz": 20.0}
    assert parse_campaign(harmonic, "h.toml").output_rate_hz == 20.0
    with pytest.raises(CampaignConfigError, match="top third-octave band"):
        parse_campaign(dict(GOOD) | {"output_rate_hz": 20.0}, "r.toml")


def test_vehicle_path_is_relative_to_the_campaign_file_only(tmp_path, monkeypatch):
    # A vehicle file missing beside the campaign was looked up in the working directory
    # without a word, so one campaign file gave other vehicles run from elsewhere.
    import shutil

    from conftest import ROOT

    (tmp_path / "elsewhere").mkdir()
    shutil.copy(ROOT / "campaigns" / "vehicles" / "base_axles.toml", tmp_path / "v.toml")
    campaign = tmp_path / "elsewhere" / "c.toml"
    campaign.write_text(
        'vehicles = ["v.toml"]\nspeeds_m_s = [4.0]\n[harmonic]\nfrequencies_hz = [1.0]\n'
    )
    monkeypatch.chdir(tmp_path)  # v.toml is here, not beside the campaign
    with pytest.raises(CampaignConfigError) as err:
        load_campaign(campaign)
    text = str(err.value)
    assert "vehicles: 'v.toml' is not a file at" in text and "elsewhere" in text
    assert "allowed: a path relative to the campaign file's folder" in text
    (tmp_path / "elsewhere" / "v.toml").write_text((tmp_path / "v.toml").read_text())
    assert load_campaign(campaign).vehicles[0].name == "base_axles"
