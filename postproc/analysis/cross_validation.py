"""Cross-validation of a campaign: each ride against the linear model.

Takes the arrays of each stored ride with typed descriptions of what it was (vehicle, road,
speed, what the ride recorded of its tyres) and returns data objects; figures and the report
consume them. Reading the results store is :mod:`postproc.studies`' job.

Harmonic cases (Fig. 6, :func:`compare_harmonic`): the steady-state pitch amplitude and phase
at the input frequency (:func:`~postproc.analysis.steady_state.fit_steady_sine` after the
case's settle time) against |T(jw)| A and arg T(jw); with lift-off flags and the linear
model's predicted onset.
Random cases (Figs. 7-8, 3, :func:`compare_random`): third-octave band RMS of pitch angle and
acceleration with chi-square confidence intervals, against the linear model's band RMS on the
same road spectrum and speed (the ensemble value: model error and chance together) and
against the linear model's response to the very road the ride saw, through the same
estimator (:func:`~postproc.analysis.same_road_response`: model error alone); Welch PSD of
pitch against |T|^2 G(f).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path

import numpy as np

from porpoise.models import Vehicle, dynamic_force_ratio, static_axle_loads, transmittance
from porpoise.roads import MeasuredRoad, Road, RoadSpectrum

from .band_estimator import CAMPAIGN_ESTIMATOR, BandEstimator
from .branches import (
    PERIODIC_SPREAD,
    Coexistence,
    SteadyState,
    coexistence,
    states_differ,
    stroboscopic_spread,
)
from .confidence import band_rms_confidence, record_length_for_rms_error_s
from .linear_prediction import pitch_acceleration_psd, pitch_psd
from .same_road import same_road_response
from .steady_state import SteadyStateError, fit_steady_sine, settling_time_s
from .third_octave import ThirdOctaveBands, band_rms_from_function

__all__ = [
    "AMPLITUDE_RTOL",
    "CampaignAnalysis",
    "HarmonicTable",
    "PATH_LAG_LIMIT",
    "path_deviation_m",
    "LiftOffRecord",
    "PeakShift",
    "RandomCase",
    "compare_harmonic",
    "compare_random",
]

# A case counts as "lifted" when a tyre was off the ground for more than this share of the
# steady window (one step in 10^4 is numerical noise at a contact-threshold crossing).
_LIFTED_SHARE = 1e-4
# Accuracy the MuJoCo issue asks of the linear regime: amplitude within 0.5 %.
AMPLITUDE_RTOL = 0.005


@dataclass(frozen=True)
class LiftOffRecord:
    """What a ride recorded of its tyres' contact after the settle time.

    Attributes
    ----------
    share_off_ground : (2,) ndarray
        Share of time each tyre (front, rear) had zero force [1].
    longest_flight_s : (2,) ndarray
        Longest time off the ground per tyre [s].
    min_tyre_force_n, max_tyre_force_n : (2,) ndarray
        Smallest and largest tyre force per tyre [N] (0 once it left the road), at the step
        rate.
    """

    share_off_ground: np.ndarray
    longest_flight_s: np.ndarray
    min_tyre_force_n: np.ndarray
    max_tyre_force_n: np.ndarray

    def min_force_ratio(self, vehicle: Vehicle) -> np.ndarray:
        """(2,) minimum tyre force over the tyre's static load (0 = lift-off, 1 = never
        unloaded)."""
        loads = static_axle_loads(vehicle)
        return self.min_tyre_force_n / np.array([loads.front_n, loads.rear_n])

    def max_force_ratio(self, vehicle: Vehicle) -> np.ndarray:
        """(2,) largest tyre force over the tyre's static load (the landing impact factor)."""
        loads = static_axle_loads(vehicle)
        return self.max_tyre_force_n / np.array([loads.front_n, loads.rear_n])


