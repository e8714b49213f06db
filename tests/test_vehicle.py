"""Vehicle files: bundled sets load, bad files are refused with a message naming the problem."""

import pytest

from porpoise.models import VehicleFileError, bundled_vehicle_names, load_vehicle
from porpoise.models.linear import coupling_coefficient

BASE_TOML = """
name = "t"
description = "test"
[body]
mass_kg = 11053.0
pitch_inertia_kg_m2 = 38412.0
[front]
distance_m = 1.475
tyre_stiffness_n_m = 1.1e6
tyre_damping_n_s_m = 11400.0
[rear]
distance_m = 1.505
tyre_stiffness_n_m = 1.1e6
tyre_damping_n_s_m = 11400.0
"""


def write(tmp_path, text):
    p = tmp_path / "truck.toml"
    p.write_text(text)
    return p


def test_bundled_vehicles_present():
    assert bundled_vehicle_names() == ["base", "v1", "v2", "v3", "v4", "v5"]


def test_base_vehicle_matches_tab1():
    v = load_vehicle("base")
    assert (v.m, v.J, v.a, v.b) == (11053.0, 38412.0, 1.475, 1.505)
    assert (v.k1, v.k2, v.c1, v.c2) == (1.1e6, 1.1e6, 11400.0, 11400.0)


@pytest.mark.parametrize(("name", "s_expected"), [("base", -0.86), ("v1", 38.72), ("v2", -42.06)])
def test_coupling_coefficient_tab2(name, s_expected):
    # Tab. 2 prints s to two decimals, so the tolerance is half a unit in the last place.
    assert coupling_coefficient(load_vehicle(name)) == pytest.approx(s_expected, abs=0.005)


def test_tab3_versions():
    assert load_vehicle("v3").m == 25781.0
    assert load_vehicle("v4").J == 64671.0
    assert load_vehicle("v5").c1 == load_vehicle("v5").c2 == 14820.0


def test_load_by_path_and_defaults(tmp_path):
    v = load_vehicle(str(write(tmp_path, BASE_TOML)))
    assert v.cg_height_m == 1.2
    assert v.front.wheel_radius_m == 0.8 and v.rear.unsprung_mass_kg == 0.0
    assert v == load_vehicle("base").__class__.from_dict(v.to_dict())


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ("mass_kg = 11053.0\n", "", ["truck.toml", "body.mass_kg", "missing"]),
        ("mass_kg = 11053.0", "mass_kg = 11053.0\nmass_lb = 3.0", ["unknown", "body.mass_lb"]),
        ("mass_kg = 11053.0", 'mass_kg = "heavy"', ["body.mass_kg", "'heavy'", "not a number"]),
        ("mass_kg = 11053.0", "mass_kg = -5.0", ["body.mass_kg", "-5.0", "> 0"]),
        ("pitch_inertia_kg_m2 = 38412.0", "pitch_inertia_kg_m2 = 0.0", ["pitch_inertia", "> 0"]),
        ("tyre_stiffness_n_m = 1.1e6", "tyre_stiffness_n_m = 0", ["front", "tyre_stiffness_n_m"]),
        ("tyre_damping_n_s_m = 11400.0", "tyre_damping_n_s_m = -1.0", ["tyre_damping", ">= 0"]),
        ("distance_m = 1.475", "distance_m = 0.0", None),  # a = 0 alone is allowed
    ],
)
def test_bad_files_are_refused(tmp_path, old, new, words):
    text = BASE_TOML.replace(old, new, 1)
    if words is None:
        assert load_vehicle(str(write(tmp_path, text))).a == 0.0
        return
    with pytest.raises(VehicleFileError) as err:
        load_vehicle(str(write(tmp_path, text)))
    for w in words:
        assert w in str(err.value)


def test_zero_wheelbase_refused(tmp_path):
    text = BASE_TOML.replace("distance_m = 1.475", "distance_m = 0.0").replace(
        "distance_m = 1.505", "distance_m = 0.0"
    )
    with pytest.raises(VehicleFileError, match="a \\+ b > 0"):
        load_vehicle(str(write(tmp_path, text)))


def test_unknown_vehicle_name_lists_bundled():
    with pytest.raises(VehicleFileError, match="base, v1, v2"):
        load_vehicle("v9")


def test_with_axles_changes_both_and_validates():
    base = load_vehicle("base")
    stiff = base.with_axles(tyre_stiffness_n_m=2.2e6)
    assert (stiff.k1, stiff.k2, stiff.c1, stiff.m) == (2.2e6, 2.2e6, base.c1, base.m)
    assert base.k1 == 1.1e6  # a new vehicle, the old one unchanged
    with pytest.raises(VehicleFileError, match="tyre_stiffness_n_m = -1.0 is out of range"):
        base.with_axles(tyre_stiffness_n_m=-1.0)
