"""Random-road campaigns: one profile at every speed (common random numbers), measured roads.

Parsing and road construction only, plus one short ride on a measured road (half a second).
"""

from __future__ import annotations

import numpy as np
import pytest

from porpoise.postproc.analysis import (
    LiftOffRecord,
    ThirdOctaveBands,
    compare_random,
)
from porpoise.roads import MeasuredRoad, RandomRoad, RoadSpectrum, write_profile_csv
from porpoise.sim import CampaignConfigError, CaseKind, load_campaign
from porpoise.sim.campaign import parse_campaign
from porpoise.sim.campaign_run import simulate_case

BASE = {
    "vehicles": ["base"],
    "speeds_m_s": [1.0, 6.0, 12.0],
    "output_rate_hz": 100.0,
}


def _random_cases(config):
    return [c for c in config.cases() if c.kind is CaseKind.RANDOM]


def test_same_profile_drives_one_profile_at_every_speed():
    config = parse_campaign(BASE | {"random": {"seeds": [3], "same_profile": True}})
    roads = [c.road() for c in _random_cases(config)]
    # Bit for bit the same samples (same seed, length, spacing and band: one realisation).
    s0, h0 = roads[0].samples()
    for r in roads[1:]:
        s, h = r.samples()
        assert np.array_equal(s, s0) and np.array_equal(h, h0)
    # The band stated in RandomSpec's docstring: V_max / (0.4 output rate) .. V_max / 0.3 Hz,
    # fixed in space; the length holds the fastest ride.
    r = roads[0]
    assert r.min_wavelength_m == pytest.approx(12.0 / 40.0)
    assert r.max_wavelength_m == pytest.approx(12.0 / 0.3)
    assert r.length_m >= 2.98 + 12.0 * 150.0
    # Without same_profile every speed has its own band (and so its own profile).
    own = [c.road() for c in _random_cases(parse_campaign(BASE | {"random": {"seeds": [3]}}))]
    assert own[0].max_wavelength_m == pytest.approx(1.0 / 0.3)
    assert own[2].min_wavelength_m == pytest.approx(12.0 / 40.0)


def test_new_keys_leave_existing_case_keys_alone():
    # The keys of a campaign that uses neither option hold none of their fields, so its
    # stored rides stay valid.
    for case in _random_cases(load_campaign("paper")):
        attrs = case.to_attrs()
        assert "profile_length_m" not in attrs and "profile_sha256" not in attrs
    same = _random_cases(parse_campaign(BASE | {"random": {"same_profile": True}}))
    assert all("profile_length_m" in c.to_attrs() for c in same)


def test_same_profile_is_validated():
    with pytest.raises(CampaignConfigError, match=r"random.same_profile = 'yes'.*true or false"):
        parse_campaign(BASE | {"random": {"same_profile": "yes"}})


@pytest.fixture
def road_csv(tmp_path):
    """A smooth measured road (ISO class A) of 400 m, written as the CSV format documents."""
    road = RandomRoad.from_iso("A", 5, length_m=400.0, min_wavelength_m=0.1, max_wavelength_m=20)
    s, h = road.samples()
    path = tmp_path / "roads" / "road.csv"
    path.parent.mkdir()
    write_profile_csv(path, s, h)
    return path


def test_measured_profile_resolves_relative_to_the_campaign_file(tmp_path, road_csv):
    campaign = tmp_path / "measured.toml"
    campaign.write_text(
        'vehicles = ["base"]\nspeeds_m_s = [2.0, 4.0]\n[random]\nprofile = "roads/road.csv"\n'
        "duration_s = 60.0\niso_class = 'A'\n"
    )
    config = load_campaign(campaign)
    cases = _random_cases(config)
    assert len(cases) == 2 and all(c.seed == 0 for c in cases)
    road = cases[0].road()
    assert isinstance(road, MeasuredRoad)
    assert road.sha256 == cases[1].to_attrs()["profile_sha256"]
    assert "road.csv" in cases[0].label
    # The spectrum keys are the ensemble value's reference.
    assert cases[0].spectrum == RoadSpectrum.iso("A")


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        ({"profile": "missing.csv"}, r"random.profile = 'missing.csv' is not allowed"),
        ({"profile": 3}, r"random.profile = 3 is not allowed; allowed: a path"),
        ({"profile": "roads/road.csv", "seeds": [1, 2]}, r"random.seeds = \[1, 2\] is given"),
        ({"profile": "roads/road.csv", "same_profile": True}, r"random.same_profile = True"),
        ({"profile": "roads/road.csv", "duration_s": 150.0}, r"is 400 m long; allowed: a road"),
    ],
)
def test_measured_profile_is_validated(tmp_path, road_csv, extra, message):
    src = str(tmp_path / "c.toml")
    with pytest.raises(CampaignConfigError, match=message) as info:
        parse_campaign(
            BASE | {"speeds_m_s": [2.0, 4.0], "random": {"duration_s": 60.0} | extra}, src
        )
    assert str(info.value).startswith(src)


def test_same_road_ratio_on_a_measured_road(tmp_path, road_csv):
    # A measured road is not band-limited: the same-road response is built on the ride's
    # step grid (oversample = steps per output sample) and picked as the ride picks. On a
    # class A road the tyres stay on; the ratio is 1 to the ride's numerics (control hold:
    # < 7e-4 up to 20 Hz), and the short record's own chance does not enter.
    campaign = tmp_path / "m.toml"
    campaign.write_text(
        'vehicles = ["base"]\nspeeds_m_s = [2.0]\n[random]\nprofile = "roads/road.csv"\n'
        "duration_s = 60.0\n"
    )
    config = load_campaign(campaign)
    case = _random_cases(config)[0]
    ride = simulate_case(case)
    s, lo = ride["series"], ride["attrs"]["liftoff"]
    assert max(lo["share_off_ground"]) == 0.0
    c = compare_random(
        case.key,
        case.vehicle,
        case.road(),
        case.speed_m_s,
        s["t_s"],
        s["pitch_rad"],
        s["pitch_acc_rad_s2"],
        ThirdOctaveBands.standard(1.0, 20.0),
        0.9,
        10.0,
        LiftOffRecord(
            *(
                np.asarray(lo[k])
                for k in (
                    "share_off_ground",
                    "longest_flight_s",
                    "min_tyre_force_n",
                    "max_tyre_force_n",
                )
            )
        ),
        spectrum=case.spectrum,
        start_distance_m=case.start_distance_m,
        oversample=round(1.0 / (case.timestep_s * case.output_rate_hz)),
    )
    # No seed on a measured road: tables name it by its file ("seed 0" before).
    assert c.seed == 0 and c.road_label == "profile road.csv"
    assert np.all(np.abs(c.pitch_ratio_same_road - 1.0) < 2e-3), c.pitch_ratio_same_road