@dataclass(frozen=True)
class HarmonicTable:
    """All harmonic cases of a campaign as columns, one row per case (n rows).

    Attributes
    ----------
    key : (n,) list of str
    vehicle : (n,) list of str
    start, branch : (n,) list of str
        How the ride entered the road (``abrupt``, ``ramp``) and whether it was on its own
        (``single``) or continued a sweep (``up``, ``down``).
    speed_m_s, freq_hz, amplitude_m : (n,) ndarray
        Speed [m/s], input frequency [Hz], road amplitude [m].
    sim_amplitude_rad, sim_phase_rad : (n,) ndarray
        Steady-state pitch amplitude [rad] and phase [rad] at the input frequency.
    sim_half_range_rad : (n,) ndarray
        Half the peak-to-peak pitch over the fit window [rad] (the amplitude an
        oscillogram shows; differs from the fundamental once tyres lift off).
    sim_peak_rad : (n,) ndarray
        Largest |pitch| in the fit window [rad].
    bounce_amplitude_m : (n,) ndarray
        First-harmonic bounce amplitude at the input frequency [m], same window.
    strobe_spread : (n,) ndarray
        Larger of the pitch and bounce stroboscopic spreads [1]
        (:func:`~postproc.analysis.branches.stroboscopic_spread`).
    steady : (n,) ndarray of bool
        The fit window had converged (amplitude drift below 0.2 %); False: the response is
        not periodic at the input frequency (lift-off), the fit is the fundamental component.
    sim_drift, bounce_drift : (n,) ndarray
        The pitch and bounce fits' amplitude drift over their window,
        |A(last half) - A(last quarter)| / A (:attr:`~.steady_state.SineFit.convergence`):
        how far a first-harmonic amplitude of a ride that has not settled may still move.
    path_lag_wavelengths : (n,) ndarray
        Largest distance of a travelling vehicle (drive, fiala) from its constant-speed
        path x0 + V t over the fit window, in wavelengths of the road (0 for the rig). The
        road reaches the tyres along that path (their contact frames are computed for it),
        so beyond :data:`PATH_LAG_LIMIT` a ride is not on the road under its wheels.
    lin_amplitude_rad, lin_phase_rad : (n,) ndarray
        |T(jw)| A and arg T(jw).
    share_off_ground : (n, 2) ndarray
        Share of time each tyre (front, rear) had zero force after the settle time.
    longest_flight_s : (n, 2) ndarray
    min_force_ratio, max_force_ratio : (n, 2) ndarray
        Smallest and largest tyre force over its static load (0 = lift-off, 1 = never
        unloaded; the maximum is the landing impact factor).
    lin_force_ratio : (n, 2) ndarray
        Linear model's dynamic force amplitude over static load; >= 1: predicted lift-off.
    """

    key: list
    vehicle: list
    start: list
    branch: list
    speed_m_s: np.ndarray
    freq_hz: np.ndarray
    amplitude_m: np.ndarray
    sim_amplitude_rad: np.ndarray
    sim_phase_rad: np.ndarray
    sim_half_range_rad: np.ndarray
    sim_peak_rad: np.ndarray
    bounce_amplitude_m: np.ndarray
    strobe_spread: np.ndarray
    steady: np.ndarray
    sim_drift: np.ndarray
    bounce_drift: np.ndarray
    path_lag_wavelengths: np.ndarray
    lin_amplitude_rad: np.ndarray
    lin_phase_rad: np.ndarray
    share_off_ground: np.ndarray
    longest_flight_s: np.ndarray
    min_force_ratio: np.ndarray
    max_force_ratio: np.ndarray
    lin_force_ratio: np.ndarray

    @property
    def amplitude_ratio(self) -> np.ndarray:
        """Simulated over linear pitch amplitude."""
        return self.sim_amplitude_rad / self.lin_amplitude_rad

    @property
    def phase_error_deg(self) -> np.ndarray:
        """Simulated minus linear phase, wrapped to (-180, 180] degrees."""
        d = np.angle(np.exp(1j * (self.sim_phase_rad - self.lin_phase_rad)))
        return np.degrees(d)

    @property
    def lifted(self) -> np.ndarray:
        """A tyre left the road in the steady window (the linear model does not hold)."""
        return np.max(self.share_off_ground, axis=1) > _LIFTED_SHARE

    @property
    def periodic(self) -> np.ndarray:
        """The response repeats with the input period after the transient (stroboscopic
        samples collapse; :data:`~postproc.analysis.branches.PERIODIC_SPREAD`)."""
        return np.nan_to_num(self.strobe_spread, nan=np.inf) <= PERIODIC_SPREAD

    def steady_state(self, i: int, lifted: np.ndarray | None = None) -> SteadyState:
        """Row ``i`` as a :class:`~postproc.analysis.branches.SteadyState` (``lifted``: the
        table's :attr:`lifted`, when the caller has it already)."""
        share = self.share_off_ground[i]
        lifted = self.lifted if lifted is None else lifted
        return SteadyState(
            float(self.sim_amplitude_rad[i]),
            float(self.bounce_amplitude_m[i]),
            (float(share[0]), float(share[1])),
            bool(lifted[i]),
            pitch_drift=float(self.sim_drift[i]),
            bounce_drift=float(self.bounce_drift[i]),
        )

    def input_groups(self) -> dict:
        """Rows by input: (vehicle, speed, frequency, amplitude) -> list of row indices."""
        groups: dict = {}
        for i in range(len(self)):
            key = (
                self.vehicle[i],
                float(self.speed_m_s[i]),
                round(float(self.freq_hz[i]), 9),
                float(self.amplitude_m[i]),
            )
            groups.setdefault(key, []).append(i)
        return groups

    @cached_property
    def coexisting(self) -> np.ndarray:
        """(n,) bool: another ride of the same input (a sweep from the other side, or the
        other start) settled on a different branch (:func:`~branches.states_differ`).
        Computed once per table (the table is not changed after it is built)."""
        out = np.zeros(len(self), dtype=bool)
        lifted = self.lifted
        for rows in self.input_groups().values():
            states = [self.steady_state(i, lifted) for i in rows]
            if any(states_differ(a, b) for k, a in enumerate(states) for b in states[k + 1 :]):
                out[rows] = True
        return out

    def coexistence(self) -> list[Coexistence]:
        """Per (vehicle, speed, amplitude): coexistence intervals and sweep jumps."""
        out = []
        coex = self.coexisting
        per_speed: dict = {}
        for (vehicle, speed, f, amp), rows in self.input_groups().items():
            per_speed.setdefault((vehicle, speed, amp), []).append((f, bool(coex[rows[0]])))
        for (vehicle, speed, _amp), points in per_speed.items():
            points.sort()
            out.append(coexistence(vehicle, speed, [p[0] for p in points], [p[1] for p in points]))
        return out

    def __len__(self) -> int:
        return len(self.key)

    @classmethod
    def concatenate(cls, tables) -> HarmonicTable:
        """One table of the rows of ``tables`` (a sequence of HarmonicTable), in order."""
        tables = list(tables)
        if not tables:
            raise ValueError("tables is empty; allowed: at least one HarmonicTable")
        out = {}
        for f in fields(cls):
            parts = [getattr(t, f.name) for t in tables]
            lists = ("key", "vehicle", "start", "branch")
            out[f.name] = sum(parts, []) if f.name in lists else np.concatenate(parts)
        return cls(**out)


