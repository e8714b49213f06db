"""Elasticities of the pitch ride: which vehicle parameter matters, by how much, at which speed.

The elasticity of a positive quantity Q with respect to a parameter p is

    E_p = d ln Q / d ln p      (per cent change of Q per per cent change of p),

computed here from the linear model (eq. 6 of the paper, :mod:`.linear_prediction`)
on a random road of power-law PSD, at each speed, for

- Q = the peak pitch PSD, max over f of G_phi(f) = |T(j 2 pi f)|^2 G_f(f) [rad^2/Hz], the
  quantity of the paper's Figs. 4-5;
- Q = the broadband pitch RMS (all third-octave bands together) and each band's RMS [rad].

Parameters p are m, J, k1, k2, c1, c2, a, b (each alone, the others fixed); the three
geometric families that take a and b apart (moving a alone changes both where the centre of
gravity sits and how long the wheelbase is):

- ``cg_position``: the centre of gravity moved along a fixed wheelbase, a -> a e^h,
  b = (a + b) - a (E = d ln Q / d ln a at fixed a + b);
- ``wheelbase``: a and b scaled together, a/b and J fixed (E = d ln Q / d ln (a + b));
- ``pitch_inertia_fixed_frequency``: a moved (b fixed) with J adjusted so that the uncoupled
  pitch frequency sqrt((k1 a^2 + k2 b^2) / J) stays, J -> J (k1 a'^2 + k2 b^2) / (k1 a^2 +
  k2 b^2) (E = d ln Q / d ln a along that family): what a does besides tuning the pitch
  frequency, which J does too;

and the coupling
coefficient s of eq. (7) "at constant pitch stiffness as in Tab. 2": the one-parameter family
of :func:`coupling_family`, which changes k1 and k2 (and c1, c2 with them, c_i / k_i fixed)
so that s changes while k1 a^2 + k2 b^2 stays the same. The base vehicle has s = -0.86
1/(m s^2), nearly zero, so d ln Q / d ln s would measure the change per per cent of an
almost-zero number. Instead s is measured in units of s_ref = (k1 a + k2 b) / (2 J)
(:func:`coupling_scale`, 42.67 1/(m s^2) for the base vehicle), the size of each axle's term
in s = (k1 a - k2 b) / J, and

    E_s = d ln Q / d (s / s_ref).

A change of s by s_ref is what a 100 % change of one axle's moment k_i a_i would give; it is
also the step the paper takes: its versions 1 and 2 lie at (s - s_base) / s_ref = +0.93 and
-0.96. So E_s is on the same footing as E_k1, E_k2.

Numerics: central differences in ln p (in s / s_ref for s) with step h = 2.5e-4 (default).
Their error is c h^2 (truncation); measured by comparison with h = 5e-4 and 1e-3 on the base
vehicle over 1-15 m/s (the error falls 4x per halving), c h^2 is below 1e-5 for the peak PSD
and the broadband RMS and below 5e-4 in the worst band (a band at 1 m/s that holds many
wheelbase zeros). The quantities are computed to ~1e-13 relative (Brent's method to 1e-9 Hz
for the peak, whose value error is quadratic in that; fixed Gauss-Legendre nodes for the
bands), so round-off adds ~1e-13 / h = 4e-10. The peak over
frequency is a maximum of local maxima: where two local maxima have nearly the same height
the maximum has a kink and its elasticity jumps; :attr:`Elasticities.peak_switch` flags the
speeds where the two evaluations found their maxima at different local maxima.

The three families are directions in (a, b, J), so the chain rule ties them to the single
parameters exactly: E_cg = E_a - (a / b) E_b, E_wheelbase = E_a + E_b and E_fixed frequency =
E_a + (2 k1 a^2 / (k1 a^2 + k2 b^2)) E_J (tests).

Closed-form checks (tests): scaling m, J, k1, k2, c1, c2 all by one factor leaves T(jw)
unchanged, so E_m + E_J + E_k1 + E_k2 + E_c1 + E_c2 = 0 for every quantity here; scaling the
lengths a, b by lambda, J by lambda^2 and the speed V by lambda gives T / lambda and a road
PSD times lambda^(w-1), so E_a + E_b + 2 E_J + E_V = w - 3 for the PSD and (w - 3)/2 for
the RMS (:func:`speed_elasticity` gives E_V).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, replace

import numpy as np

from porpoise.models import Vehicle, axle_transfer_functions, coupling_coefficient
from porpoise.roads import RoadSpectrum

from .linear_prediction import pitch_psd
from .third_octave import ThirdOctaveBands, band_rms_from_function

__all__ = [
    "DEFAULT_LOG_STEP",
    "SENSITIVITY_SPEEDS_M_S",
    "SensitivityTable",
    "Elasticities",
    "Parameter",
    "Ranking",
    "RideQuantities",
    "central_elasticity",
    "coupling_family",
    "coupling_scale",
    "elasticities",
    "perturbed",
    "ride_quantities",
    "TABLE_ROWS",
    "sensitivity_table",
    "sensitivity_verdict",
    "speed_elasticity",
]

DEFAULT_LOG_STEP = 2.5e-4
#: The one speed grid of every sensitivity number (study, report, README, docs): 1-15 m/s
#: every 0.25 m/s. It resolves the wheelbase cancellations of the pitch resonance
#: (V = f (a + b) / n: 5.3, 2.7, 1.8 m/s for the base vehicle), where the elasticities
#: change sign within 0.5 m/s; integer speeds alone would weigh them by chance (E_a of the
#: base vehicle averages 6.08 on 1-12 m/s in 1 m/s steps, 4.80 on this grid).
SENSITIVITY_SPEEDS_M_S = tuple(1.0 + 0.25 * i for i in range(57))
_PEAK_GRID_HZ = 0.005  # grid before Brent: 1/20 of the pitch resonance's half-power width
_PEAK_SWITCH_HZ = 0.05  # a smooth shift of the maximum is ~h f = 2e-3 Hz; a switch is more


class Parameter(enum.Enum):
    """Vehicle parameters of the sensitivity study (value = the paper's symbol)."""

    M = "m"
    J = "J"
    K1 = "k1"
    K2 = "k2"
    C1 = "c1"
    C2 = "c2"
    A = "a"
    B = "b"
    S = "s"
    CG_POSITION = "cg_position"
    WHEELBASE = "wheelbase"
    PITCH_INERTIA_FIXED_FREQUENCY = "pitch_inertia_fixed_frequency"

    @property
    def description(self) -> str:
        return _DESCRIPTIONS[self]

    @property
    def symbol(self) -> str:
        """Short label for plots: the paper's symbol, or "cg", "L", "a|f" for the families."""
        return _SYMBOLS.get(self, self.value)


_DESCRIPTIONS = {
    Parameter.M: "mass m [kg]",
    Parameter.J: "pitch inertia J [kg m^2]",
    Parameter.K1: "front tyre stiffness k1 [N/m]",
    Parameter.K2: "rear tyre stiffness k2 [N/m]",
    Parameter.C1: "front tyre damping c1 [N s/m]",
    Parameter.C2: "rear tyre damping c2 [N s/m]",
    Parameter.A: "front axle distance a [m]",
    Parameter.B: "rear axle distance b [m]",
    Parameter.S: "coupling s at constant pitch stiffness (Tab. 2), per s_ref",
    Parameter.CG_POSITION: "CG position at fixed wheelbase (per ln a, b = L - a)",
    Parameter.WHEELBASE: "wheelbase a + b, a/b and J fixed",
    Parameter.PITCH_INERTIA_FIXED_FREQUENCY: "a with J keeping sqrt((k1a^2+k2b^2)/J)",
}


_SYMBOLS = {
    Parameter.CG_POSITION: "cg",
    Parameter.WHEELBASE: "L",
    Parameter.PITCH_INERTIA_FIXED_FREQUENCY: "a|f",
}


def coupling_scale(vehicle: Vehicle) -> float:
    """s_ref = (k1 a + k2 b) / (2 J) [1/(m s^2)]: the size of each axle's term in eq. (7)."""
    return (vehicle.k1 * vehicle.a + vehicle.k2 * vehicle.b) / (2.0 * vehicle.J)


def coupling_family(vehicle: Vehicle, coupling_s: float) -> Vehicle:
    """The vehicle with coupling coefficient s changed at constant pitch stiffness (Tab. 2).

    Solves k1 a - k2 b = s J and k1 a^2 + k2 b^2 = P (P of ``vehicle``)::

        k1 = (P + b s J) / (a (a + b)),    k2 = (P - a s J) / (b (a + b)),

    and keeps each axle's c_i / k_i, as the paper changed the damping "proportionally".
    m, J, a, b are unchanged. With the base vehicle this gives versions 1 and 2 of Tab. 2.

    Parameters
    ----------
    vehicle : Vehicle
        Needs a > 0 and b > 0.
    coupling_s : float
        The new s [1/(m s^2)], between -P / (b J) and P / (a J) (both k_i > 0).
    """
    a, b, J = vehicle.a, vehicle.b, vehicle.J
    if not (a > 0.0 and b > 0.0):
        raise ValueError(f"coupling_family needs a > 0 and b > 0; got a = {a!r}, b = {b!r}")
    p = vehicle.k1 * a * a + vehicle.k2 * b * b
    lo, hi = -p / (b * J), p / (a * J)
    if not lo < coupling_s < hi:
        raise ValueError(
            f"coupling_s = {coupling_s!r} is out of range; allowed: {lo:.6g} < s < {hi:.6g} "
            "1/(m s^2) (both tyre stiffnesses > 0 at constant pitch stiffness)"
        )
    k1 = (p + b * coupling_s * J) / (a * (a + b))
    k2 = (p - a * coupling_s * J) / (b * (a + b))
    front = replace(
        vehicle.front, tyre_stiffness_n_m=k1, tyre_damping_n_s_m=vehicle.c1 * k1 / vehicle.k1
    )
    rear = replace(
        vehicle.rear, tyre_stiffness_n_m=k2, tyre_damping_n_s_m=vehicle.c2 * k2 / vehicle.k2
    )
    return replace(vehicle, front=front, rear=rear)


def perturbed(vehicle: Vehicle, parameters, step: float) -> Vehicle:
    """The vehicle with ``parameters`` changed by ``step``.

    Parameters
    ----------
    vehicle : Vehicle
    parameters : Parameter or tuple of Parameter
        Changed together (e.g. ``(Parameter.C1, Parameter.C2)`` for "the tyre damping").
    step : float
        Change in ln p: p -> p exp(step); for :attr:`Parameter.S` the change in s / s_ref:
        s -> s + step * s_ref, with s_ref = :func:`coupling_scale` of ``vehicle``; for the
        geometric families (module docstring) the change in ln a (``cg_position``,
        ``pitch_inertia_fixed_frequency``) or ln (a + b) (``wheelbase``).
    """
    params = (parameters,) if isinstance(parameters, Parameter) else tuple(parameters)
    scale = float(np.exp(step))
    out = vehicle
    for p in params:
        if p is Parameter.S:
            s_new = coupling_coefficient(out) + step * coupling_scale(vehicle)
            out = coupling_family(out, s_new)
        elif p is Parameter.M:
            out = replace(out, mass_kg=out.mass_kg * scale)
        elif p is Parameter.J:
            out = replace(out, pitch_inertia_kg_m2=out.pitch_inertia_kg_m2 * scale)
        elif p is Parameter.CG_POSITION:
            a = out.a * scale
            out = _axles(out, a, out.a + out.b - a)
        elif p is Parameter.WHEELBASE:
            out = _axles(out, out.a * scale, out.b * scale)
        elif p is Parameter.PITCH_INERTIA_FIXED_FREQUENCY:
            moved = _axles(out, out.a * scale, out.b)
            ratio = _pitch_stiffness(moved) / _pitch_stiffness(out)
            out = replace(moved, pitch_inertia_kg_m2=out.pitch_inertia_kg_m2 * ratio)
        else:
            side = "front" if p in (Parameter.K1, Parameter.C1, Parameter.A) else "rear"
            axle = getattr(out, side)
            field = {
                Parameter.K1: "tyre_stiffness_n_m",
                Parameter.K2: "tyre_stiffness_n_m",
                Parameter.C1: "tyre_damping_n_s_m",
                Parameter.C2: "tyre_damping_n_s_m",
                Parameter.A: "distance_m",
                Parameter.B: "distance_m",
            }[p]
            axle = replace(axle, **{field: getattr(axle, field) * scale})
            out = replace(out, **{side: axle})
    return out


def _axles(vehicle: Vehicle, a: float, b: float) -> Vehicle:
    """The vehicle with axle distances a (front) and b (rear) [m]."""
    if not (a > 0.0 and b > 0.0):
        raise ValueError(f"a = {a!r}, b = {b!r} m are out of range; allowed: both > 0")
    return replace(
        vehicle,
        front=replace(vehicle.front, distance_m=a),
        rear=replace(vehicle.rear, distance_m=b),
    )


def _pitch_stiffness(vehicle: Vehicle) -> float:
    """k1 a^2 + k2 b^2 [N m/rad]: the pitch stiffness about the centre of gravity."""
    return vehicle.k1 * vehicle.a**2 + vehicle.k2 * vehicle.b**2


@dataclass(frozen=True)
class RideQuantities:
    """The quantities whose elasticities are taken, for one vehicle, at each speed.

    Attributes
    ----------
    speed_m_s : (n_speeds,) ndarray
        Speeds [m/s].
    peak_psd_rad2_hz : (n_speeds,) ndarray
        max over ``peak_band_hz`` of the pitch PSD G_phi(f) [rad^2/Hz].
    peak_freq_hz : (n_speeds,) ndarray
        Frequency of that maximum [Hz].
    band_rms_rad : (n_speeds, n_bands) ndarray
        Third-octave band RMS of pitch [rad].
    peak_at_range_end : (n_speeds,) ndarray of bool
        The maximum lies at an end of the searched range, not at a resonance: where the
        wheelbase filter cancels the resonance, the quasi-static road-slope response at the
        lowest frequency searched is the largest.
    """

    speed_m_s: np.ndarray
    peak_psd_rad2_hz: np.ndarray
    peak_freq_hz: np.ndarray
    band_rms_rad: np.ndarray
    peak_at_range_end: np.ndarray

    @property
    def broadband_rms_rad(self) -> np.ndarray:
        """(n_speeds,) ndarray: pitch RMS over all the bands together [rad]."""
        return np.sqrt(np.sum(self.band_rms_rad**2, axis=-1))


def _peak(vehicle, road, speed, f_grid) -> tuple[float, float]:
    """(frequency [Hz], value [rad^2/Hz]) of the largest pitch PSD at one speed, by Brent's
    method: the simple path that :func:`_peaks` is tested against."""
    psd = pitch_psd(vehicle, road, f_grid, speed)
    i = int(np.argmax(psd))
    if i in (0, f_grid.size - 1):  # a maximum at the end of the range
        return float(f_grid[i]), float(psd[i])
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(
        lambda f: -float(pitch_psd(vehicle, road, f, speed)),
        bounds=(f_grid[i - 1], f_grid[i + 1]),
        method="bounded",
        options={"xatol": 1e-9},
    )
    return (float(res.x), -float(res.fun)) if -res.fun >= psd[i] else (float(f_grid[i]), psd[i])


# The road PSD on a (speed x frequency) grid is the same for every vehicle, the wheelbase
# delay exp(-jw (a+b)/V) for every vehicle of one wheelbase: an elasticity table evaluates
# both ~30 times per vehicle on the same grids, and they are 70 % of the cost.
_ROAD_CACHE: dict = {}
_DELAY_CACHE: dict = {}
_CACHE_SIZE = 4


def _cached(cache: dict, key, make):
    if key not in cache:
        if len(cache) >= _CACHE_SIZE:
            cache.pop(next(iter(cache)))
        cache[key] = make()
    return cache[key]


def _grid_psd(vehicle: Vehicle, road: RoadSpectrum, f: np.ndarray, v: np.ndarray):
    """(n_speeds, n_freq) pitch PSD |T|^2 G_f on the grid ``v`` x ``f``, bit for bit what
    ``pitch_psd(vehicle, road, f[None, :], v[:, None])`` gives (the same arithmetic as
    :func:`models.transmittance`), with the road PSD and the delay factor reused."""
    grid = (f.size, hash(f.tobytes()), hash(v.tobytes()))
    ff, vv = f[None, :], v[:, None]
    g = _cached(_ROAD_CACHE, (*grid, road), lambda: road.temporal_psd_m2_hz(ff, vv))

    def delay():
        phase = ff * (2.0 * np.pi * vehicle.wheelbase_m) / vv
        out = np.empty(phase.shape, dtype=complex)
        np.cos(phase, out=out.real)
        np.sin(phase, out=out.imag)
        np.negative(out.imag, out=out.imag)
        return out

    d = _cached(_DELAY_CACHE, (*grid, vehicle.wheelbase_m), delay)
    tf = axle_transfer_functions(vehicle, ff)
    t = d * tf["pitch_x2"]
    t += tf["pitch_x1"]
    gain = np.abs(t)
    return gain * gain * g


_GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0
_PEAK_XTOL_HZ = 1e-10


def _peaks(vehicle, road, speeds: np.ndarray, f_grid: np.ndarray) -> np.ndarray:
    """(n_speeds, 2) frequency [Hz] and value [rad^2/Hz] of the largest pitch PSD per speed.

    The grid maximum at every speed at once, then a golden-section search on its two
    neighbouring cells, all speeds together (one PSD evaluation per iteration for all of
    them; 38 iterations take the 0.01 Hz bracket below 1e-10 Hz, where the value's error,
    quadratic in it, is ~1e-18 relative). A maximum at the grid's end is kept as it is.
    """
    psd = _grid_psd(vehicle, road, f_grid, speeds)
    rows = np.arange(speeds.size)
    i = np.argmax(psd, axis=1)
    best_f, best = f_grid[i], psd[rows, i]
    inner = (i > 0) & (i < f_grid.size - 1)
    if np.any(inner):
        v = speeds[inner]
        a = f_grid[np.maximum(i[inner] - 1, 0)]
        b = f_grid[np.minimum(i[inner] + 1, f_grid.size - 1)]
        c = b - _GOLDEN * (b - a)
        d = a + _GOLDEN * (b - a)
        fc, fd = pitch_psd(vehicle, road, c, v), pitch_psd(vehicle, road, d, v)
        n_iter = int(np.ceil(np.log(_PEAK_XTOL_HZ / np.max(b - a)) / np.log(_GOLDEN)))
        for _ in range(n_iter):
            left = fc > fd  # the maximum is in [a, d], else in [c, b]
            kept, f_kept = np.where(left, c, d), np.where(left, fc, fd)
            a, b = np.where(left, a, c), np.where(left, d, b)
            probe = np.where(left, b - _GOLDEN * (b - a), a + _GOLDEN * (b - a))
            fp = pitch_psd(vehicle, road, probe, v)
            c, fc = np.where(left, probe, kept), np.where(left, fp, f_kept)
            d, fd = np.where(left, kept, probe), np.where(left, f_kept, fp)
        f_ref = 0.5 * (a + b)
        value = pitch_psd(vehicle, road, f_ref, v)
        better = value >= best[inner]
        idx = np.flatnonzero(inner)[better]
        best_f[idx], best[idx] = f_ref[better], value[better]
    return np.column_stack([best_f, best])


def ride_quantities(
    vehicle: Vehicle,
    road: RoadSpectrum,
    speed_m_s,
    bands: ThirdOctaveBands,
    peak_band_hz: tuple[float, float] = (0.5, 20.0),
    n_sub: int = 96,
) -> RideQuantities:
    """Peak pitch PSD and band RMS of the linear model at each speed.

    Parameters
    ----------
    vehicle : Vehicle
    road : RoadSpectrum
    speed_m_s : (n_speeds,) array_like
        Speeds [m/s], > 0.
    bands : ThirdOctaveBands
    peak_band_hz : (float, float)
        Frequency range [Hz] of the peak search (grid of 0.005 Hz, then a golden-section
        search, :func:`_peaks`).
    n_sub : int
        Gauss-Legendre sub-intervals per band (8 nodes each). The default 96 keeps them below
        0.05 Hz in the widest band up to 20 Hz (4.6 Hz wide), a quarter of the resonance's
        half-power width, as :func:`.linear_prediction.predict_band_rms` does; the
        nodes do not depend on the vehicle, so differences between vehicles are smooth.
    """
    v = np.atleast_1d(np.asarray(speed_m_s, dtype=float))
    lo, hi = peak_band_hz
    f_grid = np.linspace(lo, hi, int(round((hi - lo) / _PEAK_GRID_HZ)) + 1)
    peaks = _peaks(vehicle, road, v, f_grid)
    rms = band_rms_from_function(bands, lambda f: _grid_psd(vehicle, road, f, v), n_sub=n_sub)
    at_end = (peaks[:, 0] <= f_grid[0]) | (peaks[:, 0] >= f_grid[-1])
    return RideQuantities(v, peaks[:, 1], peaks[:, 0], rms, at_end)


def central_elasticity(q_plus: RideQuantities, q_minus: RideQuantities, step: float):
    """Central differences (ln Q+ - ln Q-) / (2 step) of two :class:`RideQuantities`.

    Returns
    -------
    peak_psd, broadband_rms : (n_speeds,) ndarray
    band_rms : (n_speeds, n_bands) ndarray
    peak_switch : (n_speeds,) ndarray of bool
        The two maxima are more than 0.05 Hz apart (different local maxima).
    """

    def d(x_plus, x_minus):
        return (np.log(x_plus) - np.log(x_minus)) / (2.0 * step)

    return (
        d(q_plus.peak_psd_rad2_hz, q_minus.peak_psd_rad2_hz),
        d(q_plus.broadband_rms_rad, q_minus.broadband_rms_rad),
        d(q_plus.band_rms_rad, q_minus.band_rms_rad),
        np.abs(q_plus.peak_freq_hz - q_minus.peak_freq_hz) > _PEAK_SWITCH_HZ,
    )


@dataclass(frozen=True)
class Elasticities:
    """Elasticities of the pitch ride with respect to the vehicle parameters, per speed.

    Attributes
    ----------
    vehicle_name : str
    parameters : tuple of Parameter
        Row order of the arrays (n_params).
    speed_m_s : (n_speeds,) ndarray
        Speeds [m/s].
    bands : ThirdOctaveBands
    log_step : float
        Central-difference step h in ln p (in s / s_ref for s).
    coupling_scale_1_m_s2 : float
        s_ref [1/(m s^2)] of :func:`coupling_scale`: E_s = d ln Q / d (s / s_ref).
    base : RideQuantities
        The quantities of the unperturbed vehicle.
    peak_psd : (n_params, n_speeds) ndarray
        d ln(peak pitch PSD) / d ln p [1].
    broadband_rms : (n_params, n_speeds) ndarray
        d ln(pitch RMS over all bands) / d ln p [1].
    band_rms : (n_params, n_speeds, n_bands) ndarray
        d ln(band pitch RMS) / d ln p [1].
    peak_switch : (n_params, n_speeds) ndarray of bool
        The +h and -h vehicles have their peak at different local maxima (more than 0.05 Hz
        apart): there the peak elasticity is the slope across a kink.
    """

    vehicle_name: str
    parameters: tuple[Parameter, ...]
    speed_m_s: np.ndarray
    bands: ThirdOctaveBands
    log_step: float
    coupling_scale_1_m_s2: float
    base: RideQuantities
    peak_psd: np.ndarray
    broadband_rms: np.ndarray
    band_rms: np.ndarray
    peak_switch: np.ndarray

    def __post_init__(self) -> None:
        if not all(isinstance(p, Parameter) for p in self.parameters):
            raise TypeError(f"parameters = {self.parameters!r} must all be Parameter members")
        if not (np.isfinite(self.log_step) and self.log_step > 0.0):
            raise ValueError(f"log_step = {self.log_step!r} is out of range; allowed: > 0")
        shape = (len(self.parameters), self.speed_m_s.size)
        for name in ("peak_psd", "broadband_rms", "peak_switch"):
            if getattr(self, name).shape != shape:
                raise ValueError(f"{name} has shape {getattr(self, name).shape}; needs {shape}")
        if self.band_rms.shape != shape + (self.bands.n_bands,):
            raise ValueError(
                f"band_rms has shape {self.band_rms.shape}; needs {shape + (self.bands.n_bands,)}"
            )

    def row(self, parameter: Parameter) -> int:
        """Row of ``parameter`` in the arrays."""
        return self.parameters.index(parameter)

    def ranking(self) -> Ranking:
        """Parameters ordered by the mean over speeds of |E| of the peak pitch PSD."""
        peak = np.mean(np.abs(self.peak_psd), axis=1)
        rms = np.mean(np.abs(self.broadband_rms), axis=1)
        order = np.argsort(-peak, kind="stable")
        rms_rank = np.empty(len(self.parameters), dtype=int)
        rms_rank[np.argsort(-rms, kind="stable")] = np.arange(1, len(self.parameters) + 1)
        return Ranking(
            vehicle_name=self.vehicle_name,
            parameters=tuple(self.parameters[i] for i in order),
            mean_abs_peak_psd=peak[order],
            mean_abs_broadband_rms=rms[order],
            rms_rank=rms_rank[order],
            speed_range_m_s=(float(self.speed_m_s[0]), float(self.speed_m_s[-1])),
        )


@dataclass(frozen=True)
class Ranking:
    """Parameters ranked by mean |elasticity| over the speed range.

    Attributes
    ----------
    vehicle_name : str
    parameters : tuple of Parameter
        Ordered by ``mean_abs_peak_psd``, largest first.
    mean_abs_peak_psd, mean_abs_broadband_rms : (n_params,) ndarray
        Mean over the speeds of |E| of the peak pitch PSD and of the broadband pitch RMS [1].
    rms_rank : (n_params,) ndarray of int
        Rank (1 = largest) of each parameter by ``mean_abs_broadband_rms``.
    speed_range_m_s : (float, float)
    """

    vehicle_name: str
    parameters: tuple[Parameter, ...]
    mean_abs_peak_psd: np.ndarray
    mean_abs_broadband_rms: np.ndarray
    rms_rank: np.ndarray
    speed_range_m_s: tuple[float, float]

    def rank_of(self, parameter: Parameter) -> int:
        """Rank (1 = most influential) of ``parameter`` by the peak pitch PSD."""
        return self.parameters.index(parameter) + 1

    def format(self) -> str:
        """The ranking as a fixed-width text table."""
        lo, hi = self.speed_range_m_s
        w = max(3, *(len(p.value) for p in self.parameters))
        lines = [
            f"{self.vehicle_name}: mean |elasticity| over {lo:g}-{hi:g} m/s",
            f"{'rank':>4}  {'p':<{w}} {'peak PSD':>9} {'RMS':>7} {'RMS rank':>8}  description",
        ]
        for i, p in enumerate(self.parameters):
            lines.append(
                f"{i + 1:>4}  {p.value:<{w}} {self.mean_abs_peak_psd[i]:>9.3f} "
                f"{self.mean_abs_broadband_rms[i]:>7.3f} {self.rms_rank[i]:>8d}  {p.description}"
            )
        return "\n".join(lines)


def elasticities(
    vehicle: Vehicle,
    road: RoadSpectrum,
    speed_m_s,
    bands: ThirdOctaveBands | None = None,
    parameters: tuple[Parameter, ...] = tuple(Parameter),
    log_step: float = DEFAULT_LOG_STEP,
    peak_band_hz: tuple[float, float] = (0.5, 20.0),
) -> Elasticities:
    """Elasticities of the peak pitch PSD and of the band pitch RMS, by central differences.

    Parameters
    ----------
    vehicle : Vehicle
    road : RoadSpectrum
        Random road; the elasticities do not depend on its level G_d(n0) (every quantity is
        proportional to it), only on its waviness w.
    speed_m_s : (n_speeds,) array_like
        Speeds [m/s], > 0.
    bands : ThirdOctaveBands, optional
        Default ``ThirdOctaveBands.standard()`` (0.5 ... 20 Hz).
    parameters : tuple of Parameter
        Default all nine.
    log_step : float
        Step h of the central difference in ln p (s / s_ref for s), > 0; see module docstring.
    peak_band_hz : (float, float)
        Range of the peak search [Hz].
    """
    bands = ThirdOctaveBands.standard() if bands is None else bands
    if not (np.isfinite(log_step) and 0.0 < log_step < 0.5):
        raise ValueError(f"log_step = {log_step!r} is out of range; allowed: 0 < h < 0.5")
    v = np.atleast_1d(np.asarray(speed_m_s, dtype=float))

    def q(veh):
        return ride_quantities(veh, road, v, bands, peak_band_hz)

    rows = [
        central_elasticity(
            q(perturbed(vehicle, p, log_step)), q(perturbed(vehicle, p, -log_step)), log_step
        )
        for p in parameters
    ]
    return Elasticities(
        vehicle_name=vehicle.name,
        parameters=tuple(parameters),
        speed_m_s=v,
        bands=bands,
        log_step=float(log_step),
        coupling_scale_1_m_s2=coupling_scale(vehicle),
        base=q(vehicle),
        peak_psd=np.array([r[0] for r in rows]),
        broadband_rms=np.array([r[1] for r in rows]),
        band_rms=np.array([r[2] for r in rows]),
        peak_switch=np.array([r[3] for r in rows]),
    )


def speed_elasticity(
    vehicle: Vehicle,
    road: RoadSpectrum,
    speed_m_s,
    bands: ThirdOctaveBands | None = None,
    log_step: float = DEFAULT_LOG_STEP,
    peak_band_hz: tuple[float, float] = (0.5, 20.0),
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """E_V = d ln Q / d ln V of (peak PSD (n_speeds,), broadband RMS (n_speeds,), band RMS
    (n_speeds, n_bands)), by central differences in ln V; for the dimensional check."""
    bands = ThirdOctaveBands.standard() if bands is None else bands
    v = np.atleast_1d(np.asarray(speed_m_s, dtype=float))
    plus, minus = (
        ride_quantities(vehicle, road, v * np.exp(x), bands, peak_band_hz)
        for x in (log_step, -log_step)
    )
    return central_elasticity(plus, minus, log_step)[:3]


#: Row order of :class:`SensitivityTable`: the paper's parameters (J and the tyre damping of
#: both axles together, as its version 5 changed them, then m and s), the tyre stiffnesses,
#: the three geometric families and the single axle distances they take apart.
TABLE_ROWS = (
    (Parameter.J,),
    (Parameter.C1, Parameter.C2),
    (Parameter.C1,),
    (Parameter.C2,),
    (Parameter.K1,),
    (Parameter.K2,),
    (Parameter.M,),
    (Parameter.S,),
    (Parameter.CG_POSITION,),
    (Parameter.WHEELBASE,),
    (Parameter.PITCH_INERTIA_FIXED_FREQUENCY,),
    (Parameter.A,),
    (Parameter.B,),
)


def _row_name(group: tuple[Parameter, ...]) -> str:
    return "+".join(p.value for p in group)


@dataclass(frozen=True)
class SensitivityTable:
    """Mean and largest |elasticity| over one speed grid, per vehicle and parameter.

    A group of parameters (``"c1+c2"``) is changed together by one factor: its elasticity is
    the sum of its members' (chain rule).

    Attributes
    ----------
    vehicles : tuple of str
    parameters : tuple of str
        Row names: :class:`Parameter` values, and ``"c1+c2"``.
    speed_m_s : (n_speeds,) ndarray
        The speed grid [m/s] (:data:`SENSITIVITY_SPEEDS_M_S` by default).
    coupling_s : (n_vehicles,) ndarray
        Coupling coefficient s of each vehicle [1/(m s^2)] (eq. 7).
    peak_psd, broadband_rms : (n_vehicles, n_parameters, n_speeds) ndarray
        Elasticities of the peak pitch PSD and of the broadband pitch RMS [1].
    per_vehicle : tuple of Elasticities
        Each vehicle's elasticities of every single :class:`Parameter` (bands included).
    """

    vehicles: tuple[str, ...]
    parameters: tuple[str, ...]
    speed_m_s: np.ndarray
    coupling_s: np.ndarray
    peak_psd: np.ndarray
    broadband_rms: np.ndarray
    per_vehicle: tuple = ()

    def __post_init__(self) -> None:
        shape = (len(self.vehicles), len(self.parameters), self.speed_m_s.size)
        for name in ("peak_psd", "broadband_rms"):
            if getattr(self, name).shape != shape:
                raise ValueError(f"{name} has shape {getattr(self, name).shape}; needs {shape}")

    def mean_abs(self, quantity: str = "peak_psd") -> np.ndarray:
        """(n_vehicles, n_parameters) mean over speed of |E| of ``quantity``."""
        return np.mean(np.abs(getattr(self, quantity)), axis=-1)

    def max_abs(self, quantity: str = "peak_psd") -> np.ndarray:
        """(n_vehicles, n_parameters) largest |E| over speed of ``quantity``."""
        return np.max(np.abs(getattr(self, quantity)), axis=-1)

    def value(self, vehicle: str, parameter: str, stat: str = "mean", quantity="peak_psd"):
        """One cell: ``stat`` ("mean" or "max") of |E| of ``quantity`` [1]."""
        table = self.mean_abs(quantity) if stat == "mean" else self.max_abs(quantity)
        return float(table[self.vehicles.index(vehicle), self.parameters.index(parameter)])

    def rows(self, quantity: str = "peak_psd") -> list[tuple[str, str, float, float]]:
        """(vehicle, parameter, mean |E|, max |E|) per vehicle and parameter, in order."""
        mean, top = self.mean_abs(quantity), self.max_abs(quantity)
        return [
            (v, p, float(mean[i, j]), float(top[i, j]))
            for i, v in enumerate(self.vehicles)
            for j, p in enumerate(self.parameters)
        ]

    def format(self, quantity: str = "peak_psd") -> str:
        """Parameters down, vehicles across, "mean / max" |E| per cell, fixed width."""
        lo, hi = float(self.speed_m_s[0]), float(self.speed_m_s[-1])
        step = float(self.speed_m_s[1] - self.speed_m_s[0]) if self.speed_m_s.size > 1 else 0.0
        what = "peak pitch PSD" if quantity == "peak_psd" else "broadband pitch RMS"
        mean, top = self.mean_abs(quantity), self.max_abs(quantity)
        w = max(len(p) for p in self.parameters)
        lines = [
            f"|elasticity| of the {what}, mean / max over {lo:g}-{hi:g} m/s every {step:g} m/s",
            f"{'':<{w}} " + " ".join(f"{v:>13s}" for v in self.vehicles),
            f"{'s [1/(m s^2)]':<{w}} " + " ".join(f"{x:>13.2f}" for x in self.coupling_s),
        ]
        for j, p in enumerate(self.parameters):
            cells = " ".join(f"{mean[i, j]:>6.2f}/{top[i, j]:<6.2f}" for i in range(mean.shape[0]))
            lines.append(f"{p:<{w}} {cells}")
        return "\n".join(lines)


def _elasticities_job(job):
    vehicle, road, speeds, bands, parameters, log_step = job
    return elasticities(vehicle, road, speeds, bands, parameters=parameters, log_step=log_step)


# A vehicle's elasticities are a function of the job's inputs alone (frozen, hashable): the
# table keeps them for this process's later tables (every report of the same vehicles on the
# same road asks again: 23 ms per quantity, 3.3 s of CPU for the bundled vehicles). The
# arrays are made read-only, so no caller can change what a later one gets.
_ELASTICITIES: dict = {}
_ELASTICITIES_SIZE = 64


def _job_key(job) -> tuple:
    vehicle, road, speeds, bands, parameters, log_step = job
    return (vehicle, road, speeds.tobytes(), bands, parameters, float(log_step))


def _frozen(e: Elasticities) -> Elasticities:
    def freeze(x):
        if isinstance(x, np.ndarray):
            x.flags.writeable = False
        return x

    for value in vars(e).values():
        freeze(value)
    for value in vars(e.base).values():
        freeze(value)
    return e


def sensitivity_table(
    vehicles,
    road: RoadSpectrum,
    speed_m_s=SENSITIVITY_SPEEDS_M_S,
    bands: ThirdOctaveBands | None = None,
    log_step: float = DEFAULT_LOG_STEP,
    map_fn=map,
) -> SensitivityTable:
    """Elasticities of every vehicle in ``vehicles`` for the rows of :data:`TABLE_ROWS`.

    Parameters
    ----------
    vehicles : sequence of Vehicle
    road : RoadSpectrum
    speed_m_s : (n_speeds,) array_like
        Speed grid [m/s]; default :data:`SENSITIVITY_SPEEDS_M_S`.
    bands : ThirdOctaveBands, optional
    log_step : float
    map_fn : callable
        ``map`` (default) or a pool's: how the vehicles are run (same numbers either way).
    """
    v = np.asarray(speed_m_s, dtype=float)
    singles = tuple(dict.fromkeys(p for group in TABLE_ROWS for p in group))
    peak, rms, per_vehicle = [], [], []
    grid = v.copy()  # the kept elasticities' own (read-only) grid, not the caller's array
    jobs = [(vehicle, road, grid, bands, singles, log_step) for vehicle in vehicles]
    keys = [_job_key(job) for job in jobs]
    missing = {k: job for k, job in zip(keys, jobs, strict=True) if k not in _ELASTICITIES}
    computed = map_fn(_elasticities_job, list(missing.values()))
    for key, e in zip(missing, computed, strict=True):
        if len(_ELASTICITIES) >= _ELASTICITIES_SIZE:
            _ELASTICITIES.pop(next(iter(_ELASTICITIES)))
        _ELASTICITIES[key] = _frozen(e)
    for e in (_ELASTICITIES[k] for k in keys):
        per_vehicle.append(e)
        peak.append([sum(e.peak_psd[e.row(p)] for p in g) for g in TABLE_ROWS])
        rms.append([sum(e.broadband_rms[e.row(p)] for p in g) for g in TABLE_ROWS])
    return SensitivityTable(
        vehicles=tuple(x.name for x in vehicles),
        parameters=tuple(_row_name(g) for g in TABLE_ROWS),
        speed_m_s=v,
        coupling_s=np.array([coupling_coefficient(x) for x in vehicles]),
        peak_psd=np.array(peak),
        broadband_rms=np.array(rms),
        per_vehicle=tuple(per_vehicle),
    )


def sensitivity_verdict(table: SensitivityTable) -> list[str]:
    """Sentences answering the paper's question from the table (peak pitch PSD, mean |E|).

    The paper concludes that J and the tyre damping (c1 + c2) matter most, m and s little.
    """
    mean = table.mean_abs()
    col = {p: j for j, p in enumerate(table.parameters)}
    lo, hi = float(table.speed_m_s[0]), float(table.speed_m_s[-1])
    out = []
    holds, fails = [], []
    for i, v in enumerate(table.vehicles):
        strong = min(mean[i, col["J"]], mean[i, col["c1+c2"]])
        weak = max(mean[i, col["m"]], mean[i, col["s"]])
        ratio = strong / weak
        # Within a factor 2 either way: a clear failure (0.4x) is not a narrow one.
        margin = ", narrowly" if 0.5 < ratio < 2.0 else ""
        (holds if strong > weak else fails).append(f"{v} ({ratio:.1f}x{margin})")
    out.append(
        f"J and the tyre damping c1+c2 against m and s (mean |E| of the peak pitch PSD over "
        f"{lo:g}-{hi:g} m/s; min(J, c1+c2) / max(m, s)): the paper's conclusion holds for "
        + (", ".join(holds) if holds else "no vehicle")
        + (f"; it fails for {', '.join(fails)}" if fails else "")
        + "."
    )
    m_parts = [
        f"{v} {mean[i, col['m']]:.2f} (max {table.max_abs()[i, col['m']]:.2f}, "
        f"s = {table.coupling_s[i]:.1f})"
        for i, v in enumerate(table.vehicles)
    ]
    out.append(
        "The mass is irrelevant only where s is near 0: mean |E_m| " + ", ".join(m_parts) + "."
    )
    rank = []
    for i, v in enumerate(table.vehicles):
        cg = mean[i, col["cg_position"]]
        above = [p for p in ("J", "c1+c2", "k1", "k2", "m", "s") if mean[i, col[p]] > cg]
        rank.append(f"{v} {cg:.2f} (below {', '.join(above) or 'nothing'})")
    out.append(
        "Moving the centre of gravity along a fixed wheelbase: mean |E| " + ", ".join(rank) + "."
    )
    out.append(
        "Scaling the wheelbase alone matters most of all: mean |E| "
        + ", ".join(f"{v} {mean[i, col['wheelbase']]:.1f}" for i, v in enumerate(table.vehicles))
        + "; a alone (b fixed) mixes it with the CG position: "
        + ", ".join(f"{v} {mean[i, col['a']]:.2f}" for i, v in enumerate(table.vehicles))
        + "."
    )
    ratio = mean[:, col["pitch_inertia_fixed_frequency"]] / mean[:, col["J"]]
    near = [v for v, r in zip(table.vehicles, ratio, strict=True) if 0.5 <= r <= 2.0]
    out.append(
        "a moved with J adjusted to keep the pitch frequency (what the axle position does "
        "besides tuning the pitch frequency): mean |E| "
        + ", ".join(
            f"{v} {mean[i, col['pitch_inertia_fixed_frequency']]:.2f} (J alone "
            f"{mean[i, col['J']]:.2f})"
            for i, v in enumerate(table.vehicles)
        )
        + (f"; of J's order (within a factor 2) for {', '.join(near)}" if near else "")
        + "."
    )
    return out
