"""Random road: one realisation of a power-law roughness PSD (eq. (6) of the paper, ISO 8608).

Generation (:class:`RandomRoad`)
--------------------------------
The profile is a periodic sum of harmonics on the FFT grid of the road, n_k = k / L
[cycles/m], k = 0 .. N/2, with N = L / dx samples at spacing dx::

    h(s) = sum_k a_k cos(2 pi n_k s + phi_k),   one inverse real FFT for all s_j = j dx.

Each line k carries the variance of the target one-sided PSD G_d(n) over its own cell
[n_k - 1/(2L), n_k + 1/(2L)], clipped to the band [1/max_wavelength_m, 1/min_wavelength_m],
integrated in closed form (:func:`band_variance_m2`), so the variance of the profile is
exactly the integral of the target over the band (Parseval on a whole period). Two amplitude
laws (:class:`Amplitudes`):

* ``RANDOM_PHASE`` (default, as ISO 8608 annex and most multibody codes generate roads):
  a_k = sqrt(2 P_k), phi_k uniform in [0, 2 pi). Every realisation has the target PSD line
  by line; only the phases are random.
* ``GAUSSIAN``: a_k e^(i phi_k) = sqrt(P_k) (g1 + i g2), g ~ N(0, 1): a stationary Gaussian
  process, whose periodogram scatters (chi-squared, 2 degrees of freedom) about the target.

Random numbers come only from ``np.random.default_rng(seed)`` (PCG64), drawn for every FFT
line 0 .. N/2 whatever the band, so a narrower band keeps the phases of the lines it keeps.

Height and slope between samples
--------------------------------
The inverse FFT gives, exactly on the grid, the height, its slope (spectral derivative,
x 2 pi i n) and its curvature (x -(2 pi n)^2). Between samples the road is the quintic
Hermite interpolant of these three: local, C2, and :meth:`RandomRoad.slope` is the exact
derivative of :meth:`RandomRoad.height_m`, so a wheel's rate is consistent with its height.
Against the exact Fourier series it errs by 6e-7 of the RMS height and 5e-5 of the RMS
slope with the defaults (5 samples per shortest wavelength; measured, 300 points), where a
cubic spline of the heights alone errs by 1e-4 and 6e-3 (slope is white in n for w = 2, so
its error is set by the shortest wavelengths). Evaluating the full Fourier series at
150 000 points would take 1e10 operations; the interpolant needs no linear solve (no
LAPACK, no threads).

Reproducibility: the random draws (PCG64) are identical on every platform; the FFT and the
elementwise numpy arithmetic are deterministic and single-threaded, so the same seed gives
the same samples bit for bit on a given numpy build. Across builds the transcendental
functions (cos, sin) and FFT twiddles may differ in the last bit (~1e-16 relative).
"""

from __future__ import annotations

import enum
import math
import numbers
from dataclasses import dataclass, fields
from functools import cached_property

import numpy as np

from .base import Road
from .iso8608 import ISO_N0_CYCLES_M, PAPER_GD0_M3, IsoClass, RoadSpectrum

__all__ = [
    "DEFAULT_FREQ_BAND_HZ",
    "DEFAULT_LENGTH_M",
    "DEFAULT_MAX_WAVELENGTH_M",
    "DEFAULT_MIN_WAVELENGTH_M",
    "DEFAULT_SPACING_M",
    "DEFAULT_SPEED_RANGE_M_S",
    "Amplitudes",
    "RandomRoad",
    "band_variance_m2",
    "ride_length_m",
    "wavelength_band_m",
]

