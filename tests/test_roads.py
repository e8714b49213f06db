"""Roads against closed forms: harmonic road, random road's PSD and variance, measured CSVs."""

import hashlib
import json
import math
import pickle

import numpy as np
import pytest
from scipy.signal import welch

from porpoise.roads import (
    Amplitudes,
    HarmonicRoad,
    MeasuredRoad,
    RandomRoad,
    RoadFileError,
    RoadSpectrum,
    band_variance_m2,
    wavelength_band_m,
    write_profile_csv,
)

WHEELBASE_M = 1.475 + 1.505  # a + b of the base vehicle (Tab. 1)


def power_law_integral(spectrum, a, b):
    """Integral of G0 (n/n0)^-2 from a to b, written out for w = 2 (independent of the code)."""
    assert spectrum.waviness == 2.0
    return spectrum.gd_n0_m3 * 0.1**2 * (1.0 / a - 1.0 / b)


# -- harmonic road ----------------------------------------------------------------------


def test_harmonic_height_and_slope_closed_form():
    road = HarmonicRoad(wavelength_m=6.7, amplitude_m=0.015)
    s = np.linspace(0.0, 40.0, 1001)
    k = 2.0 * np.pi / 6.7
    # Same formula evaluated the same way: only rounding (1e-16 of A) separates them.
    np.testing.assert_allclose(road.height_m(s), 0.015 * np.sin(k * s), rtol=0, atol=1e-17)
    np.testing.assert_allclose(road.slope(s), 0.015 * k * np.cos(k * s), rtol=0, atol=1e-16)
    assert np.all(road.height_m(np.array([-3.0, -0.1])) == 0.0)


def test_harmonic_from_frequency():
    road = HarmonicRoad.from_frequency(1.79, 12.0)
    assert road.wavelength_m == pytest.approx(12.0 / 1.79, rel=1e-15)
    assert road.amplitude_m == 0.015
    assert road.input_frequency_hz(12.0) == pytest.approx(1.79, rel=1e-15)
    with pytest.raises(ValueError, match="freq_hz"):
        HarmonicRoad.from_frequency(0.0, 12.0)
    with pytest.raises(ValueError, match="wavelength_m"):
        HarmonicRoad(wavelength_m=-1.0)