@dataclass(frozen=True)
class RandomCase:
    """One random-road ride against the linear model.

    Attributes
    ----------
    key, vehicle : str
    speed_m_s : float
    seed : int
    record_s : float
        Length of the record used, after dropping the settle time [s].
    bands : ThirdOctaveBands
    sim_pitch_rms_rad, lin_pitch_rms_rad : (n_bands,) ndarray
        Band RMS of pitch angle [rad], simulated and linear (the ensemble value of eq. 6;
        0 in a band the road holds no content for at this speed).
    sim_acc_rms_rad_s2, lin_acc_rms_rad_s2 : (n_bands,) ndarray
        Band RMS of pitch acceleration [rad/s^2].
    pitch_ci_lo, pitch_ci_hi, acc_ci_lo, acc_ci_hi : (n_bands,) ndarray
        Confidence interval of the true band RMS around each simulated value.
    dof : (n_bands,) ndarray
        Degrees of freedom 2 B T of each band estimate.
    required_record_s : (n_bands,) ndarray
        Record length giving a +-10 % RMS interval at the campaign's confidence level [s].
    psd_freq_hz, sim_pitch_psd, lin_pitch_psd : (n_f,) ndarray
        Welch PSD of pitch [rad^2/Hz] and the linear |T|^2 G(f).
    share_off_ground, longest_flight_s : (2,) ndarray
    min_force_ratio, max_force_ratio : (2,) ndarray
        Smallest and largest tyre force over its static load (0 = the tyre left the road).
    same_road_pitch_rms_rad, same_road_acc_rms_rad_s2 : (n_bands,) ndarray
        Band RMS of the linear model's response to the very road of the ride, over the same
        window and through the same estimator [rad, rad/s^2].
    estimator : str
        The band estimator (:attr:`BandEstimator.label`).
    profile : str
        The measured profile's file name ("" on a seeded random road, whose ``seed`` names it;
        a measured road has no seed: ``seed`` is 0 there).
    """

    key: str
    vehicle: str
    speed_m_s: float
    seed: int
    record_s: float
    bands: ThirdOctaveBands
    sim_pitch_rms_rad: np.ndarray
    lin_pitch_rms_rad: np.ndarray
    sim_acc_rms_rad_s2: np.ndarray
    lin_acc_rms_rad_s2: np.ndarray
    pitch_ci_lo: np.ndarray
    pitch_ci_hi: np.ndarray
    acc_ci_lo: np.ndarray
    acc_ci_hi: np.ndarray
    dof: np.ndarray
    required_record_s: np.ndarray
    psd_freq_hz: np.ndarray
    sim_pitch_psd: np.ndarray
    lin_pitch_psd: np.ndarray
    share_off_ground: np.ndarray
    longest_flight_s: np.ndarray
    min_force_ratio: np.ndarray
    max_force_ratio: np.ndarray
    same_road_pitch_rms_rad: np.ndarray
    same_road_acc_rms_rad_s2: np.ndarray
    estimator: str = CAMPAIGN_ESTIMATOR.label
    profile: str = ""

    @property
    def road_label(self) -> str:
        """How tables name the ride's road: ``seed 3``, or ``profile road.csv``."""
        return f"profile {self.profile}" if self.profile else f"seed {self.seed}"

    @property
    def has_road_content(self) -> np.ndarray:
        """(n_bands,) bool: the road holds content for the band at this speed (the ensemble
        value is > 0)."""
        return self.lin_pitch_rms_rad > 0.0

    @property
    def pitch_ratio_same_road(self) -> np.ndarray:
        """(n_bands,) simulated over same-road linear band RMS of pitch angle: the model
        error with no statistical scatter (nan where the road holds no content)."""
        return np.where(
            self.has_road_content, self.sim_pitch_rms_rad / self.same_road_pitch_rms_rad, np.nan
        )

    @property
    def acc_ratio_same_road(self) -> np.ndarray:
        """(n_bands,) as :attr:`pitch_ratio_same_road`, of pitch acceleration."""
        return np.where(
            self.has_road_content, self.sim_acc_rms_rad_s2 / self.same_road_acc_rms_rad_s2, np.nan
        )

    @property
    def same_road_over_ensemble(self) -> np.ndarray:
        """(n_bands,) same-road over ensemble linear band RMS of pitch angle: the chance of
        this road and record alone (nan where the road holds no content)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(
                self.has_road_content,
                self.same_road_pitch_rms_rad / self.lin_pitch_rms_rad,
                np.nan,
            )

    @property
    def pitch_within_ci(self) -> np.ndarray:
        """(n_bands,) bool: the ensemble linear band RMS of pitch lies in the interval
        (False where the road holds no content: see :attr:`n_compared`)."""
        return (self.lin_pitch_rms_rad >= self.pitch_ci_lo) & (
            self.lin_pitch_rms_rad <= self.pitch_ci_hi
        )

    @property
    def acc_within_ci(self) -> np.ndarray:
        return (self.lin_acc_rms_rad_s2 >= self.acc_ci_lo) & (
            self.lin_acc_rms_rad_s2 <= self.acc_ci_hi
        )

    @property
    def n_compared(self) -> int:
        """Bands compared with the ensemble value: those the road holds content for (all
        17 unless one profile serves several speeds, ``[random] same_profile``)."""
        return int(np.sum(self.has_road_content))

    @property
    def lifted(self) -> bool:
        return bool(np.max(self.share_off_ground) > _LIFTED_SHARE)


@dataclass(frozen=True)
class PeakShift:
    """Frequency of the largest pitch amplitude at one speed, simulated and linear.

    Attributes
    ----------
    vehicle : str
    speed_m_s : float
    sim_peak_hz : float
        Simulated peak, a parabola through the largest point of the campaign's frequency
        grid and its neighbours [Hz]; where the grid is too coarse for that (``resolved``
        False), the grid frequency of the largest amplitude.
    lin_peak_hz : float
        Peak of |T| on a 1 mHz grid [Hz].
    lifted : bool
        A tyre left the road in one of the speed's cases.
    branch : str
        ``up``, ``down`` or ``single, <start>``.
    grid_step_hz : float
        The wider of the grid steps beside the simulated maximum [Hz] (inf: one frequency).
    lin_bandwidth_hz : float
        Half-power width of the linear peak (|T| >= its peak / sqrt 2) within the grid's
        range [Hz].
    resolved : bool
        The grid step is at most the linear peak's half-power width: the parabola has points
        on the peak to place it between them. A grid of 1, 1.78 and 3 Hz around a peak 0.2 Hz
        wide put it at 1.916 Hz from three points on its flanks.
    """

    vehicle: str
    speed_m_s: float
    sim_peak_hz: float
    lin_peak_hz: float
    lifted: bool
    branch: str = "single, abrupt"
    grid_step_hz: float = 0.0
    lin_bandwidth_hz: float = math.inf
    resolved: bool = True

    @property
    def shift_hz(self) -> float:
        """Simulated minus linear peak frequency [Hz]."""
        return self.sim_peak_hz - self.lin_peak_hz


@dataclass(frozen=True)
class CampaignAnalysis:
    """Everything the figures and the report need of a campaign's rides.

    Attributes
    ----------
    vehicles : dict of str -> Vehicle
        The campaign's vehicles by name, in campaign order.
    harmonic : HarmonicTable or None
        The harmonic cases (None without harmonic roads).
    random : list of RandomCase
    confidence : float
        Confidence level of the band RMS intervals [1].
    point_contact : bool
        The rides' tyres met the road at one point each, as the linear model's do (rig; drive
        without ``wheel_radius``); False for a rigid disc (drive with ``wheel_radius``, the
        Fiala mode), whose filtering of the road is then part of any difference.
    exact_geometry : bool or None
        The rides' tyre forces acted at the wheel centres along the road normal (drive with
        ``horizontal_forces``, the Fiala mode) rather than vertically through the rig's
        small-angle lever arms; None for a geometry the linear model has no counterpart for
        (drive with ``drive_at_ground``).
    code_versions : dict of str -> int
        The porpoise versions that simulated the rides, with their number of rides (a resumed
        folder may hold rides of several).
    """

    vehicles: dict
    harmonic: HarmonicTable | None
    random: list = field(default_factory=list)
    confidence: float = 0.90
    point_contact: bool = True
    exact_geometry: bool | None = False
    code_versions: dict = field(default_factory=dict)

    def peak_shift(self) -> list[PeakShift]:
        """Per (vehicle, speed, branch): frequency of the largest simulated and linear
        amplitude (a single frequency is its own peak)."""
        h = self.harmonic
        out = []
        if h is None:
            return out
        groups: dict = {}
        for i in range(len(h)):
            key = (h.vehicle[i], float(h.speed_m_s[i]), h.branch[i], h.start[i])
            groups.setdefault(key, []).append(i)
        for (name, speed, branch, start), rows in groups.items():
            rows = np.array(rows)
            order = np.argsort(h.freq_hz[rows])
            rows = rows[order]
            f = h.freq_hz[rows]
            gain = h.sim_amplitude_rad[rows] / h.amplitude_m[rows]
            fine = np.linspace(f.min(), f.max(), max(2, int(round((f.max() - f.min()) / 1e-3))))
            lin = np.abs(transmittance(self.vehicles[name], fine, speed))
            j = int(np.argmax(lin))
            fl = float(fine[j])
            on = lin >= lin[j] / math.sqrt(2.0)  # the half-power band around the peak
            lo, hi = j, j
            while lo > 0 and on[lo - 1]:
                lo -= 1
            while hi < on.size - 1 and on[hi + 1]:
                hi += 1
            width = float(fine[hi] - fine[lo])
            i = int(np.argmax(gain))
            steps = np.diff(f)[max(i - 1, 0) : i + 1]
            step = float(steps.max()) if steps.size else math.inf
            resolved = step <= width
            fs = _parabolic_peak(f, gain) if resolved else float(f[i])
            lifted = bool(np.any(h.lifted[rows]))
            label = branch_label(branch, start)
            out.append(PeakShift(name, speed, fs, fl, lifted, label, step, width, resolved))
        return out


def branch_label(branch: str, start: str) -> str:
    """How a harmonic ride reads in tables: ``up``, ``down`` (a sweep: each ride starts from
    the one before) or ``single, <start>``."""
    return branch if branch != "single" else f"single, {start}"


def _parabolic_peak(f: np.ndarray, y: np.ndarray) -> float:
    i = int(np.argmax(y))
    if i == 0 or i == len(y) - 1:
        return float(f[i])
    x0, x1, x2 = f[i - 1 : i + 2]
    y0, y1, y2 = y[i - 1 : i + 2]
    denom = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denom
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / denom
    return float(-b / (2.0 * a)) if a < 0 else float(f[i])


#: Largest distance from the constant-speed path, in wavelengths, at which a travelling
#: ride counts as on its road: the tyres' contact frames are computed for the path, and a
#: wheel delta away meets its tangent plane there, which misses a sine by (k delta)^2 / 2 of
#: its amplitude: 2e-3 at 1 % of a wavelength. The paper campaign's full model lagged up to
#: 0.53 wavelengths over a fit window (1 m/s, 1.5 Hz, 0.36 m, with lift-off: its speed
#: controller at 0.2 Hz lets it fall behind in the flights).
PATH_LAG_LIMIT = 0.01


def path_deviation_m(t_s, position_m, speed_m_s: float, start_distance_m: float, a_m: float):
    """A travelling ride's position [m] minus its constant-speed path: the chassis at
    x0 + V t with x0 = start_distance_m - a (porpoise.sim.road_input: the front wheel at the
    road's start_distance_m at t = 0)."""
    t = np.asarray(t_s, dtype=float)
    return np.asarray(position_m, dtype=float) - (start_distance_m - a_m + speed_m_s * t)


def compare_harmonic(
    key: str,
    vehicle: Vehicle,
    speed_m_s: float,
    freq_hz: float,
    amplitude_m: float,
    t_s: np.ndarray,
    pitch_rad: np.ndarray,
    settle_s: float,
    liftoff: LiftOffRecord,
    bounce_m: np.ndarray,
    start: str = "abrupt",
    branch: str = "single",
    road_front_m: np.ndarray | None = None,
    path_deviation_m: np.ndarray | None = None,
) -> HarmonicTable:
    """One harmonic ride against the linear model, as a table of one row.

    Parameters
    ----------
    key : str
        The case's key.
    vehicle : Vehicle
    speed_m_s : float
    freq_hz : float
        Input frequency V / lambda of the harmonic road [Hz].
    amplitude_m : float
        Road amplitude A [m].
    t_s, pitch_rad : (n_steps,) ndarray
        Time [s] and pitch angle [rad] of the ride.
    settle_s : float
        Transient to drop before the sine fit [s].
    liftoff : LiftOffRecord
    bounce_m : (n_steps,) ndarray
        Bounce [m] of the ride, same samples.
    start, branch : str
        How the ride started and which sweep it belongs to (``HarmonicTable``).
    road_front_m : (n_steps,) ndarray, optional
        The road under the front wheel, x1 [m], same samples: the simulated phase is then
        taken against x1's own phase in the fitted window, as T = phi / x1 is (a sweep case's
        road continues the phase of the case before it, so x1 need not start at phase 0).
        Without it, x1 = A sin(2 pi f t) is assumed (a ride entering the road at t = 0).
    path_deviation_m : (n_steps,) ndarray, optional
        A travelling vehicle's position minus its constant-speed path x0 + V t [m], same
        samples (:func:`path_deviation_m`); gives ``path_lag_wavelengths`` (0 without it).
    """
    f, amp = freq_hz, amplitude_m
    try:
        fit = fit_steady_sine(t_s, pitch_rad, f, settle_s)
        steady = True
    except SteadyStateError:
        fit = fit_steady_sine(t_s, pitch_rad, f, settle_s, convergence_rtol=np.inf)
        steady = False
    window = t_s >= fit.start_s
    phase = fit.phase_rad
    if road_front_m is not None:  # against x1's phase in the same window
        # Half a sample before the window's first sample: the same whole periods (the fit
        # counts the periods after its settle time, and the window starts on a sample).
        half = 0.5 * (t_s[1] - t_s[0])
        road = fit_steady_sine(
            t_s, road_front_m, f, fit.start_s - t_s[0] - half, convergence_rtol=np.inf
        )
        phase -= road.phase_rad
    bounce = fit_steady_sine(t_s, bounce_m, f, settle_s, convergence_rtol=np.inf)
    lag = 0.0
    if path_deviation_m is not None:  # over the fit window, in wavelengths V / f
        lag = float(np.max(np.abs(np.asarray(path_deviation_m)[window]))) * f / speed_m_s
    spread = max(
        stroboscopic_spread(t_s, pitch_rad, f, fit.start_s, fit.amplitude),
        stroboscopic_spread(t_s, bounce_m, f, fit.start_s, bounce.amplitude),
    )
    T = complex(transmittance(vehicle, f, speed_m_s))
    return HarmonicTable(
        key=[key],
        vehicle=[vehicle.name],
        start=[start],
        branch=[branch],
        speed_m_s=np.array([speed_m_s]),
        freq_hz=np.array([f]),
        amplitude_m=np.array([amp]),
        sim_amplitude_rad=np.array([fit.amplitude]),
        sim_phase_rad=np.array([phase]),
        sim_half_range_rad=np.array([0.5 * float(np.ptp(pitch_rad[window]))]),
        sim_peak_rad=np.array([float(np.max(np.abs(pitch_rad[window])))]),
        bounce_amplitude_m=np.array([bounce.amplitude]),
        strobe_spread=np.array([spread]),
        steady=np.array([steady]),
        sim_drift=np.array([fit.convergence]),
        bounce_drift=np.array([bounce.convergence]),
        path_lag_wavelengths=np.array([lag]),
        lin_amplitude_rad=np.array([abs(T) * amp]),
        lin_phase_rad=np.array([float(np.angle(T))]),
        share_off_ground=np.array([liftoff.share_off_ground]),
        longest_flight_s=np.array([liftoff.longest_flight_s]),
        min_force_ratio=np.array([liftoff.min_force_ratio(vehicle)]),
        max_force_ratio=np.array([liftoff.max_force_ratio(vehicle)]),
        lin_force_ratio=np.array([dynamic_force_ratio(vehicle, f, speed_m_s, amp)]),
    )


def compare_random(
    key: str,
    vehicle: Vehicle,
    road: Road,
    speed_m_s: float,
    t_s: np.ndarray,
    pitch_rad: np.ndarray,
    pitch_acc_rad_s2: np.ndarray,
    bands: ThirdOctaveBands,
    confidence: float,
    welch_segment_s: float,
    liftoff: LiftOffRecord,
    *,
    spectrum: RoadSpectrum | None = None,
    start_distance_m: float | None = None,
    oversample: int = 1,
    estimator: BandEstimator = CAMPAIGN_ESTIMATOR,
) -> RandomCase:
    """One random-road ride against the linear model.

    Parameters
    ----------
    key : str
        The case's key.
    vehicle : Vehicle
    road : Road
        The road of the ride: a :class:`~porpoise.roads.RandomRoad` (its spectrum, seed and
        wavelength band) or a measured road (then ``spectrum`` is required).
    speed_m_s : float
    t_s, pitch_rad, pitch_acc_rad_s2 : (n_steps,) ndarray
        Time [s], pitch angle [rad] and pitch acceleration [rad/s^2] of the ride; the first
        :func:`~postproc.analysis.steady_state.settling_time_s` (at 1 Hz) are dropped.
    bands : ThirdOctaveBands
    confidence : float
        Two-sided confidence level of the band RMS intervals, in (0, 1).
    welch_segment_s : float
        Segment length of the Welch PSD [s].
    liftoff : LiftOffRecord
    spectrum : RoadSpectrum, optional
        The road spectrum of the ensemble value; default the random road's own.
    start_distance_m : float, optional
        Front wheel's distance along the road at t = 0 [m] (default a + b).
    oversample : int
        Road samples per output sample for the same-road response (the ride's steps per
        output sample; 1 for roads band-limited below the output's Nyquist frequency).
    estimator : BandEstimator
        Band estimator of both the ride and the same-road response.
    """
    settle_s = settling_time_s(vehicle, 1.0)
    fs = 1.0 / (t_s[1] - t_s[0])
    keep = t_s >= t_s[0] + settle_s
    pitch = pitch_rad[keep]
    acc = pitch_acc_rad_s2[keep]
    record_s = pitch.size / fs
    speed = speed_m_s
    spectrum = road.spectrum if spectrum is None else spectrum
    # The road holds no power outside its wavelength band: neither does the prediction. A
    # measured road has no stated band (all of the spectrum counts).
    n_lo, n_hi = getattr(road, "band_cycles_m", (0.0, np.inf))

    def in_road_band(freq):
        n = np.asarray(freq) / speed
        return ((n >= n_lo) & (n <= n_hi)).astype(float)

    # Band RMS from one tapered periodogram of the whole record (docs/random_road_validation.md):
    # not the raw periodogram (pitch falls ~f^-6 above resonance and a rectangular window
    # leaks the low-frequency content into the high bands: 10-35x too much at 8-20 Hz on a
    # 30 s record), not short Welch segments either (their resolution smears the wheelbase
    # notches across band edges: -13 % / +14 % in the 0.8 / 1 Hz bands at 1 m/s).
    sim_p = estimator.band_rms(bands, pitch, fs)
    sim_a = estimator.band_rms(bands, acc, fs)
    same = same_road_response(vehicle, road, speed, t_s, start_distance_m, oversample)
    same_p = estimator.band_rms(bands, same.pitch_rad[keep], fs)
    same_a = estimator.band_rms(bands, same.pitch_acc_rad_s2[keep], fs)
    lin_p = band_rms_from_function(
        bands, lambda f: pitch_psd(vehicle, spectrum, f, speed) * in_road_band(f)
    )
    lin_a = band_rms_from_function(
        bands, lambda f: pitch_acceleration_psd(vehicle, spectrum, f, speed) * in_road_band(f)
    )
    width = bands.upper_hz - bands.lower_hz
    # Degrees of freedom from the shape of the PSD within each band (not 2 B T: the
    # wheelbase notches and the resonance put the power on few lines), taken from the linear
    # model on a fine grid, and divided by the estimator's variance inflation (35/18 for
    # Hann); coverage measured in benchmarks/bench_band_estimator.py.
    fine = np.linspace(bands.lower_hz[0], bands.upper_hz[-1], 20000)
    shape_p = pitch_psd(vehicle, spectrum, fine, speed) * in_road_band(fine)
    dof_p = estimator.dof(bands, fine, shape_p, record_s, pitch.size)
    dof_a = estimator.dof(bands, fine, shape_p * fine**4, record_s, acc.size)
    ci_p = band_rms_confidence(sim_p, width, record_s, confidence, dof=dof_p)
    ci_a = band_rms_confidence(sim_a, width, record_s, confidence, dof=dof_a)
    nper = int(min(pitch.size, round(welch_segment_s * fs)))
    from scipy.signal import welch

    freq, psd = welch(pitch - pitch.mean(), fs=fs, nperseg=nper)
    sel = (freq >= bands.lower_hz[0]) & (freq <= bands.upper_hz[-1])
    freq, psd = freq[sel], psd[sel]
    return RandomCase(
        key=key,
        vehicle=vehicle.name,
        speed_m_s=speed,
        seed=int(getattr(road, "seed", 0)),
        record_s=record_s,
        bands=bands,
        sim_pitch_rms_rad=sim_p,
        lin_pitch_rms_rad=lin_p,
        sim_acc_rms_rad_s2=sim_a,
        lin_acc_rms_rad_s2=lin_a,
        pitch_ci_lo=ci_p.lower,
        pitch_ci_hi=ci_p.upper,
        acc_ci_lo=ci_a.lower,
        acc_ci_hi=ci_a.upper,
        dof=ci_p.dof,
        required_record_s=record_length_for_rms_error_s(
            width, 0.10, confidence, dof_per_s=dof_p / record_s
        ),
        psd_freq_hz=freq,
        sim_pitch_psd=psd,
        lin_pitch_psd=pitch_psd(vehicle, spectrum, freq, speed) * in_road_band(freq),
        share_off_ground=liftoff.share_off_ground,
        longest_flight_s=liftoff.longest_flight_s,
        min_force_ratio=liftoff.min_force_ratio(vehicle),
        max_force_ratio=liftoff.max_force_ratio(vehicle),
        same_road_pitch_rms_rad=same_p,
        same_road_acc_rms_rad_s2=same_a,
        estimator=estimator.label,
        profile=Path(road.path).name if isinstance(road, MeasuredRoad) else "",
    )