#: Temporal band of interest [Hz] (the paper's pitch analysis) and speeds it covers [m/s].
DEFAULT_FREQ_BAND_HZ = (0.5, 20.0)
DEFAULT_SPEED_RANGE_M_S = (1.0, 15.0)
#: A wheel at V sees n = f / V: 20 Hz at 1 m/s is n = 20 cycles/m (lambda = 0.05 m) and
#: 0.5 Hz at 15 m/s is n = 1/30 cycles/m (lambda = 30 m).
DEFAULT_MIN_WAVELENGTH_M = 0.05
DEFAULT_MAX_WAVELENGTH_M = 30.0
#: 150 s at 12 m/s, the paper's random ride.
DEFAULT_LENGTH_M = 1800.0
DEFAULT_SPACING_M = 0.01
#: Fewest samples per shortest wavelength (interpolation error grows fast below it).
MIN_SAMPLES_PER_WAVELENGTH = 4
#: Road kept beyond the front wheel's last position [m]: more than a wheel radius, so the
#: drive mode's rigid-disc contact search ahead of the wheel stays on the road.
RIDE_MARGIN_M = 1.0


class Amplitudes(enum.Enum):
    """How the amplitudes of the harmonics are drawn (see module docstring)."""

    RANDOM_PHASE = "random_phase"
    GAUSSIAN = "gaussian"


def wavelength_band_m(speed_m_s, freq_band_hz=DEFAULT_FREQ_BAND_HZ) -> tuple[float, float]:
    """(min, max) wavelength [m] that a wheel at ``speed_m_s`` [m/s] sees in ``freq_band_hz``.

    lambda = V / f; with a range of speeds (v_min, v_max) the band covers all of them.
    """
    v = np.atleast_1d(np.asarray(speed_m_s, dtype=float))
    f_lo, f_hi = (float(f) for f in freq_band_hz)
    if not (np.all(np.isfinite(v)) and np.all(v > 0.0)):
        raise ValueError(f"speed_m_s = {speed_m_s!r} is out of range; allowed: > 0 m/s")
    if not (math.isfinite(f_hi) and 0.0 < f_lo < f_hi):
        raise ValueError(f"freq_band_hz = {freq_band_hz!r} is out of range; allowed: 0 < lo < hi")
    return float(v.min() / f_hi), float(v.max() / f_lo)


def ride_length_m(
    speed_m_s: float, duration_s: float, start_m: float, spacing_m: float = DEFAULT_SPACING_M
) -> float:
    """Shortest road [m] for a ride of ``duration_s`` [s] at ``speed_m_s`` [m/s].

    The front wheel starts ``start_m`` [m] in (a + b on a road defined on [0, L], so the rear
    wheel is on it from t = 0) and ends at start + V T; the road reaches
    :data:`RIDE_MARGIN_M` beyond that, rounded up to a whole number of ``spacing_m``.
    """
    length = start_m + speed_m_s * duration_s + RIDE_MARGIN_M
    return math.ceil(length / spacing_m) * spacing_m


def band_variance_m2(spectrum: RoadSpectrum, n_lo_cycles_m, n_hi_cycles_m):
    """Integral of the one-sided G_d(n) from n_lo to n_hi [cycles/m]: variance [m^2].

    Closed form of the power law, written with expm1/log1p so that narrow cells (one FFT
    line wide, 1/L) keep full relative precision. Broadcasts over array arguments.
    """
    a = np.asarray(n_lo_cycles_m, dtype=float)
    b = np.asarray(n_hi_cycles_m, dtype=float)
    w = spectrum.waviness
    scale = spectrum.gd_n0_m3 * ISO_N0_CYCLES_M**w
    with np.errstate(divide="ignore", invalid="ignore"):
        log_ratio = np.log1p((b - a) / a)
        if w == 1.0:
            out = scale * log_ratio
        else:
            out = scale * a ** (1.0 - w) * -np.expm1((1.0 - w) * log_ratio) / (w - 1.0)
    return np.where(b > a, out, 0.0)