def test_harmonic_wheel_inputs_rear_is_delayed_front():
    speed, freq = 12.0, 1.79
    road = HarmonicRoad.from_frequency(freq, speed, amplitude_m=0.015)
    tau = WHEELBASE_M / speed
    t = np.arange(0.0, 5.0, 1e-3)
    height, rate = road.wheel_inputs(t, speed, WHEELBASE_M)
    assert height.shape == rate.shape == (t.size, 2)
    w = 2.0 * np.pi * freq
    np.testing.assert_allclose(height[:, 0], 0.015 * np.sin(w * t), atol=1e-15)
    np.testing.assert_allclose(rate[:, 0], 0.015 * w * np.cos(w * t), atol=1e-13)
    # x2(t) = x1(t - (a+b)/V) on the sine, and a flat road before the rear wheel reaches it.
    on = t >= tau
    front_delayed, rate_delayed = road.wheel_inputs(t[on] - tau, speed, WHEELBASE_M)
    np.testing.assert_allclose(height[on, 1], front_delayed[:, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(rate[on, 1], rate_delayed[:, 0], rtol=0, atol=1e-13)
    assert np.all(height[~on, 1] == 0.0) and np.all(rate[~on, 1] == 0.0)


# -- random road: its spectrum ----------------------------------------------------------

N_SEEDS_PHASE = 8
N_SEEDS_GAUSS = 16
WELCH_NPERSEG = 2**15  # 327.68 m segments: 14 Welch bins in the lowest octave band
WELCH_NOVERLAP = 3 * 2**13  # Hann at 75 % overlap


@pytest.fixture(scope="module")
def ensembles():
    """Welch PSDs of the default (1800 m, 1 cm) paper road for several seeds, per law."""
    out = {}
    for law, n_seeds in (
        (Amplitudes.RANDOM_PHASE, N_SEEDS_PHASE),
        (Amplitudes.GAUSSIAN, N_SEEDS_GAUSS),
    ):
        psds, variances = [], []
        for seed in range(n_seeds):
            road = RandomRoad.paper(seed=seed, amplitudes=law)
            h = road.samples()[1][:-1]  # one period (the last sample repeats the first)
            f, p = welch(h, fs=1.0 / road.spacing_m, nperseg=WELCH_NPERSEG, noverlap=WELCH_NOVERLAP)
            psds.append(p)
            variances.append(np.mean(h**2))
        out[law] = (road, f, np.array(psds), np.array(variances))
    return out


def octave_bands(road):
    """Octave bands centred on 2^k cycles/m lying wholly inside the road's band limits."""
    lo, hi = road.band_cycles_m
    centres = 2.0 ** np.arange(-12, 12)
    keep = (centres / np.sqrt(2.0) >= lo) & (centres * np.sqrt(2.0) <= hi)
    return [(c / np.sqrt(2.0), c * np.sqrt(2.0)) for c in centres[keep]]


def band_ratios(road, f, psd):
    """Welch band power / target band power, over the same Welch bins, per octave band."""
    target = road.spectrum.spatial_psd_m3(f[1:])
    ratios = []
    for a, b in octave_bands(road):
        sel = (f[1:] >= a) & (f[1:] < b)
        ratios.append(psd[..., 1:][..., sel].sum(axis=-1) / target[sel].sum())
    return np.array(ratios).T  # (n_seeds, n_bands)


def test_octave_bands_cover_the_default_band():
    # 0.05-30 m is n = 1/30 .. 20 cycles/m: octaves centred 1/16 .. 8 cycles/m lie inside.
    road = RandomRoad.paper(seed=0)
    assert [round(math.sqrt(a * b), 6) for a, b in octave_bands(road)] == [
        2.0**k for k in range(-4, 4)
    ]


def test_random_phase_psd_matches_target_in_every_octave(ensembles):
    # Each line carries exactly its target power, so the scatter is the Welch estimator's:
    # segments are not periodic in the road and lines within a Hann main lobe beat. Over 64
    # seeds one seed's band ratio scatters by 5.1 % in the lowest octave (about 80 FFT lines)
    # down to 0.5 % in the highest, so the mean of 8 seeds has sigma <= 1.8 %: 10 % is > 5
    # sigma. Leakage from the band edge (3.6 Welch bins below the lowest octave) biases by
    # < 0.5 %.
    road, f, psds, _ = ensembles[Amplitudes.RANDOM_PHASE]
    error = band_ratios(road, f, psds).mean(axis=0) - 1.0
    assert np.all(np.abs(error) < 0.10), error


def test_gaussian_psd_matches_target_in_every_octave(ensembles):
    # Each line's power is P_k times an Exp(1) variable (chi-squared, 2 dof), so a band of M
    # lines scatters by 1/sqrt(M) per seed; Welch adds its own (<= 0.6 of that, measured with
    # random phases): sigma <= 1.2 / sqrt(M n_seeds). Allow 4 sigma (13 % in the lowest band,
    # M = 80, and 1.4 % in the highest).
    road, f, psds, _ = ensembles[Amplitudes.GAUSSIAN]
    error = band_ratios(road, f, psds).mean(axis=0) - 1.0
    lines = np.array([(b - a) * road.length_m for a, b in octave_bands(road)])
    tolerance = 4.0 * 1.2 / np.sqrt(lines * N_SEEDS_GAUSS)
    assert np.all(np.abs(error) < tolerance), (error, tolerance)


def test_variance_is_integral_of_target_over_band(ensembles):
    road, _, _, variances = ensembles[Amplitudes.RANDOM_PHASE]
    lo, hi = road.band_cycles_m
    target = power_law_integral(road.spectrum, lo, hi)
    # Random phase: Parseval over one period, exact up to rounding of 90 000 lines.
    np.testing.assert_allclose(variances, target, rtol=1e-10)
    assert band_variance_m2(road.spectrum, lo, hi) == pytest.approx(target, rel=1e-12)
    # Gaussian: sum P_k E_k with E_k ~ Exp(1) has relative sigma sqrt(sum P^2) / sum P.
    road, _, _, variances = ensembles[Amplitudes.GAUSSIAN]
    p = road.line_variances_m2()
    sigma = np.sqrt(np.sum(p**2)) / np.sum(p) / np.sqrt(variances.size)
    assert abs(variances.mean() / target - 1.0) < 4.0 * sigma


def test_line_variances_sum_to_band_integral():
    road = RandomRoad.from_iso("C", seed=0, length_m=100.0, max_wavelength_m=20.0)
    lo, hi = road.band_cycles_m
    # Cells clipped at the band edges: the sum telescopes to the band integral.
    assert road.line_variances_m2().sum() == pytest.approx(
        power_law_integral(road.spectrum, lo, hi), rel=1e-12
    )


# -- random road: reproducibility ---------------------------------------------------------


@pytest.mark.parametrize("law", list(Amplitudes))
def test_same_seed_same_profile_bit_for_bit(law):
    kw = {"length_m": 200.0, "amplitudes": law}
    a = RandomRoad.paper(seed=11, **kw).samples()[1]
    b = RandomRoad.paper(seed=11, **kw).samples()[1]
    c = RandomRoad.paper(seed=12, **kw).samples()[1]
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    # A pickled copy carries the recipe, not the samples, and regenerates them exactly.
    road = RandomRoad.paper(seed=11, **kw)
    road.samples()
    blob = pickle.dumps(road)
    assert len(blob) < 2000
    assert np.array_equal(pickle.loads(blob).samples()[1], a)


@pytest.mark.parametrize(
    ("law", "expected"),
    [
        (
            Amplitudes.RANDOM_PHASE,
            [0.00573370161111815, 0.006475593642302051, 0.028786945085310926],
        ),
        (Amplitudes.GAUSSIAN, [-0.03539070066869695, -0.03200178631600367, 0.019693148903658524]),
    ],
)
def test_profile_is_pinned(law, expected):
    # Values from numpy 2.4 on x86-64. PCG64 draws are platform independent; cos, sin and the
    # FFT may differ in the last bits between builds, hence 1e-12 and not bit equality. A
    # failure here means the generator's stream or algorithm changed: seeds no longer
    # reproduce old campaigns.
    road = RandomRoad.paper(seed=7, length_m=40.0, max_wavelength_m=20.0, amplitudes=law)
    h = road.samples()[1]
    np.testing.assert_allclose(h[[0, 1, 1000]], expected, rtol=1e-12)
    assert h[-1] == h[0]


# -- random road: height and slope between samples ----------------------------------------


@pytest.fixture(scope="module")
def short_road():
    return RandomRoad.paper(seed=5, length_m=100.0)


def fourier_series(road, s):
    """Exact h(s) and dh/ds of the road's harmonics, summed directly (the slow path)."""
    c = road._complex_amplitudes()
    k = np.nonzero(c)[0]
    n = k / road.length_m
    e = np.exp(2j * np.pi * np.outer(s, n))
    return (e * c[k]).real.sum(axis=1), (e * (2j * np.pi * n * c[k])).real.sum(axis=1)


def test_height_and_slope_match_fourier_series(short_road):
    s = np.random.default_rng(0).uniform(0.0, short_road.length_m, 200)
    h_exact, slope_exact = fourier_series(short_road, s)
    h_rms, slope_rms = np.std(h_exact), np.std(slope_exact)
    # Quintic Hermite of exact (h, h', h'') at 5 samples per shortest wavelength: measured
    # 6e-7 (height) and 5e-5 (slope) of the RMS; allow 10x for the seed and the sample.
    assert np.max(np.abs(short_road.height_m(s) - h_exact)) < 1e-5 * h_rms
    assert np.max(np.abs(short_road.slope(s) - slope_exact)) < 5e-4 * slope_rms
    # On the grid the interpolant returns the samples themselves, up to s / dx missing an
    # integer by an ulp (1e-12 of dx at s = 100 m), times a slope <= 1: 1e-14 m.
    grid, h = short_road.samples()
    np.testing.assert_allclose(short_road.height_m(grid), h, rtol=0, atol=1e-13)


def test_slope_is_derivative_of_height(short_road):
    s = np.random.default_rng(1).uniform(1e-3, short_road.length_m - 1e-3, 500)
    step = 1e-6
    ds = (s + step) - (s - step)  # the step actually taken after rounding of s +- step
    fd = (short_road.height_m(s + step) - short_road.height_m(s - step)) / ds
    # Truncation step^2/6 |h'''| ~ 1e-10; rounding eps |h| / step ~ 1e-11 (h ~ 3e-2 m).
    np.testing.assert_allclose(fd, short_road.slope(s), rtol=0, atol=1e-8)


def test_random_wheel_inputs_rear_is_delayed_front(short_road):
    speed = 8.0
    tau = WHEELBASE_M / speed
    t = tau + np.arange(0.0, 10.0, 1e-3)  # from the moment the rear wheel is on the road
    height, rate = short_road.wheel_inputs(t, speed, WHEELBASE_M)
    s_front_delayed = speed * (t - tau)
    # V (t - tau) and V t - (a+b) differ by rounding (1e-14 m): slope x 1e-14 m.
    np.testing.assert_allclose(
        height[:, 1], short_road.height_m(s_front_delayed), rtol=0, atol=1e-13
    )
    np.testing.assert_allclose(
        rate[:, 1], speed * short_road.slope(s_front_delayed), rtol=0, atol=1e-11
    )
    np.testing.assert_allclose(rate[:, 0], speed * short_road.slope(speed * t), rtol=1e-15)


@pytest.mark.parametrize("s", [-1e-9, 100.0 + 1e-9, float("nan")])
def test_random_road_refuses_distance_off_the_road(short_road, s):
    with pytest.raises(ValueError, match=r"outside the RandomRoad \[0, 100.0\] m"):
        short_road.height_m(np.array([0.0, s]))
    with pytest.raises(ValueError, match="not extended or clamped"):
        short_road.slope(s)
    # The rear wheel starts (a+b) behind the front one: at t = 0 it is off the road.
    with pytest.raises(ValueError, match="rear wheel"):
        short_road.wheel_inputs(np.array([0.0]), 5.0, WHEELBASE_M)


# -- random road: parameters --------------------------------------------------------------


def test_default_band_covers_speeds_and_frequencies():
    assert wavelength_band_m((1.0, 15.0), (0.5, 20.0)) == (0.05, 30.0)
    road = RandomRoad.paper(seed=0)
    assert (road.min_wavelength_m, road.max_wavelength_m) == wavelength_band_m((1.0, 15.0))
    assert (road.length_m, road.spacing_m, road.n_samples) == (1800.0, 0.01, 180_000)


def test_constructors():
    paper = RandomRoad.paper(seed=3)
    assert paper.spectrum == RoadSpectrum.paper()
    assert paper.spectrum.gd_n0_m3 == pytest.approx(2.467e-3, rel=1e-3)
    # ISO 8608 class E spans a factor 2 either side of 4.096e-3 m^3: 2.048e-3 to 8.192e-3.
    assert paper.spectrum.iso_class().name == "E"
    assert RandomRoad.from_omega_form(1.55e-4, seed=3) == paper
    assert RandomRoad.from_iso("d", seed=1).spectrum.gd_n0_m3 == 1024e-6
    assert RandomRoad.from_gd_n0(5e-4, seed=1, waviness=2.5).spectrum == RoadSpectrum(5e-4, 2.5)
    assert RandomRoad.paper(seed=1, amplitudes="gaussian").amplitudes is Amplitudes.GAUSSIAN


def test_to_attrs_determines_the_profile():
    road = RandomRoad.from_iso(
        "B", seed=4, length_m=60.0, spacing_m=0.02, min_wavelength_m=0.1, max_wavelength_m=12.0
    )
    attrs = json.loads(json.dumps(road.to_attrs()))
    again = RandomRoad.from_gd_n0(
        attrs["gd_n0_m3"],
        seed=attrs["seed"],
        waviness=attrs["waviness"],
        **{k: attrs[k] for k in ("length_m", "spacing_m", "min_wavelength_m", "max_wavelength_m")},
        amplitudes=attrs["amplitudes"],
    )
    assert again == road and np.array_equal(again.samples()[1], road.samples()[1])


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"seed": -1}, "seed"),
        ({"seed": 1.5}, "seed"),
        ({"seed": True}, "seed"),
        ({"length_m": 100.005}, "length_m"),
        ({"spacing_m": 0.0}, "spacing_m"),
        ({"min_wavelength_m": 0.03}, "min_wavelength_m"),
        ({"max_wavelength_m": 2000.0}, "max_wavelength_m"),
        ({"min_wavelength_m": 40.0}, "max_wavelength_m"),
        ({"amplitudes": "uniform"}, "amplitudes"),
    ],
)
def test_random_road_validation(kwargs, field):
    args = {"seed": 0, "length_m": 100.0} | kwargs
    with pytest.raises(ValueError, match=field):
        RandomRoad(RoadSpectrum.paper(), **args)


