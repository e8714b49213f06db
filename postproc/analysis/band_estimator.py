"""Band RMS estimators of a finite random record: tapered periodograms summed over each band.

A third-octave band mean square is estimated from one record x of n samples at fs by a
tapered periodogram summed over the band's bins f_j = j fs/n (lower <= f_j < upper). Each
estimator is a set of K tapers w_k (K = 1 for a single window), each normalised to a mean
square of 1, whose periodograms are averaged::

    p_j = (1/K) sum_k 2 |sum_t w_k(t) x(t) exp(-2 pi i j t / n)|^2 / n^2      (one-sided)

so that a sine of variance sigma^2 well inside a band contributes sigma^2 to that band
(:meth:`BandEstimator.expected_band_ms` computes what every line of a line spectrum
contributes to every band, leakage and smoothing included). The tapers:

- ``HANN``: one Hann window over the whole record (the campaign's estimator, with
  ``split_edges``: :data:`CAMPAIGN_ESTIMATOR`).
- ``TUKEY``: one Tukey (tapered cosine) window; ``tukey_alpha`` of the record is in its two
  cosine ends.
- ``MULTITAPER``: the K = 2 NW - 1 discrete prolate spheroidal sequences of time-bandwidth
  NW (``scipy.signal.windows.dpss``, Thomson 1982), equally weighted. They do not go to zero
  at the record's ends, so their far leakage is about 1 - lambda_k of the total power: with
  the pitch PSD falling 60 dB from the resonance to the 20 Hz band that swamps the top
  bands, and ``prewhiten`` differences (each multiplies the PSD by (2 sin(pi f/fs))^2 before
  the taper; every bin is divided by it again) are what makes them usable.

Degrees of freedom of a band estimate (:meth:`BandEstimator.dof`): the PSD-shape count of
:func:`.confidence.band_dof` (2 B T for a flat band) divided by the variance inflation of the
tapers, xi = n sum g^2 / (sum g)^2 with g(t) = (1/K) sum_k w_k(t)^2 the time weighting of the
band power (xi = 35/18 for Hann, 1 for a rectangle, close to 1 for K >> 1 tapers): a band
much wider than 1/T measures the time-weighted mean of the band-passed signal's square,
whose variance grows by xi over the unweighted mean.

The choice between them is measured in ``benchmarks/bench_band_estimator.py`` (bias and
coverage over 100+ seeds of the paper campaign's roads; docs/random_road_validation.md) and fixed in
:data:`CAMPAIGN_ESTIMATOR`.
"""

from __future__ import annotations

import enum
import functools
import math
import operator
from dataclasses import dataclass

import numpy as np

from .confidence import band_dof
from .third_octave import ThirdOctaveBands

__all__ = ["CAMPAIGN_ESTIMATOR", "BandEstimator", "Taper"]


class Taper(enum.Enum):
    """Taper family of a :class:`BandEstimator` (value = its name in tables)."""

    HANN = "hann"
    TUKEY = "tukey"
    MULTITAPER = "multitaper"