@dataclass(frozen=True)
class RandomRoad(Road):
    """A random road of ``length_m`` [m] with roughness ``spectrum``, reproducible by seed.

    Parameters
    ----------
    spectrum : RoadSpectrum
        Target one-sided PSD G_d(n) [m^3].
    seed : int
        Seed of ``np.random.default_rng``, >= 0. Same seed, same profile.
    length_m : float
        Road length L [m] (default 1800 m: 150 s at 12 m/s); a multiple of ``spacing_m``.
        A ride of duration T at V needs L >= V T + (a + b) and its rear wheel on the road.
    spacing_m : float
        Sample spacing dx [m] (default 0.01 m).
    min_wavelength_m, max_wavelength_m : float
        Band limits [m] (defaults 0.05 m and 30 m: 0.5-20 Hz at 1-15 m/s, see
        :func:`wavelength_band_m`). No power outside them. Need
        min >= 4 dx and max <= L.
    amplitudes : Amplitudes
        ``RANDOM_PHASE`` (default) or ``GAUSSIAN``.

    Notes
    -----
    The road is defined on [0, L]; distances outside raise ``ValueError`` (never clamped).
    The samples are generated on first use and cached on the instance (not pickled: a copy
    sent to another process regenerates the same samples from the seed).
    """

    spectrum: RoadSpectrum
    seed: int
    length_m: float = DEFAULT_LENGTH_M
    spacing_m: float = DEFAULT_SPACING_M
    min_wavelength_m: float = DEFAULT_MIN_WAVELENGTH_M
    max_wavelength_m: float = DEFAULT_MAX_WAVELENGTH_M
    amplitudes: Amplitudes = Amplitudes.RANDOM_PHASE

    def __post_init__(self) -> None:
        if not isinstance(self.spectrum, RoadSpectrum):
            raise TypeError(f"spectrum = {self.spectrum!r} must be a RoadSpectrum")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer):
            raise ValueError(f"seed = {self.seed!r} is out of range; allowed: integer >= 0")
        if self.seed < 0:
            raise ValueError(f"seed = {self.seed!r} is out of range; allowed: integer >= 0")
        object.__setattr__(self, "seed", int(self.seed))
        if not isinstance(self.amplitudes, Amplitudes):
            try:
                object.__setattr__(self, "amplitudes", Amplitudes(self.amplitudes))
            except ValueError:
                allowed = ", ".join(a.value for a in Amplitudes)
                raise ValueError(
                    f"amplitudes = {self.amplitudes!r} is unknown; allowed: {allowed}"
                ) from None
        for name in ("length_m", "spacing_m", "min_wavelength_m", "max_wavelength_m"):
            value = getattr(self, name)
            real = isinstance(value, numbers.Real) and not isinstance(value, bool)
            if not (real and math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} = {value!r} is out of range; allowed: > 0 m")
        n = round(self.length_m / self.spacing_m)
        if n < 2 or abs(n * self.spacing_m - self.length_m) > 1e-9 * self.length_m:
            raise ValueError(
                f"length_m = {self.length_m!r} is out of range; allowed: a multiple of "
                f"spacing_m = {self.spacing_m!r} m, at least 2 samples"
            )
        lo = MIN_SAMPLES_PER_WAVELENGTH * self.spacing_m
        if self.min_wavelength_m < lo:
            raise ValueError(
                f"min_wavelength_m = {self.min_wavelength_m!r} is out of range; allowed: "
                f">= {MIN_SAMPLES_PER_WAVELENGTH} x spacing_m = {lo!r} m"
            )
        if not self.min_wavelength_m < self.max_wavelength_m <= self.length_m:
            raise ValueError(
                f"max_wavelength_m = {self.max_wavelength_m!r} is out of range; allowed: "
                f"> min_wavelength_m = {self.min_wavelength_m!r} m and <= length_m = "
                f"{self.length_m!r} m"
            )

    # -- constructors ------------------------------------------------------------------
    @classmethod
    def from_iso(cls, road_class: IsoClass | str, seed: int, **kwargs) -> RandomRoad:
        """ISO 8608 class ``road_class`` ('A'-'H' or :class:`IsoClass`), w = 2.

        ``kwargs`` are the remaining fields (length_m, spacing_m, band limits, amplitudes).
        """
        return cls(RoadSpectrum.iso(road_class), seed, **kwargs)

    @classmethod
    def from_gd_n0(cls, gd_n0_m3: float, seed: int, waviness: float = 2.0, **kwargs) -> RandomRoad:
        """ISO form: G_d(n0) [m^3] at n0 = 0.1 cycles/m and waviness w."""
        return cls(RoadSpectrum(gd_n0_m3, waviness), seed, **kwargs)

    @classmethod
    def from_omega_form(
        cls, gd_omega0_m3: float, seed: int, waviness: float = 2.0, **kwargs
    ) -> RandomRoad:
        """The paper's form, eq. (6): G_d(Omega0) [m^3] at Omega0 = 1 rad/m and w."""
        return cls(RoadSpectrum.from_omega_form(gd_omega0_m3, waviness), seed, **kwargs)

    @classmethod
    def paper(cls, seed: int, **kwargs) -> RandomRoad:
        """The paper's road: G_d(Omega0) = 1.55e-4 m^3 (155 cm^3), w = 2."""
        return cls.from_omega_form(PAPER_GD0_M3, seed, 2.0, **kwargs)

    # -- the profile -------------------------------------------------------------------
    @property
    def n_samples(self) -> int:
        """Samples per period N = L / dx (the sample at s = L repeats the one at 0)."""
        return round(self.length_m / self.spacing_m)

    @property
    def band_cycles_m(self) -> tuple[float, float]:
        """Band limits (n_lo, n_hi) = (1/max_wavelength_m, 1/min_wavelength_m) [cycles/m]."""
        return 1.0 / self.max_wavelength_m, 1.0 / self.min_wavelength_m

    def line_variances_m2(self) -> np.ndarray:
        """Variance P_k [m^2] of each FFT line k = 0 .. N/2 (zero outside the band)."""
        k = np.arange(self.n_samples // 2 + 1, dtype=float)
        n_lo, n_hi = self.band_cycles_m
        edges_lo = np.maximum((k - 0.5) / self.length_m, n_lo)
        edges_hi = np.minimum((k + 0.5) / self.length_m, n_hi)
        return band_variance_m2(self.spectrum, edges_lo, edges_hi)

    def _complex_amplitudes(self) -> np.ndarray:
        """c_k = a_k e^(i phi_k) [m], k = 0 .. N/2; h(s) = sum_k Re(c_k e^(2 pi i n_k s))."""
        p = self.line_variances_m2()
        rng = np.random.default_rng(self.seed)
        if self.amplitudes is Amplitudes.RANDOM_PHASE:
            phase = 2.0 * np.pi * rng.random(p.size)
            return np.sqrt(2.0 * p) * (np.cos(phase) + 1j * np.sin(phase))
        g = rng.standard_normal((p.size, 2))
        return np.sqrt(p) * (g[:, 0] + 1j * g[:, 1])

    @cached_property
    def _knots(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = self.n_samples
        c = self._complex_amplitudes()
        two_pi_n = 2.0 * np.pi * np.arange(c.size) / self.length_m
        out = []
        for spectrum in (c, 1j * two_pi_n * c, -(two_pi_n**2) * c):
            # irfft(X) = (1/N) sum X_k e^(...) with Hermitian symmetry: X_k = N/2 c_k.
            x = np.fft.irfft(0.5 * n * spectrum, n=n)
            out.append(np.append(x, x[0]))  # periodic: the knot at s = L
        return out[0], out[1], out[2]

    def __getstate__(self) -> dict:
        # Send the recipe, not the 4 MB of samples: the seed regenerates them bit for bit.
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def __setstate__(self, state: dict) -> None:
        for name, value in state.items():
            object.__setattr__(self, name, value)

    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        """The generated profile on its grid.

        Returns
        -------
        distance_m : (N + 1,) ndarray
            s_j = j dx [m], j = 0 .. N (s_N = L).
        height_m : (N + 1,) ndarray
            h(s_j) [m]; h(s_N) = h(s_0) (the profile is periodic in L).
        """
        h = self._knots[0]
        return np.arange(h.size) * self.spacing_m, h.copy()

    def height_m(self, distance_m):
        """Road height h(s) [m] at distance(s) s in [0, L] [m]; same shape as ``distance_m``."""
        return _hermite(self._knots, self.spacing_m, self._on_road(distance_m), 0)

    def slope(self, distance_m):
        """Road slope dh/ds [m/m] at distance(s) s in [0, L] [m], exact derivative of h."""
        return _hermite(self._knots, self.spacing_m, self._on_road(distance_m), 1)

    def height_and_slope(self, distance_m):
        """Both, with the knots found and read once (the same numbers as each alone)."""
        return _hermite(self._knots, self.spacing_m, self._on_road(distance_m), (0, 1))

    def _on_road(self, distance_m) -> np.ndarray:
        return check_on_road(distance_m, self.length_m, type(self).__name__)

    def to_attrs(self) -> dict:
        lo, hi = self.band_cycles_m
        return {
            "kind": "random",
            "gd_n0_m3": self.spectrum.gd_n0_m3,
            "gd_omega0_m3": self.spectrum.gd_omega0_m3,
            "waviness": self.spectrum.waviness,
            "seed": self.seed,
            "length_m": self.length_m,
            "spacing_m": self.spacing_m,
            "min_wavelength_m": self.min_wavelength_m,
            "max_wavelength_m": self.max_wavelength_m,
            "amplitudes": self.amplitudes.value,
            "band_variance_m2": float(band_variance_m2(self.spectrum, lo, hi)),
            "generator": "numpy default_rng (PCG64), irfft, quintic Hermite",
            "numpy_version": np.__version__,
        }


def check_on_road(distance_m, length_m: float, road_name: str) -> np.ndarray:
    """``distance_m`` as a float array, or ``ValueError`` if any is outside [0, length_m]."""
    s = np.asarray(distance_m, dtype=float)
    bad = ~((s >= 0.0) & (s <= length_m))  # NaN counts as bad
    if np.any(bad):
        worst = s[bad].flat[0]
        raise ValueError(
            f"distance_m = {worst!r} ({np.count_nonzero(bad)} value(s)) is outside the "
            f"{road_name} [0, {length_m!r}] m; it is not extended or clamped. A ride of "
            f"duration T at speed V needs length_m >= V T + (a + b), with the rear wheel, "
            f"(a + b) behind the front one, at s >= 0 from the start"
        )
    return s


def _hermite(knots, dx: float, s: np.ndarray, derivative):
    """Quintic Hermite interpolant of (h, h', h'') at knots j dx (``derivative`` 0), or its
    first derivative (1); with ``(0, 1)`` both, as a tuple."""
    h, d, c = knots
    u = s / dx
    i = np.minimum(np.floor(u).astype(np.intp), h.size - 2)
    t = u - i
    t2 = t * t
    j = i + 1
    values = (h[i], h[j], d[i], d[j], c[i], c[j])
    if isinstance(derivative, tuple):
        return tuple(_hermite_sum(values, dx, t, t2, k) for k in derivative)
    return _hermite_sum(values, dx, t, t2, derivative)


def _hermite_sum(values, dx: float, t, t2, derivative: int) -> np.ndarray:
    hi, hj, di, dj, ci, cj = values
    if derivative == 0:
        b0 = 1.0 + t2 * t * (-10.0 + t * (15.0 - 6.0 * t))
        b1 = t + t2 * t * (-6.0 + t * (8.0 - 3.0 * t))
        b2 = 0.5 * t2 * (1.0 + t * (-3.0 + t * (3.0 - t)))
        b4 = t2 * t * (-4.0 + t * (7.0 - 3.0 * t))
        b5 = 0.5 * t2 * t * (1.0 + t * (-2.0 + t))
        b3 = 1.0 - b0
        scale = 1.0
    else:
        b0 = -30.0 * t2 * (1.0 - t) ** 2
        b1 = 1.0 + t2 * (-18.0 + t * (32.0 - 15.0 * t))
        b2 = 0.5 * t * (2.0 + t * (-9.0 + t * (12.0 - 5.0 * t)))
        b4 = t2 * (-12.0 + t * (28.0 - 15.0 * t))
        b5 = 0.5 * t2 * (3.0 + t * (-8.0 + 5.0 * t))
        b3 = -b0
        scale = 1.0 / dx
    out = (hi * b0 + hj * b3) + dx * (di * b1 + dj * b4) + dx * dx * (ci * b2 + cj * b5)
    return out * scale
