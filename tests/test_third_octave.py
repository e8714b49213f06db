"""Third-octave bands: IEC 61260-1 geometry, Parseval, exact integration of PSDs."""

import numpy as np
import pytest

from porpoise.postproc import (
    ThirdOctaveBands,
    band_rms_from_function,
    band_rms_from_psd,
    band_rms_from_signal,
)

LABELS = (
    "0.5 0.63 0.8 1 1.25 1.6 2 2.5 3.15 4 5 6.3 8 10 12.5 16 20".split()
)  # IEC 61260-1 Annex E nominal mid-band frequencies


def test_standard_bands_geometry_and_labels():
    b = ThirdOctaveBands.standard()
    assert b == ThirdOctaveBands(-3, 17) and len(b) == 17
    assert b.labels == tuple(LABELS)
    np.testing.assert_allclose(b.centre_hz, 10.0 ** (np.arange(-3, 14) / 10.0), rtol=1e-15)
    np.testing.assert_allclose(b.lower_hz * 10 ** (1 / 20), b.centre_hz, rtol=1e-14)
    np.testing.assert_allclose(b.upper_hz, b.centre_hz * 10 ** (1 / 20), rtol=1e-14)
    # Consecutive bands tile the axis: each upper edge is the next lower edge.
    np.testing.assert_allclose(b.upper_hz[:-1], b.lower_hz[1:], rtol=1e-14)
    np.testing.assert_allclose(b.edges_hz, np.append(b.lower_hz, b.upper_hz[-1]), rtol=1e-15)
    # Nominal values are within IEC's rounding of the exact centres (< 2 %).
    assert np.all(np.abs(b.nominal_hz / b.centre_hz - 1.0) < 0.02)
    assert ThirdOctaveBands.standard(1.0, 1.0).labels == ("1",)
    assert ThirdOctaveBands.standard(0.55, 9.0).labels[0] == "0.63"
    assert ThirdOctaveBands.standard(100.0, 1000.0).labels[-3:] == ("630", "800", "1000")


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((0.0, 20.0), "f_lo_hz = 0.0 is out of range"),
        ((5.0, 2.0), "f_hi_hz = 2.0 is out of range"),
        ((0.51, 0.6), "no third-octave band"),
    ],
)
def test_standard_bad_range(args, match):
    with pytest.raises(ValueError, match=match):
        ThirdOctaveBands.standard(*args)


def test_bands_validate():
    with pytest.raises(ValueError, match="n_bands = 0 is out of range"):
        ThirdOctaveBands(0, 0)
    with pytest.raises(TypeError, match="first_index = 1.5 is not an integer"):
        ThirdOctaveBands(1.5, 3)


def test_piecewise_linear_psd_integrated_exactly_in_partial_cells():
    # A PSD linear in f on a coarse grid that does not line up with any band edge: the
    # piecewise-linear rule is exact, so each band equals the closed form to round-off.
    b = ThirdOctaveBands.standard()
    f = np.linspace(0.3, 25.0, 7)
    psd = 3.0 + 2.0 * f
    ms = band_rms_from_psd(b, f, psd) ** 2
    lo, hi = b.lower_hz, b.upper_hz
    np.testing.assert_allclose(ms, 3.0 * (hi - lo) + (hi**2 - lo**2), rtol=1e-12)
    # Several PSDs at once along leading axes.
    both = band_rms_from_psd(b, f, np.stack([psd, 4.0 * psd]))
    np.testing.assert_allclose(both[1], 2.0 * both[0], rtol=1e-14)


def test_analytic_psd_vs_grid_integration():
    # G = f^-2: band integral 1/lo - 1/hi. On a 1 mHz grid the trapezoid error is
    # h^2 G''/(12 G) = h^2/(2 f^2) <= 2.5e-6 relative for f >= 0.45 Hz; allow 1e-5.
    b = ThirdOctaveBands.standard()
    exact = 1.0 / b.lower_hz - 1.0 / b.upper_hz
    f = np.arange(0.4, 23.0, 1e-3)
    np.testing.assert_allclose(band_rms_from_psd(b, f, f**-2.0) ** 2, exact, rtol=1e-5)
    # Gauss-Legendre (32 x 8 nodes) on a function this smooth is exact to round-off.
    np.testing.assert_allclose(
        band_rms_from_function(b, lambda fr: fr**-2.0) ** 2, exact, rtol=1e-12
    )


