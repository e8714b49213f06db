"""Linear predictions on a random road: PSD formulas, Parseval over the bands, maps, peaks."""

import numpy as np
import pytest
from scipy.integrate import quad

from porpoise.models import load_vehicle
from porpoise.models.linear import modes, transmittance
from porpoise.postproc import (
    ThirdOctaveBands,
    amplitude_map,
    peak_table,
    pitch_acceleration_psd,
    pitch_psd,
    pitch_psd_map,
    predict_band_rms,
)
from porpoise.roads import RoadSpectrum

ROAD = RoadSpectrum.paper()


def test_pitch_psd_formula():
    # eq. (6) with the temporal road PSD G_f(f) = G_n(f/V)/V at V, n0 = 0.1 cycles/m.
    v = load_vehicle("base")
    f, speed = 1.3, 6.0
    g_road = ROAD.gd_n0_m3 * (f / speed / 0.1) ** -2.0 / speed
    expected = abs(transmittance(v, f, speed)) ** 2 * g_road
    assert pitch_psd(v, ROAD, f, speed) == pytest.approx(expected, rel=1e-14)
    assert pitch_acceleration_psd(v, ROAD, f, speed) == pytest.approx(
        (2 * np.pi * f) ** 4 * expected, rel=1e-14
    )
    # Low-frequency limit: |T| -> 2 pi f/V (the chord's slope) and G_f ~ 1/f^2, so the
    # pitch PSD tends to (2 pi n0)^2 G_n(n0) / V, a constant.
    assert pitch_psd(v, ROAD, 1e-4, speed) == pytest.approx(
        (2 * np.pi * 0.1) ** 2 * ROAD.gd_n0_m3 / speed, rel=1e-4
    )


@pytest.mark.parametrize(("name", "speed_m_s"), [("base", 1.0), ("base", 10.65), ("v2", 4.0)])
def test_parseval_bands_equal_integral_over_their_span(name, speed_m_s):
    # The 17 bands tile 10^-0.35 ... 10^1.35 Hz (0.447 ... 22.4 Hz, the exact edges of the
    # "0.5" and "20" bands), so their mean squares add up to the PSD's integral over that
    # span. quad with breakpoints at the wheelbase zeros and the modes reaches ~1e-10.
    v = load_vehicle(name)
    bands = ThirdOctaveBands.standard()
    lo, hi = bands.lower_hz[0], bands.upper_hz[-1]
    pred = predict_band_rms(v, ROAD, [speed_m_s])
    breaks = [f for f in np.arange(1, 100) * speed_m_s / v.wheelbase_m if lo < f < hi]
    breaks += list(modes(v).freq_hz)
    for psd_fn, rms in [
        (pitch_psd, pred.pitch_rms_rad),
        (pitch_acceleration_psd, pred.pitch_acceleration_rms_rad_s2),
    ]:
        total, err = quad(
            lambda f, fn=psd_fn: fn(v, ROAD, f, speed_m_s),
            lo,
            hi,
            points=sorted(breaks),
            limit=2000,
            epsabs=0.0,
            epsrel=1e-11,
        )
        assert err < 1e-9 * total
        assert np.sum(rms[0] ** 2) == pytest.approx(total, rel=1e-8)


def test_band_prediction_shapes_and_speed_grid():
    v = load_vehicle("base")
    pred = predict_band_rms(v, ROAD, [2.0, 5.0, 10.0])
    assert pred.pitch_rms_rad.shape == (3, 17) == pred.pitch_acceleration_rms_rad_s2.shape
    single = predict_band_rms(v, ROAD, 5.0)
    np.testing.assert_allclose(single.pitch_rms_rad[0], pred.pitch_rms_rad[1], rtol=1e-10)
    # The pitch angle band RMS is largest in the band holding the resonance ("1.6": 1.41-1.78
    # Hz, or "2": 1.78-2.24 Hz; the resonance at 1.788 Hz sits on their common edge).
    assert pred.bands.labels[int(np.argmax(pred.pitch_rms_rad[1]))] in ("1.6", "2")
    with pytest.raises(ValueError, match="speed_m_s = -1.0 is out of range"):
        predict_band_rms(v, ROAD, [-1.0, 2.0])


def test_maps_are_data():
    v = load_vehicle("v4")
    f = np.linspace(0.2, 10.0, 50)
    speed = np.linspace(1.0, 15.0, 8)
    amp = amplitude_map(v, f, speed)
    assert amp.values.shape == (50, 8) and amp.units == "rad/m"
    np.testing.assert_allclose(amp.values[:, 3], np.abs(transmittance(v, f, speed[3])))
    psd = pitch_psd_map(v, ROAD, f, speed)
    np.testing.assert_allclose(
        psd.values, amp.values**2 * ROAD.temporal_psd_m2_hz(f[:, None], speed)
    )
    rows = amp.long_form()
    assert rows.shape == (400, 3)
    np.testing.assert_array_equal(rows[:50, 0], f)
    assert np.all(rows[:50, 1] == speed[0]) and np.all(rows[:50, 2] == amp.values[:, 0])
    f_pk, g_pk = amp.grid_peak_per_speed()
    assert np.all(g_pk == amp.values.max(axis=0)) and f_pk.shape == (8,)
    with pytest.raises(ValueError, match="strictly increasing"):
        amplitude_map(v, f[::-1], speed)


def test_peak_table_base():
    v = load_vehicle("base")
    table = peak_table(v, np.arange(1.0, 16.0))
    assert table.pitch_hz == pytest.approx(1.7945, abs=1e-4)
    assert table.bounce_hz == pytest.approx(2.2456, abs=1e-4)
    assert table.coupling_s == pytest.approx(-0.86, abs=0.005)
    # The resonance: maximum of |T| over frequency and speed, 1.77-1.79 Hz. Its speed is one of
    # V = 2 f (a+b)/(2n+1), where the wheelbase is an odd number of half wavelengths and the
    # two wheels pitch the body in phase; these peaks differ by < 1e-5 relative.
    assert 1.77 < table.resonance_hz < 1.79
    half_waves = 2 * table.resonance_hz * v.wheelbase_m / table.resonance_speed_m_s
    assert half_waves == pytest.approx(round(half_waves), abs=0.02) and round(half_waves) % 2
    # Each per-speed peak is the maximum of |T| on a fine grid (to within the grid's error).
    f = np.linspace(0.2, 10.0, 20001)
    for s, fp, gp in zip(table.speed_m_s, table.peak_freq_hz, table.peak_gain_rad_m, strict=True):
        grid = np.abs(transmittance(v, f, s))
        assert grid.max() <= gp * (1 + 1e-12)
        assert abs(transmittance(v, fp, s)) == pytest.approx(gp, rel=1e-12)


def test_peak_table_finds_a_resonance_above_10_hz():
    # Tyres 1000 times stiffer: the pitch mode at 56.7 Hz. The search ended at 10 Hz and
    # reported its edge as the "pitch resonance"; it now reaches twice the higher mode. The
    # damped peak sits within the damping's shift of the undamped mode: zeta ~ 2e-3 on such
    # tyres, a shift of order zeta^2 (measured -3.4e-6; 1e-4 allows the grid's refinement).
    base = load_vehicle("base")
    stiff = base.with_axles(tyre_stiffness_n_m=1.1e9)
    table = peak_table(stiff, np.arange(1.0, 6.0))
    assert table.pitch_hz == pytest.approx(56.747, rel=1e-4)
    assert table.resonance_hz == pytest.approx(table.pitch_hz, rel=1e-4)
    assert peak_table(base, np.arange(1.0, 6.0)).resonance_hz < 2.0  # unchanged below 10 Hz