# -- measured road ------------------------------------------------------------------------


def write(tmp_path, text, name="road.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_measured_round_trip(tmp_path):
    lam, amp, dx = 2.0, 0.01, 0.01
    k = 2.0 * np.pi / lam
    s = dx * np.arange(1001)
    path = tmp_path / "sine.csv"
    write_profile_csv(path, s, amp * np.sin(k * s))
    road = MeasuredRoad(path)
    grid, h = road.samples()
    assert np.array_equal(grid, s) and np.array_equal(h, amp * np.sin(k * s))  # %.17g is exact
    assert (road.length_m, road.grid_spacing_m, road.grid_rule) == (10.0, dx, "file points")
    x = np.linspace(0.0, 10.0, 777)
    # Cubic spline of a sine: height error <= 5/384 (k dx)^4 A = 1e-8 A, slope error
    # <= (k dx)^3 / 24 A k = 1.3e-6 A k (interior); allow 10x for the not-a-knot ends.
    np.testing.assert_allclose(road.height_m(x), amp * np.sin(k * x), rtol=0, atol=1e-7 * amp)
    np.testing.assert_allclose(road.slope(x), amp * k * np.cos(k * x), rtol=0, atol=1e-5 * amp * k)
    attrs = road.to_attrs()
    assert attrs["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert attrs["path"] == str(path.resolve())
    json.dumps(attrs)


def test_measured_whitespace_comments_no_header_and_offset(tmp_path):
    path = write(tmp_path, "# surveyed 2026\n\n100.0  0.001\n100.5\t0.002\n101.0 0.0005\n")
    road = MeasuredRoad(path)
    assert road.file_start_m == 100.0 and road.length_m == 1.0 and road.n_file_points == 3
    np.testing.assert_allclose(road.height_m([0.0, 0.5, 1.0]), [0.001, 0.002, 0.0005], atol=1e-18)
    with pytest.raises(ValueError, match="outside the MeasuredRoad"):
        road.height_m(1.5)


def test_measured_hash_follows_content(tmp_path):
    a = MeasuredRoad(write(tmp_path, "d,h\n0,0\n1,0.001\n", "a.csv"))
    b = MeasuredRoad(write(tmp_path, "d,h\n0,0\n1,0.002\n", "b.csv"))
    c = MeasuredRoad(write(tmp_path, "d,h\n0,0\n1,0.001\n", "c.csv"))
    assert a.sha256 != b.sha256 and a.sha256 == c.sha256


def test_measured_nonuniform_is_resampled(tmp_path):
    lam, amp = 3.0, 0.01
    k = 2.0 * np.pi / lam
    rng = np.random.default_rng(2)
    s = 0.01 * np.arange(1001)
    s[1:-1] += rng.uniform(-0.003, 0.003, 999)
    write_profile_csv(tmp_path / "jitter.csv", s, amp * np.sin(k * s))
    road = MeasuredRoad(tmp_path / "jitter.csv")
    grid, h = road.samples()
    assert road.grid_rule == "median step" and grid[-1] == 10.0
    np.testing.assert_allclose(np.diff(grid), road.grid_spacing_m, rtol=1e-9)
    # Spline through steps <= 1.6 cm: error <= 5/384 (k 0.016)^4 A ~ 1e-8 A; allow 10x.
    np.testing.assert_allclose(h, amp * np.sin(k * grid), rtol=0, atol=1e-7 * amp)
    coarse = MeasuredRoad(tmp_path / "jitter.csv", spacing_m=0.03)
    assert coarse.grid_rule == "requested spacing" and coarse.grid_spacing_m == 0.03
    assert coarse.length_m == pytest.approx(9.99, abs=1e-12)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("distance_m,height_m\n0,0\n1,abc\n", r":3: value 'abc' is not a number"),
        ("0,0\n1.0,x\n", r":2: value 'x' is not a number"),
        ("0,0\n1,0\n1,0.1\n", r":3: distance = 1.0 m does not increase"),
        ("0,0\n2,0\n1,0.1\n", r":3: distance = 1.0 m does not increase"),
        ("0,0\n1,nan\n", r":2: height = nan is not finite"),
        ("0,0\ninf,0\n", r":2: distance = inf is not finite"),
        ("0,0\n1,0,0\n", r":2: expected 2 values"),
        ("0,0\n1,\n", r":2: value '' is not a number"),
        ("distance,height\n0,0\n", r"1 point\(s\)"),
        ("", r"0 point\(s\)"),
        # A bad first line without a letter is not a header (the error named line 2).
        ("0;0\n1,0\n2,0\n", r":1: expected 2 values \(distance \[m\], height \[m\]\), got 1"),
    ],
)
def test_measured_bad_files(tmp_path, text, match):
    path = write(tmp_path, text)
    with pytest.raises(RoadFileError, match=match) as err:
        MeasuredRoad(path)
    assert str(path) in str(err.value)


