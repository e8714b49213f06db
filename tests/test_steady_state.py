"""Steady-state sine fit: transient rejection, refusal of short or unconverged records."""

import dataclasses
import math

import numpy as np
import pytest

from porpoise.models import load_vehicle
from porpoise.models.linear import slowest_time_constant_s
from porpoise.postproc import SteadyStateError, fit_steady_sine, settling_time_s

F_HZ = 1.3
TAU_S = 1.5


def record(duration_s, transient=1.0, noise=0.0, rate_hz=200.0, seed=0, transient_hz=1.7):
    t = np.arange(round(duration_s * rate_hz)) / rate_hz
    w = 2 * math.pi * F_HZ
    # Steady part plus a free transient at another frequency decaying with TAU_S, as a ride
    # started from rest has; plus optional white noise.
    y = 0.2 + 2.0 * np.sin(w * t + 0.7)
    y += transient * 2.0 * np.exp(-t / TAU_S) * np.sin(2 * math.pi * transient_hz * t)
    y += noise * np.random.default_rng(seed).standard_normal(t.size)
    return t, y


def test_fit_rejects_decaying_transient():
    t, y = record(30.0)
    settle = 9.2 * TAU_S  # transient down to exp(-9.2) = 1e-4 of its start
    fit = fit_steady_sine(t, y, F_HZ, settle)
    # What is left of the transient (2e-4 of the amplitude at the window start, decaying
    # further and at another frequency) bounds the error.
    assert fit.amplitude == pytest.approx(2.0, rel=2e-4)
    assert fit.phase_rad == pytest.approx(0.7, abs=2e-4)
    assert fit.mean == pytest.approx(0.2, abs=2e-4)
    assert fit.start_s >= settle and fit.end_s == pytest.approx(30.0)
    assert fit.n_periods == math.floor((30.0 - settle) * F_HZ)
    assert fit.residual_rms < 1e-3 and fit.convergence < 1e-3


def test_fit_with_noise_is_unbiased():
    t, y = record(40.0, transient=0.0, noise=0.1)
    fit = fit_steady_sine(t, y, F_HZ, 5.0)
    n = t[t >= fit.start_s].size
    # Least-squares amplitude error ~ noise * sqrt(2 / n); 5 sigma.
    assert fit.amplitude == pytest.approx(2.0, abs=5 * 0.1 * math.sqrt(2 / n))
    assert fit.residual_rms == pytest.approx(0.1, rel=0.05)


def test_fit_refuses_record_without_steady_part():
    t, y = record(10.0)
    with pytest.raises(SteadyStateError, match="too short"):
        fit_steady_sine(t, y, F_HZ, settle_s=8.0)  # 2 s = 2.6 periods < 4


def test_fit_refuses_unconverged_transient():
    # A transient at the input frequency (the build-up at resonance) is what a fit cannot
    # separate from the steady sine; only the convergence check sees it.
    t, y = record(8.0, transient_hz=F_HZ)
    with pytest.raises(SteadyStateError, match="not reached"):
        fit_steady_sine(t, y, F_HZ, settle_s=0.0)
    fit = fit_steady_sine(t, y, F_HZ, settle_s=0.0, convergence_rtol=math.inf)
    assert fit.convergence > 2e-3


def test_fit_validates_arguments():
    t, y = record(20.0)
    with pytest.raises(ValueError, match="freq_hz"):
        fit_steady_sine(t, y, 150.0, 1.0)
    with pytest.raises(ValueError, match="min_periods"):
        fit_steady_sine(t, y, F_HZ, 1.0, min_periods=2)


def test_slowest_time_constant_closed_form_for_symmetric_vehicle():
    # a = b, equal tyres: bounce and pitch decouple, decay rates c/m and c a^2/J (2 tyres).
    v = load_vehicle("base")
    sym = dataclasses.replace(v, rear=dataclasses.replace(v.rear, distance_m=v.a))
    expected = max(2 * sym.m / (2 * sym.c1), 2 * sym.J / (2 * sym.c1 * sym.a**2))
    assert slowest_time_constant_s(sym) == pytest.approx(expected, rel=1e-12)
    assert settling_time_s(sym, 0.1) == pytest.approx(30.0)  # 3 periods dominate
    assert settling_time_s(sym, 2.0) == pytest.approx(9.2 * expected)
