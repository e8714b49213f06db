"""One-third-octave bands (IEC 61260-1, base 10) and band RMS of PSDs and time series.

Band k has the exact mid-band frequency ``f_k = 10**(k/10)`` Hz and the edges
``f_k * 10**(-1/20)`` and ``f_k * 10**(+1/20)``, so consecutive bands tile the frequency axis
without gaps or overlap. Bands are labelled by their nominal frequencies (IEC 61260-1 Annex E:
"0.5", "0.63", "0.8", "1", "1.25", "1.6", "2", "2.5", "3.15", "4", "5", "6.3", "8", "10", ...);
the exact centres differ from those by up to 1.5 % (10**(-0.3) = 0.501 for "0.5").

The mean square in a band is the integral of the one-sided PSD over the band,
``ms_k = int_{lower_k}^{upper_k} G(f) df``, and the band RMS is its square root; for a pitch
angle PSD in rad^2/Hz the band RMS is in rad. Three ways to get it:

- :func:`band_rms_from_psd`: a PSD sampled on a frequency grid, integrated exactly as the
  piecewise-linear interpolant of the samples (partial grid cells at the band edges included);
- :func:`band_rms_from_function`: a PSD given as a function, by composite Gauss-Legendre
  quadrature within each band (for analytic PSDs with sharp features);
- :func:`band_rms_from_signal`: a time series, from its one-sided periodogram (exact by
  Parseval: the band mean squares sum to the variance of the band-limited content) or from a
  Welch estimate.
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass
from decimal import Decimal

import numpy as np

__all__ = [
    "ThirdOctaveBands",
    "band_rms_from_function",
    "band_rms_from_psd",
    "band_rms_from_signal",
]

_NOMINAL_MANTISSAS = ("1", "1.25", "1.6", "2", "2.5", "3.15", "4", "5", "6.3", "8")
_HALF_BAND = 10.0 ** (1.0 / 20.0)
_INDEX_LIMIT = 60  # bands 10**-6 ... 10**6 Hz; beyond that a label table makes no sense


def _nominal_label(k: int) -> str:
    decade, step = divmod(k, 10)
    text = format(Decimal(_NOMINAL_MANTISSAS[step]).scaleb(decade), "f")
    return text.rstrip("0").rstrip(".") if "." in text else text


@dataclass(frozen=True)
class ThirdOctaveBands:
    """Consecutive base-10 one-third-octave bands k = first_index ... first_index + n_bands - 1.

    Parameters
    ----------
    first_index : int
        Band number k of the lowest band, exact centre 10**(k/10) Hz; -60 <= k.
    n_bands : int
        Number of consecutive bands, >= 1, with the highest band number <= 60.
    """

    first_index: int
    n_bands: int

    def __post_init__(self) -> None:
        for name in ("first_index", "n_bands"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer):
                raise TypeError(f"{name} = {value!r} is not an integer; allowed: an int")
        if not -_INDEX_LIMIT <= self.first_index <= _INDEX_LIMIT:
            raise ValueError(
                f"first_index = {self.first_index!r} is out of range; allowed: "
                f"{-_INDEX_LIMIT} .. {_INDEX_LIMIT}"
            )
        if not 1 <= self.n_bands <= _INDEX_LIMIT - self.first_index + 1:
            raise ValueError(
                f"n_bands = {self.n_bands!r} is out of range; allowed: 1 .. "
                f"{_INDEX_LIMIT - self.first_index + 1} for first_index = {self.first_index}"
            )

    @classmethod
    def standard(cls, f_lo_hz: float = 0.5, f_hi_hz: float = 20.0) -> ThirdOctaveBands:
        """All bands whose nominal mid-band frequency lies in [f_lo_hz, f_hi_hz] [Hz].

        The default 0.5 ... 20 Hz gives the 17 bands "0.5" ... "20" (k = -3 ... 13).
        """
        if not (math.isfinite(f_lo_hz) and f_lo_hz > 0.0):
            raise ValueError(f"f_lo_hz = {f_lo_hz!r} is out of range; allowed: finite and > 0 Hz")
        if not (math.isfinite(f_hi_hz) and f_hi_hz >= f_lo_hz):
            raise ValueError(
                f"f_hi_hz = {f_hi_hz!r} is out of range; allowed: finite and >= f_lo_hz = "
                f"{f_lo_hz!r} Hz"
            )
        k_lo = max(math.floor(10.0 * math.log10(f_lo_hz)) - 1, -_INDEX_LIMIT)
        k_hi = min(math.ceil(10.0 * math.log10(f_hi_hz)) + 1, _INDEX_LIMIT)
        tol = 1e-9  # nominal values are exact decimals; only guard the float comparison
        ks = [
            k
            for k in range(k_lo, k_hi + 1)
            if f_lo_hz * (1 - tol) <= float(_nominal_label(k)) <= f_hi_hz * (1 + tol)
        ]
        if not ks:
            raise ValueError(
                f"no third-octave band has its nominal centre in [{f_lo_hz!r}, {f_hi_hz!r}] Hz"
            )
        return cls(ks[0], len(ks))

    def __len__(self) -> int:
        return self.n_bands

    @property
    def index(self) -> np.ndarray:
        """(n_bands,) int ndarray: band numbers k."""
        return np.arange(self.first_index, self.first_index + self.n_bands)

    @property
    def centre_hz(self) -> np.ndarray:
        """(n_bands,) ndarray: exact mid-band frequencies 10**(k/10) [Hz]."""
        return 10.0 ** (self.index / 10.0)

    @property
    def lower_hz(self) -> np.ndarray:
        """(n_bands,) ndarray: lower band edges, centre * 10**(-1/20) [Hz]."""
        return 10.0 ** ((self.index - 0.5) / 10.0)

    @property
    def upper_hz(self) -> np.ndarray:
        """(n_bands,) ndarray: upper band edges, centre * 10**(+1/20) [Hz]."""
        return 10.0 ** ((self.index + 0.5) / 10.0)

    @property
    def edges_hz(self) -> np.ndarray:
        """(n_bands + 1,) ndarray: all band edges, ascending [Hz]."""
        return 10.0 ** ((np.arange(self.n_bands + 1) + self.first_index - 0.5) / 10.0)

    @property
    def labels(self) -> tuple[str, ...]:
        """Nominal mid-band frequencies as text, e.g. ("0.5", "0.63", ..., "20")."""
        return tuple(_nominal_label(int(k)) for k in self.index)

    @property
    def nominal_hz(self) -> np.ndarray:
        """(n_bands,) ndarray: nominal mid-band frequencies [Hz] (the labels as numbers)."""
        return np.array([float(s) for s in self.labels])


def _check_bands(bands) -> ThirdOctaveBands:
    if not isinstance(bands, ThirdOctaveBands):
        raise TypeError(f"bands = {bands!r} is not a ThirdOctaveBands")
    return bands


def _cumulative_linear(freq_hz: np.ndarray, psd: np.ndarray, at_hz: np.ndarray) -> np.ndarray:
    """Integral from freq_hz[0] to each of ``at_hz`` of the piecewise-linear interpolant."""
    df = np.diff(freq_hz)
    cum = np.concatenate(
        [np.zeros(psd.shape[:-1] + (1,)), np.cumsum(0.5 * df * (psd[..., 1:] + psd[..., :-1]), -1)],
        axis=-1,
    )
    i = np.clip(np.searchsorted(freq_hz, at_hz, side="right") - 1, 0, len(freq_hz) - 2)
    t = at_hz - freq_hz[i]
    slope = (psd[..., i + 1] - psd[..., i]) / df[i]
    return cum[..., i] + t * psd[..., i] + 0.5 * slope * t * t


def band_rms_from_psd(bands: ThirdOctaveBands, freq_hz, psd) -> np.ndarray:
    """Band RMS of a one-sided PSD sampled on a frequency grid.

    The PSD is taken as linear between samples and that interpolant is integrated exactly
    over each band (partial grid cells at the band edges included), so the band mean squares
    add up to the trapezoidal integral over the span of the bands.

    Parameters
    ----------
    bands : ThirdOctaveBands
    freq_hz : (n_freq,) array_like
        Strictly increasing frequencies [Hz], n_freq >= 2, covering
        ``bands.lower_hz[0] ... bands.upper_hz[-1]``.
    psd : (..., n_freq) array_like
        One-sided PSD, >= 0, in units U**2/Hz (e.g. rad^2/Hz).

    Returns
    -------
    (..., n_bands) ndarray
        Band RMS in units U (e.g. rad).
    """
    _check_bands(bands)
    f = np.asarray(freq_hz, dtype=float)
    g = np.asarray(psd, dtype=float)
    if f.ndim != 1 or f.size < 2 or not np.all(np.isfinite(f)) or np.any(np.diff(f) <= 0.0):
        raise ValueError("freq_hz must be a 1-D, finite, strictly increasing array of >= 2 Hz")
    if g.shape[-1:] != f.shape:
        raise ValueError(f"psd has shape {g.shape}; its last axis must match freq_hz {f.shape}")
    if not np.all(np.isfinite(g)) or np.any(g < 0.0):
        raise ValueError("psd must be finite and >= 0 (a one-sided power spectral density)")
    lo, hi = float(bands.lower_hz[0]), float(bands.upper_hz[-1])
    if f[0] > lo or f[-1] < hi:
        raise ValueError(
            f"freq_hz spans {float(f[0])!r} .. {float(f[-1])!r} Hz; the bands need "
            f"{lo!r} .. {hi!r} Hz"
        )
    cum = _cumulative_linear(f, g, bands.edges_hz)
    return np.sqrt(np.maximum(np.diff(cum, axis=-1), 0.0))


def band_rms_from_function(
    bands: ThirdOctaveBands, psd_fn, n_sub: int = 32, order: int = 8
) -> np.ndarray:
    """Band RMS of a one-sided PSD given as a function, by composite Gauss-Legendre quadrature.

    Each band is split into ``n_sub`` equal sub-intervals with an ``order``-point rule on each,
    exact for polynomials of degree 2*order - 1 on every sub-interval.

    Parameters
    ----------
    bands : ThirdOctaveBands
    psd_fn : callable
        ``psd_fn(freq_hz)`` with ``freq_hz`` a (n_points,) ndarray [Hz] returns the one-sided
        PSD, shape (..., n_points), in U**2/Hz.
    n_sub, order : int
        Sub-intervals per band (>= 1) and nodes per sub-interval (>= 1).

    Returns
    -------
    (..., n_bands) ndarray
        Band RMS in units U.
    """
    _check_bands(bands)
    n_sub, order = operator.index(n_sub), operator.index(order)
    if n_sub < 1 or order < 1:
        raise ValueError(f"n_sub = {n_sub!r}, order = {order!r}; allowed: both >= 1")
    x, w = np.polynomial.legendre.leggauss(order)
    lo, hi = bands.lower_hz, bands.upper_hz
    h = (hi - lo) / n_sub  # (n_bands,)
    starts = lo[:, None] + h[:, None] * np.arange(n_sub)[None, :]  # (n_bands, n_sub)
    nodes = starts[..., None] + (0.5 * h)[:, None, None] * (x + 1.0)  # (n_bands, n_sub, order)
    weights = np.broadcast_to((0.5 * h)[:, None, None] * w, nodes.shape)
    g = np.asarray(psd_fn(nodes.ravel()), dtype=float)
    if g.shape[-1:] != (nodes.size,):
        raise ValueError(f"psd_fn returned shape {g.shape}; expected (..., {nodes.size})")
    ms = (g * weights.ravel()).reshape(g.shape[:-1] + (bands.n_bands, -1)).sum(axis=-1)
    return np.sqrt(np.maximum(ms, 0.0))


def band_rms_from_signal(
    bands: ThirdOctaveBands, x, fs_hz: float, nperseg: int | None = None
) -> np.ndarray:
    """Band RMS of a uniformly sampled time series.

    The mean is removed. With ``nperseg=None`` the one-sided periodogram of the whole record
    (rectangular window) is used and every frequency bin f_j = j fs/n is given to the band
    with lower <= f_j < upper. By Parseval the band mean squares then sum exactly to the
    variance of the record's content in ``bands.lower_hz[0] ... bands.upper_hz[-1]`` (the
    signal band-limited by zeroing the other Fourier coefficients). A sine with a whole number
    of periods in the record lies in one bin, hence wholly in its band. With ``nperseg`` a
    Welch estimate (Hann window, 50 % overlap, density scaling) is summed the same way, which
    trades exactness for a smoother estimate on long records.

    Parameters
    ----------
    bands : ThirdOctaveBands
    x : (..., n) array_like
        Real samples, time along the last axis, in units U (e.g. rad).
    fs_hz : float
        Sampling frequency [Hz], > 2 * ``bands.upper_hz[-1]``.
    nperseg : int, optional
        Welch segment length in samples, 2 <= nperseg <= n; None for the exact periodogram.

    Returns
    -------
    (..., n_bands) ndarray
        Band RMS in units U.

    Raises
    ------
    ValueError
        If the record is too short for its frequency resolution to put a bin in every band,
        or sampled too slowly to reach the top band.
    """
    _check_bands(bands)
    y = np.asarray(x, dtype=float)
    if y.ndim < 1 or y.shape[-1] < 2 or not np.all(np.isfinite(y)):
        raise ValueError("x must be finite with >= 2 samples along its last axis")
    if not (math.isfinite(fs_hz) and fs_hz > 2.0 * bands.upper_hz[-1]):
        raise ValueError(
            f"fs_hz = {fs_hz!r} is out of range; allowed: > 2 x the top band edge = "
            f"{float(2.0 * bands.upper_hz[-1])!r} Hz"
        )
    n = y.shape[-1]
    y = y - y.mean(axis=-1, keepdims=True)
    if nperseg is None:
        spec = np.fft.rfft(y, axis=-1)
        power = np.abs(spec) ** 2 / float(n) ** 2  # two-sided power per bin, mirrored below
        power[..., 1 : (n + 1) // 2] *= 2.0  # DC and (n even) Nyquist have no mirror bin
        freq = np.fft.rfftfreq(n, d=1.0 / fs_hz)
    else:
        from scipy.signal import welch

        nperseg = operator.index(nperseg)
        if not 2 <= nperseg <= n:
            raise ValueError(f"nperseg = {nperseg!r} is out of range; allowed: 2 .. {n}")
        freq, psd = welch(y, fs=fs_hz, window="hann", nperseg=nperseg, axis=-1)
        power = psd * (fs_hz / nperseg)
    which = np.searchsorted(bands.edges_hz, freq, side="right") - 1  # band of each bin
    inside = (which >= 0) & (which < bands.n_bands)
    counts = np.bincount(which[inside], minlength=bands.n_bands)
    if np.any(counts == 0):
        empty = bands.labels[int(np.argmin(counts))]
        raise ValueError(
            f"band {empty} Hz holds no frequency bin at resolution "
            f"{float(freq[1] - freq[0])!r} Hz; use a longer record (or a larger nperseg)"
        )
    member = which[inside][:, None] == np.arange(bands.n_bands)[None, :]  # (n_bins, n_bands)
    return np.sqrt(power[..., inside] @ member.astype(float))