def test_measured_missing_file_and_bad_spacing(tmp_path):
    with pytest.raises(RoadFileError, match="cannot read"):
        MeasuredRoad(tmp_path / "nope.csv")
    path = write(tmp_path, "0,0\n1,0\n")
    with pytest.raises(ValueError, match="spacing_m"):
        MeasuredRoad(path, spacing_m=-0.01)
    with pytest.raises(ValueError, match="spacing_m"):
        MeasuredRoad(path, spacing_m=2.0)


def test_height_and_slope_together_equal_each_alone(tmp_path):
    # wheel_inputs asks every road for both at once (a sine's phase, a ramp's envelope, a
    # random road's knots computed once): the numbers must be those of height_m and slope,
    # to the bit, on every kind of road and on a sweep of them.
    from porpoise.roads import RampedRoad, SplicedRoad

    sine = HarmonicRoad(0.015, 3.3, phase_rad=0.4, start_m=2.0)
    path = tmp_path / "p.csv"
    write_profile_csv(path, 0.05 * np.arange(401), 0.01 * np.sin(0.05 * np.arange(401)))
    roads = [
        sine,
        RampedRoad(sine, 7.5),
        SplicedRoad(RampedRoad(sine, 7.5), HarmonicRoad(0.01, 2.1), 11.0),
        RandomRoad.paper(seed=5, length_m=100.0),
        MeasuredRoad(path),
    ]
    s = np.linspace(0.0, 20.0, 2000).reshape(-1, 2)
    for road in roads:
        h, dh = road.height_and_slope(s)
        assert np.array_equal(h, road.height_m(s)), road
        assert np.array_equal(dh, road.slope(s)), road
        t = np.linspace(3.0, 4.0, 101)
        height, rate = road.wheel_inputs(t, 5.0, WHEELBASE_M)
        both = np.stack([5.0 * t, 5.0 * t - WHEELBASE_M], axis=-1)
        assert np.array_equal(height, road.height_m(both)), road
        assert np.array_equal(rate, 5.0 * road.slope(both)), road
