"""The linear model's tyre forces and predicted lift-off onset."""

import numpy as np
import pytest

from porpoise.models import critical_amplitude_m as linear_onset_amplitude_m
from porpoise.models import dynamic_force_ratio as linear_force_ratio
from porpoise.models import load_vehicle
from porpoise.models.linear import bounce_transmittance, transmittance, tyre_force_transmittance


@pytest.mark.parametrize("name", ["base", "v1", "v4"])
def test_tyre_forces_balance_body_inertia(name):
    # Newton on the body: F1 + F2 = m z'' = -m w^2 Z and a F1 - b F2 = J phi'' = -J w^2 PHI,
    # an identity of the linear model, so only round-off (1e-9 relative) is allowed.
    v = load_vehicle(name)
    f = np.linspace(0.2, 8.0, 40)[:, None]
    speed = np.array([2.0, 7.0, 15.0])[None, :]
    w2 = (2 * np.pi * f) ** 2
    f1, f2 = tyre_force_transmittance(v, f, speed)
    z = bounce_transmittance(v, f, speed)
    phi = transmittance(v, f, speed)
    np.testing.assert_allclose(f1 + f2, -v.m * w2 * z, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(v.a * f1 - v.b * f2, -v.J * w2 * phi, rtol=1e-9, atol=1e-6)


def test_onset_at_resonance_and_not_below():
    # At 12 m/s and the pitch resonance the linear model asks for tension at 15 mm (notes:
    # the front tyre lifts off about 40 % of the time); at 1.5 Hz it does not.
    v = load_vehicle("base")
    assert linear_force_ratio(v, 1.79, 12.0, 0.015)[0] > 1.0
    assert np.all(linear_force_ratio(v, 1.5, 12.0, 0.015) < 1.0)
    a = linear_onset_amplitude_m(v, 1.79, 12.0)
    assert np.max(linear_force_ratio(v, 1.79, 12.0, a)) == pytest.approx(1.0, rel=1e-12)


def test_static_input_gives_no_dynamic_force():
    # A road rising slowly moves the vehicle with it: dynamic forces -> 0 as f -> 0.
    v = load_vehicle("base")
    r = linear_force_ratio(v, 1e-4, 5.0, 0.015)
    assert np.all(r < 1e-6)
