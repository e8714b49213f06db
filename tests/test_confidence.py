"""Band RMS confidence intervals: their coverage on Gaussian records, checked by Monte Carlo."""

import numpy as np
import pytest

from porpoise.postproc import band_rms_confidence, record_length_for_rms_error_s


def test_coverage_of_chi_square_interval():
    # White Gaussian noise of variance 1 at fs; band [f1, f2] holds the mean square
    # 2 (f2 - f1) / fs. Periodogram band sums over 1500 independent records: the 90 %
    # interval must cover the truth in 90 % of them. With 1500 trials the binomial standard
    # error of the coverage is sqrt(0.9 * 0.1 / 1500) = 0.8 %, so +-2.5 % is a 3-sigma bound.
    rng = np.random.default_rng(42)
    fs, n, trials = 50.0, 2000, 1500
    f1, f2 = 2.0, 2.5
    x = rng.standard_normal((trials, n))
    spec = np.fft.rfft(x, axis=1)
    freq = np.fft.rfftfreq(n, 1.0 / fs)
    sel = (freq >= f1) & (freq < f2)
    ms = 2.0 * np.sum(np.abs(spec[:, sel]) ** 2, axis=1) / n**2
    true_rms = np.sqrt(2.0 * (f2 - f1) / fs)
    ci = band_rms_confidence(np.sqrt(ms), np.full(trials, f2 - f1), n / fs, confidence=0.90)
    coverage = np.mean(ci.contains(true_rms))
    assert coverage == pytest.approx(0.90, abs=0.025)


def test_interval_narrows_with_record_length_and_bandwidth():
    a = band_rms_confidence([1.0], [0.1], 150.0)
    b = band_rms_confidence([1.0], [0.1], 600.0)
    c = band_rms_confidence([1.0], [1.0], 150.0)
    assert b.upper[0] - b.lower[0] < a.upper[0] - a.lower[0]
    assert c.upper[0] - c.lower[0] < a.upper[0] - a.lower[0]
    assert a.lower[0] < 1.0 < a.upper[0]


def test_required_length_inverts_interval_width():
    t = float(record_length_for_rms_error_s(0.5, rms_error=0.05, confidence=0.9))
    ci = band_rms_confidence([1.0], [0.5], t, confidence=0.9)
    # Normal approximation of chi-square at nu = 2 B T ~ 1100: half-width within 0.3 %.
    assert (ci.upper[0] - ci.lower[0]) / 2.0 == pytest.approx(0.05, abs=0.003)


def test_bad_arguments():
    with pytest.raises(ValueError, match="record_s"):
        band_rms_confidence([1.0], [1.0], 0.0)
    with pytest.raises(ValueError, match="confidence"):
        band_rms_confidence([1.0], [1.0], 10.0, confidence=1.0)
