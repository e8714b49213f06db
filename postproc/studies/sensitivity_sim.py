"""The linear elasticities of :mod:`porpoise.postproc.analysis.sensitivity`, checked by MuJoCo
rides.

For one parameter (or a group changed together, e.g. c1 and c2) at one speed,
:func:`simulated_elasticity` rides the vehicle with the parameter times (1 + r) and divided
by (1 + r) (r = 10 % by default) over the same random road (common random numbers: the same
seed, so both rides see the same profile and the difference is not road noise) and takes the
central secant elasticity of the third-octave pitch RMS,

    E_sim = [ln RMS(p (1 + r)) - ln RMS(p / (1 + r))] / (2 ln(1 + r)).

It is compared with three linear numbers, each isolating one error source:

- ``same_road``: the same secant of the linear model's steady-state response to the very same
  road realisation over the very same window (the road is periodic, so that response is an
  exact inverse FFT of T(jw) times the road's Fourier coefficients). E_sim - same_road is the
  simulation's own error (time step, transient), expected ~1e-3 (Euler at 1 ms errs by 0.1 %
  in amplitude, :mod:`models.mjcf`, and mostly cancels between the two rides).
- ``ensemble``: the same secant of the expected band RMS of eq. (6). same_road - ensemble is
  the scatter of one finite record (the input power near the resonance is spread over a few
  dozen frequency bins); it falls as 1/sqrt(record length) and averages out over seeds.
- ``derivative``: the elasticity d ln Q / d ln p itself (the table's number); ensemble -
  derivative is the curvature of ln Q over +-r.

The road is a smoother one than the paper's (ISO 8608 class B by default, G_d(n0) =
64e-6 m^3 against 2.47e-3 m^3): on the paper's road the base vehicle's tyres leave the road
3-23 % of the time at 4-12 m/s, which the linear model does not know about. The linear
elasticities do not depend on the roughness level (every quantity is proportional to
G_d(n0)), so the smoother road checks the same numbers. Rides where a tyre left the road are
reported (``share_off_ground``), not hidden.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from porpoise.models import Vehicle, slowest_time_constant_s, transmittance
from porpoise.roads import Amplitudes, RandomRoad, RoadSpectrum
from porpoise.sim import DEFAULT_OUTPUT_RATE_HZ, RideConfig, run_rides

from ..analysis import (
    Parameter,
    ThirdOctaveBands,
    band_rms_from_signal,
    central_elasticity,
    perturbed,
    ride_quantities,
)

__all__ = ["SimulatedElasticity", "default_transient_s", "simulated_elasticity"]

_MAX_SPACING_M = 0.01  # the road's default sample spacing (5 per shortest wavelength)
# Welch segments of 4096 samples (20.5 s at 200 Hz, bins of 0.049 Hz: two or more in the
# 0.5 Hz band) with a Hann window: the rectangular window of the plain periodogram leaks the
# record's end-point jump into the weak upper bands as a 1/f^2 tail.
_WELCH_SEGMENT = 4096


@dataclass(frozen=True)
class SimulatedElasticity:
    """Simulated and linear elasticities of the band pitch RMS at one speed.

    Attributes
    ----------
    vehicle_name : str
    parameters : tuple of Parameter
        Changed together by the factor (1 + r)^(+-1).
    speed_m_s : float
    relative_change : float
        r [1].
    seeds : (n_seeds,) tuple of int
        Road seeds (one pair of rides each).
    duration_s, transient_s : float
        Ride length and the initial part left out of the RMS [s].
    road_gd_n0_m3 : float
        Roughness G_d(n0) of the road [m^3].
    bands : ThirdOctaveBands
    simulated, same_road : (n_seeds, n_bands + 1) ndarray
        Secant elasticities from the rides and from the linear response to the same road,
        per band and (last column) broadband.
    ensemble, derivative : (n_bands + 1,) ndarray
        Secant and derivative elasticities of the expected band RMS (eq. 6), as above.
    max_rms_error : float
        Largest |RMS_sim / RMS_same_road - 1| over rides and bands with the broadband [1].
    share_off_ground : float
        Largest share of steps with a tyre off the road, over all rides [1] (0 = linear).
    """

    vehicle_name: str
    parameters: tuple[Parameter, ...]
    speed_m_s: float
    relative_change: float
    seeds: tuple[int, ...]
    duration_s: float
    transient_s: float
    road_gd_n0_m3: float
    bands: ThirdOctaveBands
    simulated: np.ndarray
    same_road: np.ndarray
    ensemble: np.ndarray
    derivative: np.ndarray
    max_rms_error: float
    share_off_ground: float

    def __post_init__(self) -> None:
        n = self.bands.n_bands + 1
        for name in ("simulated", "same_road"):
            if getattr(self, name).shape != (len(self.seeds), n):
                raise ValueError(
                    f"{name} has shape {getattr(self, name).shape}; needs (n_seeds, {n})"
                )
        for name in ("ensemble", "derivative"):
            if getattr(self, name).shape != (n,):
                raise ValueError(f"{name} has shape {getattr(self, name).shape}; needs ({n},)")

    @property
    def label(self) -> str:
        """The parameters as text, e.g. "c1+c2"."""
        return "+".join(p.value for p in self.parameters)

    def broadband(self) -> dict[str, float]:
        """Broadband numbers: simulated mean and its standard error over seeds, same-road mean,
        ensemble and derivative elasticities."""
        sim = self.simulated[:, -1]
        n = sim.size
        return {
            "simulated": float(sim.mean()),
            "simulated_standard_error": float(sim.std(ddof=1) / math.sqrt(n))
            if n > 1
            else math.nan,
            "same_road": float(self.same_road[:, -1].mean()),
            "max_sim_minus_same_road": float(np.max(np.abs(sim - self.same_road[:, -1]))),
            "ensemble": float(self.ensemble[-1]),
            "derivative": float(self.derivative[-1]),
        }


def _road_grid(speed_m_s: float, rate_hz: float, wheelbase_m: float) -> tuple[float, int, int]:
    """Spacing dx <= 0.01 m with V / rate a whole number q of samples, and the start index.

    Every output sample then lies on a road sample, where the exact linear response is known.
    """
    q = max(1, math.ceil(speed_m_s / rate_hz / _MAX_SPACING_M - 1e-9))
    dx = speed_m_s / rate_hz / q
    return dx, q, math.ceil(wheelbase_m / dx - 1e-9)


def _linear_on_road(vehicle, road: RandomRoad, speed, j0: int, q: int, n_out: int):
    """Steady-state pitch [rad] of the linear model on the periodic road, at the output
    samples: front wheel at road sample j0 + q i, i = 0 .. n_out - 1."""
    _, h = road.samples()
    n = h.size - 1  # the last sample repeats the first
    coef = np.fft.rfft(h[:-1])
    f = np.arange(coef.size) * speed / road.length_m  # line k is k / L cycles/m, at V
    gain = transmittance(vehicle, f, speed)
    gain[0] = 0.0  # the mean height does not pitch the vehicle
    phi = np.fft.irfft(gain * coef, n=n)
    return phi[(j0 + q * np.arange(n_out)) % n]


def default_transient_s(vehicle: Vehicle, parameters, relative_change: float = 0.1) -> float:
    """The start of the record :func:`simulated_elasticity` analyses by default [s]: 10 slowest
    time constants of the 2-DOF model over the vehicle and its two perturbed versions
    (e^-10 = 5e-5 of the start transient left)."""
    params = (parameters,) if isinstance(parameters, Parameter) else tuple(parameters)
    x = math.log1p(relative_change)
    pair = (perturbed(vehicle, params, x), perturbed(vehicle, params, -x))
    return 10.0 * max(slowest_time_constant_s(v) for v in (vehicle, *pair))


def simulated_elasticity(
    vehicle: Vehicle,
    parameters,
    speed_m_s: float,
    road: RoadSpectrum | None = None,
    seeds=(1,),
    duration_s: float = 200.0,
    transient_s: float | None = None,
    relative_change: float = 0.1,
    bands: ThirdOctaveBands | None = None,
    derivative_step: float = 2.5e-4,
) -> SimulatedElasticity:
    """Secant elasticity of the band pitch RMS from MuJoCo rides, against the linear model.

    Parameters
    ----------
    vehicle : Vehicle
    parameters : Parameter or tuple of Parameter
        Changed together (``(Parameter.C1, Parameter.C2)`` for the tyre damping of the paper's
        version 5).
    speed_m_s : float
        Speed [m/s], > 0.
    road : RoadSpectrum, optional
        Default ISO 8608 class B (see module docstring); the rides use random-phase roads
        (:attr:`roads.random_road.Amplitudes.RANDOM_PHASE`: every line has exactly its target
        variance, so a record scatters only by leakage, not by random line powers).
    seeds : sequence of int
        Road seeds; two rides per seed, all in one batched rollout.
    duration_s : float
        Ride length [s] (a whole number of output samples at 200 Hz).
    transient_s : float, optional
        Initial part left out [s]; default 10 slowest time constants of the 2-DOF model
        (e^-10 = 5e-5 of the start transient left).
    relative_change : float
        r, > 0: the rides use p (1 + r) and p / (1 + r).
    bands : ThirdOctaveBands, optional
        Default ``ThirdOctaveBands.standard()`` (0.5 ... 20 Hz).
    derivative_step : float
        Step in ln p of the linear derivative elasticity.
    """
    params = (parameters,) if isinstance(parameters, Parameter) else tuple(parameters)
    road = RoadSpectrum.iso("B") if road is None else road
    bands = ThirdOctaveBands.standard() if bands is None else bands
    seeds = tuple(int(s) for s in seeds)
    if not (math.isfinite(relative_change) and relative_change > 0.0):
        raise ValueError(f"relative_change = {relative_change!r} is out of range; allowed: > 0")
    if not seeds:
        raise ValueError("seeds is empty; allowed: at least one road seed")
    x = math.log1p(relative_change)
    pair = (perturbed(vehicle, params, x), perturbed(vehicle, params, -x))
    if transient_s is None:
        transient_s = default_transient_s(vehicle, params, relative_change)
    if not 0.0 <= transient_s < duration_s:
        raise ValueError(
            f"transient_s = {transient_s!r} is out of range; allowed: 0 <= t < duration_s"
        )
    rate = DEFAULT_OUTPUT_RATE_HZ
    dx, q, j0 = _road_grid(speed_m_s, rate, vehicle.wheelbase_m)
    n_road = j0 + math.ceil(speed_m_s * duration_s / dx) + 2
    roads = [
        RandomRoad(
            road, seed, length_m=n_road * dx, spacing_m=dx, amplitudes=Amplitudes.RANDOM_PHASE
        )
        for seed in seeds
    ]
    configs = [
        RideConfig(v, r, speed_m_s, duration_s, output_rate_hz=rate, start_distance_m=j0 * dx)
        for r in roads
        for v in pair
    ]
    rides = run_rides(configs)

    def band_and_broadband(pitch_rad):
        rms = band_rms_from_signal(bands, pitch_rad, rate, nperseg=nperseg)
        return np.append(rms, np.sqrt(np.sum(rms**2)))

    keep = rides[0].t_s >= transient_s
    nperseg = min(_WELCH_SEGMENT, int(np.count_nonzero(keep)))
    n_out = rides[0].t_s.size
    sim, lin = [], []
    for ride in rides:
        c = ride.config
        sim.append(band_and_broadband(ride.pitch_rad[keep]))
        lin.append(
            band_and_broadband(_linear_on_road(c.vehicle, c.road, speed_m_s, j0, q, n_out)[keep])
        )
    sim, lin = np.array(sim), np.array(lin)

    def secant(values):  # rows alternate p (1 + r), p / (1 + r)
        return (np.log(values[0::2]) - np.log(values[1::2])) / (2.0 * x)

    def linear(v):
        qv = ride_quantities(v, road, [speed_m_s], bands)
        return np.append(qv.band_rms_rad[0], qv.broadband_rms_rad[0])

    lp, lm = linear(pair[0]), linear(pair[1])
    d = central_elasticity(
        ride_quantities(perturbed(vehicle, params, derivative_step), road, [speed_m_s], bands),
        ride_quantities(perturbed(vehicle, params, -derivative_step), road, [speed_m_s], bands),
        derivative_step,
    )
    return SimulatedElasticity(
        vehicle_name=vehicle.name,
        parameters=params,
        speed_m_s=float(speed_m_s),
        relative_change=float(relative_change),
        seeds=seeds,
        duration_s=float(duration_s),
        transient_s=float(transient_s),
        road_gd_n0_m3=road.gd_n0_m3,
        bands=bands,
        simulated=secant(sim),
        same_road=secant(lin),
        ensemble=(np.log(lp) - np.log(lm)) / (2.0 * x),
        derivative=np.append(d[2][0], d[1][0]),
        max_rms_error=float(np.max(np.abs(sim / lin - 1.0))),
        share_off_ground=float(max(np.max(r.liftoff.share_off_ground) for r in rides)),
    )
