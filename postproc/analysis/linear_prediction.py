"""What the linear model predicts: pitch PSDs on a random road, band RMS, gain maps, peaks.

On a road with one-sided temporal PSD G_f(f) [m^2/Hz] at speed V (:mod:`roads.iso8608`,
G_f(f) = G_n(f/V)/V) the linear model of :mod:`models.linear` gives, eq. (6) of the paper,

    G_phi(f)   = |T(j 2 pi f)|^2 G_f(f)          [rad^2/Hz]        (pitch angle)
    G_phi''(f) = (2 pi f)^4 G_phi(f)             [(rad/s^2)^2/Hz]  (pitch acceleration)

The rear wheel's input is the front one delayed, so T already holds both inputs and the
single-road PSD suffices. The simulation (issues 3-4) is compared against the third-octave
band RMS of these PSDs (:func:`predict_band_rms`).

Computation returns data objects (:class:`BandPrediction`, :class:`FrequencySpeedMap`,
:class:`PeakTable`); :mod:`porpoise.postproc.figures` draws them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from porpoise.models import (
    Vehicle,
    axle_transfer_functions,
    coupling_coefficient,
    exact_geometry_transmittance,
    modes,
    transmittance,
)
from porpoise.roads import RoadSpectrum, harmonic_disc_gain

from .third_octave import ThirdOctaveBands, band_rms_from_function

__all__ = [
    "WHEELBASE_ZERO_RESIDUAL",
    "BandPrediction",
    "FrequencySpeedMap",
    "PeakTable",
    "amplitude_map",
    "geometry_ratio",
    "peak_table",
    "pitch_acceleration_psd",
    "pitch_psd",
    "pitch_psd_map",
    "predict_band_rms",
    "wheelbase_residual",
    "wheelbase_zeros_are_exact",
]

#: Below this :func:`wheelbase_residual` the lines f = nV/(a+b) are (near) zeros of |T|; above
#: it they are only a filter. The bundled vehicles lie either side by far (over 0.2-10 Hz):
#: base and v3-v5 0.053-0.104, v1 and v2 (coupling s of +-40 1/(m s^2), Tab. 2) 0.963-0.971.
WHEELBASE_ZERO_RESIDUAL = 0.25


def pitch_psd(vehicle: Vehicle, road: RoadSpectrum, freq_hz, speed_m_s) -> np.ndarray:
    """Pitch angle PSD |T|^2 G_f(f) [rad^2/Hz] (eq. 6), broadcast over ``freq_hz`` x speed.

    Parameters
    ----------
    vehicle : Vehicle
    road : RoadSpectrum
    freq_hz : array_like
        Temporal frequency [Hz], > 0 (the road PSD diverges at 0).
    speed_m_s : array_like
        Speed [m/s], > 0; broadcast against ``freq_hz`` as in :func:`models.linear.transmittance`.
    """
    gain = np.abs(transmittance(vehicle, freq_hz, speed_m_s))
    return gain * gain * road.temporal_psd_m2_hz(freq_hz, speed_m_s)


def pitch_acceleration_psd(vehicle: Vehicle, road: RoadSpectrum, freq_hz, speed_m_s):
    """Pitch acceleration PSD (2 pi f)^4 |T|^2 G_f(f) [(rad/s^2)^2/Hz]; as :func:`pitch_psd`."""
    w = 2.0 * np.pi * np.asarray(freq_hz, dtype=float)
    return w**4 * pitch_psd(vehicle, road, freq_hz, speed_m_s)


def wheelbase_residual(vehicle: Vehicle, freq_hz) -> float:
    """How far |T| stays from zero where the wheelbase is a whole number of wavelengths.

    There both axles see the same input, T = PHI/X1 + PHI/X2 (eqs. 1-5), which vanishes only
    if the rear axle's pitch response cancels the front one's; the residual is
    max over ``freq_hz`` of |PHI/X1 + PHI/X2| / (|PHI/X1| + |PHI/X2|) [1]: 0 for exact zeros,
    1 for no cancellation at all.

    Parameters
    ----------
    vehicle : Vehicle
    freq_hz : (n,) array_like
        Frequencies [Hz] > 0 at which the lines are drawn.
    """
    tf = axle_transfer_functions(vehicle, _check_axis("freq_hz", freq_hz))
    front, rear = tf["pitch_x1"], tf["pitch_x2"]
    return float(np.max(np.abs(front + rear) / (np.abs(front) + np.abs(rear))))


def wheelbase_zeros_are_exact(vehicle: Vehicle, freq_hz) -> bool:
    """True when the lines f = nV/(a+b) are zeros of |T| ("wheelbase zeros"), False when the
    vehicle's asymmetry leaves pitch there ("wheelbase filter"); see
    :data:`WHEELBASE_ZERO_RESIDUAL`."""
    return wheelbase_residual(vehicle, freq_hz) < WHEELBASE_ZERO_RESIDUAL


def geometry_ratio(
    vehicle: Vehicle,
    freq_hz: float,
    speed_m_s: float,
    amplitude_m: float,
    *,
    disc: bool,
    exact: bool = False,
) -> float:
    """The linear pitch amplitude with a model's contact geometry over |T| A [1].

    What a model's contact geometry alone changes of a ride's steady amplitude, to first order:

    - ``disc``: each wheel of radius R_i meets the effective road of a rigid disc, whose first
      harmonic on a sine of amplitude A at wavelength V / f is g_i A sin(...)
      (:func:`~porpoise.roads.harmonic_disc_gain`, real: no phase shift), the rear one's
      delayed as the road's: at the input frequency the linear model answers
      |H1 g1 + H2 g2 e^(-jw(a+b)/V)| A instead of |T| A (H_i the axle transfer functions,
      eqs. (1)-(2)); g1 = g2 = g gives g. Exact for the drive mode with ``wheel_radius``
      (vertical forces): within 0.13 % of its rides on a 15 mm road that the discs filter to
      50-92 % (tests/test_drive.py).
    - ``exact``: the tyre forces at the wheel centres along the road normal (the drive mode's
      ``horizontal_forces``, the Fiala mode): :func:`~porpoise.models.exact_geometry_transmittance`
      with those gains, its slope moment where the force follows a disc's normal. First order
      in the road slope: within 0.05 % of the rides on a 1 mm road, 2-5 % off on a 15 mm road
      of wavelength 0.4-0.8 m (slopes up to 0.12).

    The remainder of a difference between a model and the rig, measured against this ratio,
    is what the model adds beyond its contact geometry (and that geometry's higher orders).

    Parameters
    ----------
    vehicle : Vehicle
        Its axles' ``wheel_radius_m`` are the discs'.
    freq_hz : float
        Input frequency [Hz], > 0.
    speed_m_s : float
        Speed [m/s], > 0.
    amplitude_m : float
        Road amplitude A [m], >= 0 (the filtering depends on it: the disc bridges troughs
        whose curvature A (2 pi f / V)^2 exceeds 1 / R).
    disc, exact : bool

    Returns
    -------
    float
        1 for a point contact with vertical forces (the rig); nan where |T| is 0 (an exact
        wheelbase zero: no amplitude to compare).
    """
    lam = speed_m_s / freq_hz
    g1 = g2 = 1.0
    if disc:
        r1, r2 = vehicle.front.wheel_radius_m, vehicle.rear.wheel_radius_m
        g1 = harmonic_disc_gain(amplitude_m, lam, r1)
        g2 = g1 if r2 == r1 else harmonic_disc_gain(amplitude_m, lam, r2)
    point = abs(transmittance(vehicle, freq_hz, speed_m_s))
    if point == 0.0:
        return float("nan")
    if exact:
        return abs(
            exact_geometry_transmittance(
                vehicle, freq_hz, speed_m_s, input_gains=(g1, g2), slope_moment=disc
            )
        ) / float(point)
    tf = axle_transfer_functions(vehicle, freq_hz)
    delay = np.exp(-2j * np.pi * freq_hz * vehicle.wheelbase_m / speed_m_s)
    return float(abs(g1 * tf["pitch_x1"] + g2 * tf["pitch_x2"] * delay) / point)


def _check_axis(name: str, values, *, positive: bool = True) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or arr.size < 1 or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite 1-D array with at least one value")
    if positive and np.any(arr <= 0.0):
        raise ValueError(f"{name} = {float(arr[arr <= 0.0][0])!r} is out of range; allowed: > 0")
    if np.any(np.diff(arr) <= 0.0):
        raise ValueError(f"{name} must be strictly increasing")
    return arr


@dataclass(frozen=True)
class BandPrediction:
    """Third-octave band RMS of pitch angle and acceleration predicted by the linear model.

    Attributes
    ----------
    vehicle_name : str
    bands : ThirdOctaveBands
    speed_m_s : (n_speeds,) ndarray
        Speeds [m/s].
    pitch_rms_rad : (n_speeds, n_bands) ndarray
        Band RMS of pitch angle [rad].
    pitch_acceleration_rms_rad_s2 : (n_speeds, n_bands) ndarray
        Band RMS of pitch acceleration [rad/s^2].
    """

    vehicle_name: str
    bands: ThirdOctaveBands
    speed_m_s: np.ndarray
    pitch_rms_rad: np.ndarray
    pitch_acceleration_rms_rad_s2: np.ndarray

    def __post_init__(self) -> None:
        shape = (self.speed_m_s.size, self.bands.n_bands)
        for name in ("pitch_rms_rad", "pitch_acceleration_rms_rad_s2"):
            if getattr(self, name).shape != shape:
                raise ValueError(f"{name} has shape {getattr(self, name).shape}; needs {shape}")


def predict_band_rms(
    vehicle: Vehicle,
    road: RoadSpectrum,
    speed_m_s,
    bands: ThirdOctaveBands | None = None,
) -> BandPrediction:
    """Third-octave band RMS of the predicted pitch PSDs, integrated finely within each band.

    Composite Gauss-Legendre (8 nodes per sub-interval) with sub-intervals no wider than
    0.05 Hz (a quarter of the pitch resonance's half-power width) and a quarter of the period
    V/(a+b) in f of the wheelbase interference, so the band integrals are exact to ~1e-10.

    Parameters
    ----------
    vehicle : Vehicle
    road : RoadSpectrum
    speed_m_s : float or (n_speeds,) array_like
        Speeds [m/s], > 0, increasing.
    bands : ThirdOctaveBands, optional
        Default ``ThirdOctaveBands.standard()`` (0.5 ... 20 Hz).
    """
    bands = ThirdOctaveBands.standard() if bands is None else bands
    v = _check_axis("speed_m_s", np.atleast_1d(speed_m_s))
    h_hz = min(0.05, 0.25 * v[0] / vehicle.wheelbase_m)
    widest_hz = float(np.max(bands.upper_hz - bands.lower_hz))
    n_sub = max(8, int(np.ceil(widest_hz / h_hz)))

    def angle(f):
        return pitch_psd(vehicle, road, f[None, :], v[:, None])

    def accel(f):
        return pitch_acceleration_psd(vehicle, road, f[None, :], v[:, None])

    return BandPrediction(
        vehicle_name=vehicle.name,
        bands=bands,
        speed_m_s=v,
        pitch_rms_rad=band_rms_from_function(bands, angle, n_sub=n_sub),
        pitch_acceleration_rms_rad_s2=band_rms_from_function(bands, accel, n_sub=n_sub),
    )


@dataclass(frozen=True)
class FrequencySpeedMap:
    """A real quantity on a frequency x speed grid (Figs. 2-3 of the paper).

    Attributes
    ----------
    vehicle_name : str
    quantity : str
        What ``values`` is, e.g. "pitch gain |T|" or "pitch PSD".
    units : str
        Units of ``values``, e.g. "rad/m" or "rad^2/Hz".
    freq_hz : (n_freq,) ndarray
        Frequencies [Hz], increasing.
    speed_m_s : (n_speeds,) ndarray
        Speeds [m/s], increasing.
    values : (n_freq, n_speeds) ndarray
    wheelbase_m : float
        a + b [m], for the wheelbase-zero lines f = n V/(a+b).
    """

    vehicle_name: str
    quantity: str
    units: str
    freq_hz: np.ndarray
    speed_m_s: np.ndarray
    values: np.ndarray
    wheelbase_m: float

    def __post_init__(self) -> None:
        _check_axis("freq_hz", self.freq_hz, positive=False)
        _check_axis("speed_m_s", self.speed_m_s)
        shape = (self.freq_hz.size, self.speed_m_s.size)
        if self.values.shape != shape:
            raise ValueError(
                f"values has shape {self.values.shape}; needs (n_freq, n_speeds) {shape}"
            )
        if not self.wheelbase_m > 0.0:
            raise ValueError(f"wheelbase_m = {self.wheelbase_m!r} is out of range; allowed: > 0")

    def grid_peak_per_speed(self) -> tuple[np.ndarray, np.ndarray]:
        """Largest value on the grid at each speed and its frequency: (freq_hz, value)."""
        i = np.argmax(self.values, axis=0)
        return self.freq_hz[i], self.values[i, np.arange(self.speed_m_s.size)]

    def long_form(self) -> np.ndarray:
        """(n_freq * n_speeds, 3) ndarray of rows (freq_hz, speed_m_s, value), freq fastest."""
        f, v = np.meshgrid(self.freq_hz, self.speed_m_s, indexing="ij")
        return np.column_stack([f.T.ravel(), v.T.ravel(), self.values.T.ravel()])


def amplitude_map(vehicle: Vehicle, freq_hz, speed_m_s) -> FrequencySpeedMap:
    """|T(j 2 pi f)| [rad/m] on the grid ``freq_hz`` x ``speed_m_s`` (Fig. 2)."""
    f = _check_axis("freq_hz", freq_hz, positive=False)
    v = _check_axis("speed_m_s", speed_m_s)
    gain = np.abs(transmittance(vehicle, f[:, None], v[None, :]))
    return FrequencySpeedMap(
        vehicle.name, "pitch gain |T|", "rad/m", f, v, gain, vehicle.wheelbase_m
    )


def pitch_psd_map(vehicle: Vehicle, road: RoadSpectrum, freq_hz, speed_m_s) -> FrequencySpeedMap:
    """Pitch PSD [rad^2/Hz] on the grid ``freq_hz`` x ``speed_m_s`` on ``road`` (Fig. 3)."""
    f = _check_axis("freq_hz", freq_hz)
    v = _check_axis("speed_m_s", speed_m_s)
    psd = pitch_psd(vehicle, road, f[:, None], v[None, :])
    return FrequencySpeedMap(vehicle.name, "pitch PSD", "rad^2/Hz", f, v, psd, vehicle.wheelbase_m)


def _refined_peak(vehicle: Vehicle, speed: float, f_grid: np.ndarray) -> tuple[float, float]:
    """Frequency [Hz] and value [rad/m] of the largest |T| at one speed, grid then Brent."""
    gain = np.abs(transmittance(vehicle, f_grid, speed))
    i = int(np.argmax(gain))
    lo, hi = f_grid[max(i - 1, 0)], f_grid[min(i + 1, f_grid.size - 1)]
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(
        lambda f: -abs(transmittance(vehicle, f, speed)),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-8},
    )
    if -res.fun < gain[i]:  # the peak is at the grid's end
        return float(f_grid[i]), float(gain[i])
    return float(res.x), float(-res.fun)


@dataclass(frozen=True)
class PeakTable:
    """Natural frequencies, coupling and the peak pitch gain per speed of one vehicle.

    Attributes
    ----------
    vehicle_name : str
    bounce_hz, pitch_hz : float
        Undamped natural frequencies of the bounce- and pitch-dominated modes [Hz].
    coupling_s : float
        Coupling coefficient s of eq. (7) [1/(m s^2)].
    speed_m_s : (n,) ndarray
        Speeds [m/s].
    peak_freq_hz, peak_gain_rad_m : (n,) ndarray
        Frequency [Hz] of the largest |T| in the frequency range at each speed, and |T| there
        [rad/m].
    resonance_hz, resonance_speed_m_s, resonance_gain_rad_m : float
        The pitch resonance: the largest |T| over frequency and speed (in the speed range),
        where it is [Hz, m/s] and its value [rad/m].
    """

    vehicle_name: str
    bounce_hz: float
    pitch_hz: float
    coupling_s: float
    speed_m_s: np.ndarray
    peak_freq_hz: np.ndarray
    peak_gain_rad_m: np.ndarray
    resonance_hz: float
    resonance_speed_m_s: float
    resonance_gain_rad_m: float


def peak_table(
    vehicle: Vehicle, speed_m_s, f_lo_hz: float = 0.2, f_hi_hz: float | None = None
) -> PeakTable:
    """Peak gain and its frequency per speed (grid of 0.005 Hz refined by Brent's method), and
    the pitch resonance maximised over speed between ``speed_m_s[0]`` and ``speed_m_s[-1]``.

    ``f_hi_hz`` defaults to 10 Hz or twice the higher undamped mode's frequency, whichever is
    larger, so that the resonance lies inside the search (a stiff vehicle's 57 Hz pitch mode
    was reported as a "resonance" at the 10 Hz edge)."""
    v = _check_axis("speed_m_s", np.atleast_1d(speed_m_s))
    m = modes(vehicle)
    if f_hi_hz is None:
        f_hi_hz = max(10.0, 2.0 * float(np.max(m.freq_hz)))
    if not 0.0 < f_lo_hz < f_hi_hz:
        raise ValueError(f"f_lo_hz, f_hi_hz = {f_lo_hz!r}, {f_hi_hz!r}; allowed: 0 < lo < hi")
    f_grid = np.linspace(f_lo_hz, f_hi_hz, int(round((f_hi_hz - f_lo_hz) / 0.005)) + 1)
    peaks = np.array([_refined_peak(vehicle, s, f_grid) for s in v])
    # The resonance over speed: scan a fine speed grid, then Brent on the best bracket.
    v_scan = np.linspace(v[0], v[-1], max(2, int(np.ceil((v[-1] - v[0]) / 0.05)) + 1))
    scan = np.array([_refined_peak(vehicle, s, f_grid)[1] for s in v_scan])
    j = int(np.argmax(scan))
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(
        lambda s: -_refined_peak(vehicle, s, f_grid)[1],
        bounds=(v_scan[max(j - 1, 0)], v_scan[min(j + 1, v_scan.size - 1)]),
        method="bounded",
        options={"xatol": 1e-6},
    )
    v_res = float(res.x) if -res.fun >= scan[j] else float(v_scan[j])
    f_res, g_res = _refined_peak(vehicle, v_res, f_grid)
    return PeakTable(
        vehicle_name=vehicle.name,
        bounce_hz=m.frequency_of("bounce"),
        pitch_hz=m.frequency_of("pitch"),
        coupling_s=coupling_coefficient(vehicle),
        speed_m_s=v,
        peak_freq_hz=peaks[:, 0],
        peak_gain_rad_m=peaks[:, 1],
        resonance_hz=f_res,
        resonance_speed_m_s=v_res,
        resonance_gain_rad_m=g_res,
    )