@dataclass(frozen=True)
class BandEstimator:
    """A tapered-periodogram estimator of third-octave band mean squares.

    Parameters
    ----------
    taper : Taper
    tukey_alpha : float
        Share of the record in the Tukey window's cosine ends, 0 < alpha <= 1 (``TUKEY``
        only; alpha = 1 is the Hann window).
    time_bandwidth : float
        NW of the DPSS tapers, >= 1, with K = 2 NW - 1 tapers (rounded down) (``MULTITAPER``
        only): the smoothing bandwidth is +-NW / T.
    prewhiten : int
        Differences taken before the taper and undone per bin, 0, 1 or 2.
    split_edges : bool
        A bin that a band edge cuts is shared between the two bands in proportion to the
        parts of its width [f_j - fs/2n, f_j + fs/2n] on each side (else it goes wholly to
        the band holding f_j): the band sum then integrates the periodogram as a staircase
        with exact band limits instead of moving each edge to the nearest bin boundary.
    """

    taper: Taper = Taper.HANN
    tukey_alpha: float = 0.25
    time_bandwidth: float = 3.0
    prewhiten: int = 0
    split_edges: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.taper, Taper):
            try:
                object.__setattr__(self, "taper", Taper(self.taper))
            except ValueError:
                allowed = ", ".join(t.value for t in Taper)
                raise ValueError(f"taper = {self.taper!r} is unknown; allowed: {allowed}") from None
        if not (math.isfinite(self.tukey_alpha) and 0.0 < self.tukey_alpha <= 1.0):
            raise ValueError(
                f"tukey_alpha = {self.tukey_alpha!r} is out of range; allowed: 0 < alpha <= 1"
            )
        if not (math.isfinite(self.time_bandwidth) and self.time_bandwidth >= 1.0):
            raise ValueError(
                f"time_bandwidth = {self.time_bandwidth!r} is out of range; allowed: NW >= 1"
            )
        if isinstance(self.prewhiten, bool) or self.prewhiten not in (0, 1, 2):
            raise ValueError(f"prewhiten = {self.prewhiten!r} is out of range; allowed: 0, 1, 2")

    @property
    def label(self) -> str:
        """Short name, e.g. "hann", "tukey 0.25", "multitaper NW 3 (K 5), prewhitened 2"."""
        if self.taper is Taper.HANN:
            text = "hann"
        elif self.taper is Taper.TUKEY:
            text = f"tukey {self.tukey_alpha:g}"
        else:
            text = f"multitaper NW {self.time_bandwidth:g} (K {self.n_tapers})"
        text += f", prewhitened {self.prewhiten}" if self.prewhiten else ""
        return text + (", split edges" if self.split_edges else "")

    @property
    def n_tapers(self) -> int:
        """K: 2 NW - 1 for the multitaper estimate, else 1."""
        if self.taper is Taper.MULTITAPER:
            return max(1, int(math.floor(2.0 * self.time_bandwidth)) - 1)
        return 1

    def tapers(self, n: int) -> np.ndarray:
        """(K, n) ndarray: the tapers for ``n`` samples, each of mean square 1 (read-only)."""
        n = operator.index(n)
        if n < 2:
            raise ValueError(f"n = {n!r} is out of range; allowed: >= 2 samples")
        return _tapers(self.taper, self.tukey_alpha, self.time_bandwidth, self.n_tapers, n)

    def variance_inflation(self, n: int) -> float:
        """xi = n sum g^2 / (sum g)^2, g = mean over tapers of w_k^2 (module docstring)."""
        g = np.mean(self.tapers(n - self.prewhiten) ** 2, axis=0)
        return float(g.size * np.sum(g * g) / np.sum(g) ** 2)

    def _whitening_gain(self, freq_hz: np.ndarray, fs_hz: float) -> np.ndarray:
        return (2.0 * np.sin(np.pi * freq_hz / fs_hz)) ** (2 * self.prewhiten)

    def bin_power(self, x, fs_hz: float) -> tuple[np.ndarray, np.ndarray]:
        """Mean square per periodogram bin of a record (mean removed).

        Parameters
        ----------
        x : (n,) array_like
            Samples in units U.
        fs_hz : float
            Sampling frequency [Hz].

        Returns
        -------
        freq_hz : (n' // 2 + 1,) ndarray
            Bin frequencies j fs / n' [Hz], n' = n - prewhiten.
        power : (n' // 2 + 1,) ndarray
            One-sided mean square per bin [U^2] (the DC bin is 0 with prewhitening).
        """
        y = np.asarray(x, dtype=float)
        y = y - y.mean()
        for _ in range(self.prewhiten):
            y = np.diff(y)
        n = y.size
        spec = np.fft.rfft(self.tapers(n) * y[None, :], axis=-1)
        power = np.mean(spec.real**2 + spec.imag**2, axis=0) / float(n) ** 2
        power[1 : (n + 1) // 2] *= 2.0  # DC and (n even) Nyquist have no mirror bin
        freq = np.fft.rfftfreq(n, d=1.0 / fs_hz)
        if self.prewhiten:
            gain = self._whitening_gain(freq, fs_hz)
            power = np.divide(power, gain, out=np.zeros_like(power), where=gain > 0.0)
        return freq, power

    def band_ms(self, bands: ThirdOctaveBands, x, fs_hz: float) -> np.ndarray:
        """(n_bands,) ndarray: band mean squares [U^2] of the record ``x`` sampled at fs."""
        freq, power = self.bin_power(x, fs_hz)
        rows, share = self._membership(bands, freq)
        return power[rows] @ share

    def _membership(self, bands: ThirdOctaveBands, freq_hz: np.ndarray):
        """(bins, share): the bins that reach a band and (n_rows, n_bands) shares of each."""
        df = float(freq_hz[1] - freq_hz[0])
        if self.split_edges:
            lo = np.maximum(freq_hz - 0.5 * df, 0.0)
            hi = freq_hz + 0.5 * df
            overlap = np.clip(
                np.minimum(hi[:, None], bands.upper_hz[None, :])
                - np.maximum(lo[:, None], bands.lower_hz[None, :]),
                0.0,
                None,
            )
            share = overlap / (hi - lo)[:, None]
        else:
            which = _band_of(bands, freq_hz)
            share = (which[:, None] == np.arange(bands.n_bands)[None, :]).astype(float)
        counts = np.count_nonzero(share >= 0.5, axis=0)
        if np.any(counts == 0):
            raise ValueError(
                f"band {bands.labels[int(np.argmin(counts))]} Hz holds no frequency bin at "
                f"resolution {df!r} Hz; use a longer record"
            )
        rows = np.flatnonzero(np.any(share > 0.0, axis=1))
        return rows, share[rows]

    def band_rms(self, bands: ThirdOctaveBands, x, fs_hz: float) -> np.ndarray:
        """(n_bands,) ndarray: band RMS [U] of the record ``x`` sampled at fs."""
        return np.sqrt(self.band_ms(bands, x, fs_hz))

    def dof(self, bands: ThirdOctaveBands, freq_hz, psd, record_s: float, n: int) -> np.ndarray:
        """(n_bands,) degrees of freedom: :func:`.confidence.band_dof` of the PSD shape over the
        record, divided by :meth:`variance_inflation` of ``n`` samples (at least 2)."""
        nu = band_dof(freq_hz, psd, bands.lower_hz, bands.upper_hz, record_s)
        return np.maximum(nu / self.variance_inflation(n), 2.0)

    def expected_band_ms(
        self,
        bands: ThirdOctaveBands,
        n: int,
        fs_hz: float,
        line_freq_hz,
        line_variance,
        oversample: int = 16,
    ) -> np.ndarray:
        """Expected band mean squares of a sum of sines with independent uniform phases.

        For lines of frequency f_k and variance sigma_k^2 the expected estimate in band b is
        sum_k sigma_k^2 K_b(f_k), where K_b(f) is the share of a unit sine at f that the
        estimator puts into b: the tapers' spectral window |W(f_j - f)|^2 summed over the
        band's bins (and the image at -f), times the whitening gains. It is 1 deep inside
        the band, less near its edges (smoothing) and > 0 far away (leakage). K_b is
        evaluated on a grid ``oversample`` times finer than the bins (one FFT convolution per
        band) and interpolated linearly to f_k.

        Parameters
        ----------
        bands : ThirdOctaveBands
        n : int
            Record length [samples].
        fs_hz : float
            Sampling frequency [Hz].
        line_freq_hz : (n_lines,) array_like
            Line frequencies in [0, fs/2] [Hz].
        line_variance : (n_lines,) array_like
            Variance of each line [U^2].
        oversample : int
            Fine-grid factor over the bin spacing (16: |W|^2 sampled 16 times per sidelobe).

        Returns
        -------
        (n_bands,) ndarray
            Expected band mean squares [U^2].
        """
        f_lines = np.asarray(line_freq_hz, dtype=float)
        var = np.asarray(line_variance, dtype=float)
        m = n - self.prewhiten
        q = operator.index(oversample)
        size = m * q
        window = np.fft.fft(self.tapers(m), n=size, axis=-1)
        # |W|^2 / m^2 averaged over the tapers on the fine grid (even in f), transformed once.
        kernel = np.mean(window.real**2 + window.imag**2, axis=0) / float(m) ** 2
        kernel_f = np.fft.rfft(kernel)
        bin_freq = np.fft.fftfreq(m, d=1.0 / fs_hz)
        weight = np.where(bin_freq > 0.0, 2.0, 0.0)  # one-sided: both mirror bins
        weight[0] = 1.0
        if m % 2 == 0:
            weight[m // 2] = 1.0
            bin_freq[m // 2] = 0.5 * fs_hz
        line_gain = np.ones_like(f_lines)
        if self.prewhiten:
            gain = self._whitening_gain(np.abs(bin_freq), fs_hz)
            weight = np.divide(weight, gain, out=np.zeros_like(gain), where=gain > 0.0)
            line_gain = self._whitening_gain(f_lines, fs_hz)
        combs = np.zeros((bands.n_bands, m))
        half = np.arange(m // 2 + 1)  # the one-sided bins 0 .. m/2
        rows, share = self._membership(bands, np.abs(bin_freq[half]))
        combs[:, rows] = (weight[rows][:, None] * share).T
        # The comb of bins on the fine grid (every q-th point) has the bins' DFT, tiled q
        # times, as its DFT: one length-m FFT per band instead of one of length m q.
        comb_f = np.fft.fft(combs, axis=-1)[:, np.arange(kernel_f.size) % m]
        share = np.fft.irfft(comb_f * kernel_f, n=size, axis=-1)  # 2 K_b on the fine grid
        pos = f_lines / fs_hz * size
        neg = (size - pos) % size
        k = 0.5 * (_periodic_interp(share, pos) + _periodic_interp(share, neg))
        return k @ (var * line_gain)


@functools.lru_cache(maxsize=16)
def _tapers(taper: Taper, alpha: float, nw: float, k: int, n: int) -> np.ndarray:
    # Cached: the DPSS of a 150 s record take ~0.1 s to compute, and every band estimate of
    # a campaign uses the same few record lengths.
    if taper is Taper.HANN:
        w = np.hanning(n)[None, :]
    elif taper is Taper.TUKEY:
        from scipy.signal.windows import tukey

        w = tukey(n, alpha)[None, :]
    else:
        from scipy.signal.windows import dpss

        w = np.atleast_2d(dpss(n, nw, Kmax=k))
    w = w / np.sqrt(np.mean(w * w, axis=1, keepdims=True))
    w.flags.writeable = False
    return w


def _band_of(bands: ThirdOctaveBands, freq_hz: np.ndarray) -> np.ndarray:
    """Band index of each frequency (lower <= f < upper), -1 outside every band."""
    which = np.searchsorted(bands.edges_hz, freq_hz, side="right") - 1
    return np.where((which >= 0) & (which < bands.n_bands), which, -1)


def _periodic_interp(values: np.ndarray, index: np.ndarray) -> np.ndarray:
    """Linear interpolation along the last axis of periodic sequences at fractional indices."""
    i0 = np.floor(index).astype(int)
    t = index - i0
    size = values.shape[-1]
    return (1.0 - t) * values[..., i0 % size] + t * values[..., (i0 + 1) % size]


#: The estimator the campaign uses, chosen in benchmarks/bench_band_estimator.py
#: (docs/random_road_validation.md): the smallest bias at >= 89 % coverage of 90 % intervals.
CAMPAIGN_ESTIMATOR = BandEstimator(Taper.HANN, split_edges=True)