def test_psd_grid_must_cover_bands():
    b = ThirdOctaveBands.standard()
    f = np.linspace(0.5, 25.0, 100)  # starts above the 0.447 Hz lower edge
    with pytest.raises(ValueError, match="the bands need"):
        band_rms_from_psd(b, f, np.ones_like(f))
    with pytest.raises(ValueError, match=">= 0"):
        band_rms_from_psd(b, np.linspace(0.1, 30, 100), -np.ones(100))


@pytest.mark.parametrize("n", [6401, 6400])  # odd and even length (even: a Nyquist bin)
def test_parseval_periodogram_equals_band_limited_variance(n):
    # White noise: the band mean squares sum to the variance of the same record band-limited
    # by zeroing its Fourier coefficients outside 0.447 ... 22.4 Hz, exactly (round-off).
    b = ThirdOctaveBands.standard()
    fs = 64.0
    x = np.random.default_rng(7).standard_normal((2, n))
    ms = band_rms_from_signal(b, x, fs) ** 2
    spec = np.fft.rfft(x, axis=-1)
    freq = np.fft.rfftfreq(n, 1.0 / fs)
    spec[:, (freq < b.lower_hz[0]) | (freq >= b.upper_hz[-1])] = 0.0
    limited = np.fft.irfft(spec, n, axis=-1)
    np.testing.assert_allclose(ms.sum(axis=-1), limited.var(axis=-1), rtol=1e-12)
    # A record band-limited beforehand has all its variance in the bands.
    np.testing.assert_allclose(
        (band_rms_from_signal(b, limited, fs) ** 2).sum(axis=-1), limited.var(axis=-1), rtol=1e-12
    )


@pytest.mark.parametrize("k", [-3, 0, 1, 7, 13])
def test_sine_at_band_centre_lands_in_its_band(k):
    b = ThirdOctaveBands.standard()
    fc = 10.0 ** (k / 10.0)
    # A whole number of periods in a ~120 s record sampled at ~64 Hz: the sine is exactly one
    # periodogram bin, and every band (the 0.5 Hz band is 0.115 Hz wide) holds some bins.
    cycles, amp = int(120.0 * fc) + 1, 0.02
    n_total = int(round(64.0 * cycles / fc))
    fs = n_total * fc / cycles
    x = amp * np.sin(2.0 * np.pi * cycles * np.arange(n_total) / n_total + 0.3)
    rms = band_rms_from_signal(b, x, fs)
    j = k - b.first_index
    assert rms[j] == pytest.approx(amp / np.sqrt(2.0), rel=1e-12)
    assert np.all(np.delete(rms, j) < 1e-12 * amp)
    # Welch (Hann, 60 s segments): the band is >= 3.4 bins either side of the tone and Hann's
    # leakage beyond 3 bins is < 1e-3 of the power; the in-band RMS is a window-weighted
    # mean square, not exact, within 1 %.
    rms_w = band_rms_from_signal(b, x, fs, nperseg=n_total // 2)
    assert rms_w[j] == pytest.approx(amp / np.sqrt(2.0), rel=1e-2)
    assert np.sum(np.delete(rms_w, j) ** 2) < 1e-3 * rms_w[j] ** 2


def test_signal_errors():
    b = ThirdOctaveBands.standard()
    with pytest.raises(ValueError, match="fs_hz = 40.0 is out of range"):
        band_rms_from_signal(b, np.zeros(1000), 40.0)
    with pytest.raises(ValueError, match="holds no frequency bin"):
        band_rms_from_signal(b, np.zeros(200), 50.0)  # 4 s record, 0.25 Hz bins
