"""A ride: the MuJoCo vehicle at constant speed over a road, recorded at an output rate.

Each axle's tyre is driven from below by the road height and rate at that axle,
x1(t) = h(V t) and x2(t) = h(V t - (a + b)), through the actuator controls of
:func:`models.mjcf.tyre_control`; the steps run natively in ``mujoco.rollout.rollout`` with the
whole control sequence precomputed (no Python loop per step).

Time base: row i of rollout's ``sensordata`` is computed in the ``mj_forward`` of step i, i.e.
at t_i = i dt from the state *before* that step's integration, with the control of step i.
Controls are therefore the road at t_i (Euler, implicitfast). RK4 holds the control over the
step, which behaves as the road at the step's midpoint, so for RK4 the control is sampled at
t_i + dt/2 (a zero-order hold at t_i would lag by dt/2: 0.5 degrees at 6 Hz and 1 ms).

Long rides run in chunks of :data:`CHUNK_STEPS` steps, each continuing from the final state
of the previous one (bit for bit the same as one call), so memory stays bounded. The output is
decimated by *picking* every ``decimation``-th step (no averaging, which would bias
amplitudes by the sinc of the averaging window); the fast dynamics are resolved at the step
rate, and the lift-off statistics (:class:`LiftOffStats`) are accumulated at the step rate
before decimation, so short flights are not lost.

A diverging run (non-finite state, MuJoCo warnings, time not advancing, or a state far
outside the small-angle model) raises :class:`RideDivergedError` naming what to change.
"""

from __future__ import annotations

import enum
import math
import os
from dataclasses import dataclass, field

import mujoco
import numpy as np
from mujoco import rollout

from porpoise.models import Vehicle
from porpoise.models.linear import modes
from porpoise.models.mjcf import (
    DEFAULT_INTEGRATOR,
    DEFAULT_TIMESTEP_S,
    Integrator,
    build_model,
    tyre_control,
)
from porpoise.models.mjcf_drive import DriveOptions
from porpoise.roads import Road

__all__ = [
    "CHUNK_STEPS",
    "DATASET_UNITS",
    "DEFAULT_OUTPUT_RATE_HZ",
    "DRIVE_DATASET_UNITS",
    "LiftOffStats",
    "Mode",
    "RideConfig",
    "RideDivergedError",
    "RideResult",
    "run_ride",
    "run_rides",
]

DEFAULT_OUTPUT_RATE_HZ = 200.0
CHUNK_STEPS = 20_000
# Beyond these the small-angle tendon kinematics (and any real vehicle) are meaningless.
_MAX_PITCH_RAD = 0.5
_MAX_BOUNCE_M = 2.0

#: Datasets of a ride and their units.
DATASET_UNITS = {
    "t_s": "s",
    "bounce_m": "m",
    "pitch_rad": "rad",
    "pitch_rate_rad_s": "rad/s",
    "pitch_acc_rad_s2": "rad/s^2",
    "road_m": "m",
    "tyre_force_n": "N",
    "in_contact": "1",
}


#: Extra datasets of a drive-mode ride (sim.drive) and their units.
DRIVE_DATASET_UNITS = {
    "position_m": "m",
    "speed_m_s": "m/s",
    "drive_force_n": "N",
    "drive_height_m": "m",
    "surface_m": "m",
    "contact_x_m": "m",
    "tyre_fx_n": "N",
}


class Mode(enum.Enum):
    """How the road reaches the tyres."""

    #: Each tyre driven from below by the road at its axle (models.mjcf); the default.
    RIG = "rig"
    #: The vehicle travels; tyres push from contact points on the road (models.mjcf_drive,
    #: sim.drive).
    DRIVE = "drive"


class RideDivergedError(RuntimeError):
    """The simulation diverged or left the model's range; the message says what to change."""


def _whole(x: float, what: str, value: float) -> int:
    n = round(x)
    if n < 1 or abs(x - n) > 1e-9 * max(1.0, abs(x)):
        raise ValueError(f"{what} = {value!r} is out of range; allowed: {n if n >= 1 else 1} x ...")
    return n


@dataclass(frozen=True)
class RideConfig:
    """Everything that determines a ride.

    Parameters
    ----------
    vehicle : Vehicle
    road : Road
    speed_m_s : float
        Constant speed V [m/s], > 0.
    duration_s : float
        Simulated time [s], > 0, a whole number of time steps.
    output_rate_hz : float
        Rate of the recorded series [Hz]; the step rate 1/timestep_s must be a whole multiple.
    timestep_s : float
        MuJoCo step [s], > 0 (default and its accuracy: :mod:`models.mjcf`).
    integrator : Integrator
    stats_start_s : float
        Start [s] of the window of the lift-off statistics (0 = whole ride), < duration_s.
    start_distance_m : float
        Distance of the front wheel along the road at t = 0 [m] (default 0); the rear wheel is
        (a + b) behind it. Roads defined only on [0, L] (random, measured) need >= a + b.
    mode : Mode
        ``Mode.RIG`` (default) or ``Mode.DRIVE`` (sim.drive).
    drive : DriveOptions
        Switches of the drive mode (recorded for rig rides too, where they do nothing).
    """

    vehicle: Vehicle
    road: Road
    speed_m_s: float
    duration_s: float
    output_rate_hz: float = DEFAULT_OUTPUT_RATE_HZ
    timestep_s: float = DEFAULT_TIMESTEP_S
    integrator: Integrator = DEFAULT_INTEGRATOR
    stats_start_s: float = 0.0
    start_distance_m: float = 0.0
    mode: Mode = Mode.RIG
    drive: DriveOptions = field(default_factory=DriveOptions)

    def __post_init__(self) -> None:
        if not isinstance(self.mode, Mode):
            raise TypeError(
                f"mode = {self.mode!r} is not a Mode; allowed: {', '.join(m.name for m in Mode)}"
            )
        if not isinstance(self.drive, DriveOptions):
            raise TypeError(f"drive = {self.drive!r} is not a models.mjcf_drive.DriveOptions")
        if not isinstance(self.vehicle, Vehicle):
            raise TypeError(f"vehicle = {self.vehicle!r} is not a models.Vehicle")
        if not isinstance(self.road, Road):
            raise TypeError(f"road = {self.road!r} is not a roads.Road")
        if not isinstance(self.integrator, Integrator):
            raise TypeError(
                f"integrator = {self.integrator!r} is not an Integrator; allowed: "
                f"{', '.join(i.name for i in Integrator)}"
            )
        for name in ("speed_m_s", "duration_s", "output_rate_hz", "timestep_s"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} = {value!r} is out of range; allowed: finite and > 0")
        step_rate = 1.0 / self.timestep_s
        ratio = step_rate / self.output_rate_hz
        if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-6 * ratio:
            raise ValueError(
                f"output_rate_hz = {self.output_rate_hz!r} is out of range; allowed: the step "
                f"rate 1/timestep_s = {step_rate:.6g} Hz divided by a whole number "
                f"(e.g. {step_rate / max(1, round(ratio)):.6g} Hz)"
            )
        steps = self.duration_s / self.timestep_s
        if round(steps) < 1 or abs(steps - round(steps)) > 1e-6:
            raise ValueError(
                f"duration_s = {self.duration_s!r} is out of range; allowed: a whole number of "
                f"time steps of {self.timestep_s!r} s "
                f"(e.g. {max(1, round(steps)) * self.timestep_s!r})"
            )
        if not (math.isfinite(self.stats_start_s) and 0.0 <= self.stats_start_s < self.duration_s):
            raise ValueError(
                f"stats_start_s = {self.stats_start_s!r} is out of range; allowed: "
                f"0 <= stats_start_s < duration_s = {self.duration_s!r}"
            )

        if not math.isfinite(self.start_distance_m):
            raise ValueError(
                f"start_distance_m = {self.start_distance_m!r} is out of range; allowed: finite"
            )

    def wheel_inputs(self, time_s):
        """Road height [m] and rate [m/s] under front/rear wheel at ``time_s``, each (n, 2)."""
        t = np.asarray(time_s, dtype=float) + self.start_distance_m / self.speed_m_s
        return self.road.wheel_inputs(t, self.speed_m_s, self.vehicle.wheelbase_m)

    @property
    def n_steps(self) -> int:
        """Number of MuJoCo steps."""
        return round(self.duration_s / self.timestep_s)

    @property
    def decimation(self) -> int:
        """Steps per output sample."""
        return round(1.0 / (self.timestep_s * self.output_rate_hz))

    @property
    def n_output(self) -> int:
        """Number of output samples, at t = 0, 1/rate, ... < duration_s."""
        return -(-self.n_steps // self.decimation)

    def to_attrs(self) -> dict:
        """The full configuration as JSON-able plain values (vehicle and road as nested dicts)."""
        return {
            "vehicle": self.vehicle.to_dict(),
            "road": self.road.to_attrs(),
            "speed_m_s": float(self.speed_m_s),
            "duration_s": float(self.duration_s),
            "output_rate_hz": float(self.output_rate_hz),
            "timestep_s": float(self.timestep_s),
            "integrator": self.integrator.name,
            "stats_start_s": float(self.stats_start_s),
            "start_distance_m": float(self.start_distance_m),
            "mode": self.mode.name,
            "drive_options": self.drive.to_attrs(),
        }


@dataclass(frozen=True)
class LiftOffStats:
    """Lift-off statistics per tyre, counted at the step rate over t >= ``start_s``.

    Attributes
    ----------
    share_off_ground : (2,) ndarray
        Share of steps with zero tyre force, front/rear [1].
    longest_flight_s : (2,) ndarray
        Longest uninterrupted time with zero tyre force [s].
    n_liftoffs : (2,) ndarray of int
        Number of contact-to-flight transitions.
    min_tyre_force_n : (2,) ndarray
        Smallest tyre force [N] (0 if the tyre left the road).
    start_s : float
        Start of the counting window [s].
    """

    share_off_ground: np.ndarray
    longest_flight_s: np.ndarray
    n_liftoffs: np.ndarray
    min_tyre_force_n: np.ndarray
    start_s: float

    def to_attrs(self) -> dict:
        """Plain values (lists of floats / ints) for result metadata."""
        return {
            "share_off_ground": [float(x) for x in self.share_off_ground],
            "longest_flight_s": [float(x) for x in self.longest_flight_s],
            "n_liftoffs": [int(x) for x in self.n_liftoffs],
            "min_tyre_force_n": [float(x) for x in self.min_tyre_force_n],
            "start_s": float(self.start_s),
        }


@dataclass(frozen=True)
class RideResult:
    """Recorded ride at the output rate (n samples), plus step-rate lift-off statistics.

    Attributes
    ----------
    config : RideConfig
    t_s : (n,) ndarray
        Time [s].
    bounce_m, pitch_rad, pitch_rate_rad_s, pitch_acc_rad_s2 : (n,) ndarray
        Bounce z [m] (up, 0 = static), pitch phi [rad] (nose-up), its rate [rad/s] and
        acceleration [rad/s^2].
    road_m : (n, 2) ndarray
        Road height under the front and rear wheel [m].
    tyre_force_n : (n, 2) ndarray
        Tyre force front/rear [N], >= 0 (compression).
    in_contact : (n, 2) ndarray of bool
        Tyre force > 0.
    liftoff : LiftOffStats
    extra : dict of str to ndarray
        Drive mode only (:data:`DRIVE_DATASET_UNITS`): position_m, speed_m_s (n,) of the
        carriage; drive_force_n (n,) the servo force that holds the speed; drive_height_m (n,)
        height of its line of action above the mean road under the wheels; surface_m (n, 2)
        the effective road of each tyre (road, or disc envelope minus R); contact_x_m (n, 2)
        where each tyre touches the road; tyre_fx_n (n, 2) the longitudinal component of each
        tyre force on the vehicle (0 unless ``horizontal_forces``).
    """

    config: RideConfig
    t_s: np.ndarray
    bounce_m: np.ndarray
    pitch_rad: np.ndarray
    pitch_rate_rad_s: np.ndarray
    pitch_acc_rad_s2: np.ndarray
    road_m: np.ndarray
    tyre_force_n: np.ndarray
    in_contact: np.ndarray
    liftoff: LiftOffStats = field(repr=False)
    extra: dict = field(default_factory=dict, repr=False)

    def datasets(self) -> dict[str, np.ndarray]:
        """The recorded arrays by dataset name (keys of :meth:`units`)."""
        return {name: getattr(self, name) for name in DATASET_UNITS} | dict(self.extra)

    def units(self) -> dict[str, str]:
        """Units of :meth:`datasets`."""
        return dict(DATASET_UNITS) | {k: DRIVE_DATASET_UNITS[k] for k in self.extra}


class _LiftOffCounter:
    """Accumulates :class:`LiftOffStats` over chunks (flights may span chunk boundaries)."""

    def __init__(self, start_step: int, dt: float):
        self.start_step, self.dt = start_step, dt
        self.n = 0
        self.off = np.zeros(2, dtype=np.int64)
        self.run = np.zeros(2, dtype=np.int64)  # current flight length [steps]
        self.longest = np.zeros(2, dtype=np.int64)
        self.liftoffs = np.zeros(2, dtype=np.int64)
        self.was_off = np.zeros(2, dtype=bool)
        self.min_force = np.full(2, np.inf)

    def add(self, first_step: int, force: np.ndarray) -> None:
        skip = max(0, self.start_step - first_step)
        force = force[skip:]
        if force.shape[0] == 0:
            return
        off = force <= 0.0
        self.n += off.shape[0]
        self.off += off.sum(axis=0)
        self.min_force = np.minimum(self.min_force, force.min(axis=0))
        for j in range(2):
            o = off[:, j]
            prev = np.concatenate([[self.was_off[j]], o[:-1]])
            self.liftoffs[j] += np.count_nonzero(o & ~prev)
            # Lengths of the runs of True, the first one continuing the carried run.
            edges = np.flatnonzero(np.diff(np.concatenate([[0], o.astype(np.int8), [0]])))
            starts, ends = edges[0::2], edges[1::2]
            lengths = ends - starts
            if lengths.size and starts[0] == 0:
                lengths[0] += self.run[j]
            elif self.run[j]:
                self.longest[j] = max(self.longest[j], self.run[j])
            if lengths.size:
                self.longest[j] = max(self.longest[j], lengths.max())
                self.run[j] = lengths[-1] if ends[-1] == o.shape[0] else 0
            else:
                self.run[j] = 0
            self.was_off[j] = o[-1]

    def result(self, start_s: float) -> LiftOffStats:
        return LiftOffStats(
            share_off_ground=self.off / max(self.n, 1),
            longest_flight_s=self.longest * self.dt,
            n_liftoffs=self.liftoffs.copy(),
            min_tyre_force_n=self.min_force,
            start_s=start_s,
        )


def _diverged(config: RideConfig, t_s: float, reason: str) -> RideDivergedError:
    f_max = float(np.max(modes(config.vehicle).freq_hz))
    stable = 2.0 / (2.0 * math.pi * f_max)
    return RideDivergedError(
        f"ride diverged at t = {t_s:.6g} s ({reason}) with timestep_s = {config.timestep_s!r} "
        f"and integrator {config.integrator.name}: the time step is too large for this vehicle "
        f"(fastest natural mode {f_max:.4g} Hz; explicit integration is unstable above about "
        f"{stable:.3g} s and inaccurate well before); use timestep_s <= {DEFAULT_TIMESTEP_S!r} "
        "(the validated default), or check the road for unphysically large inputs"
    )


def _check_batch(configs: list[RideConfig]) -> None:
    keys = ("duration_s", "output_rate_hz", "timestep_s", "integrator", "stats_start_s", "mode")
    if not all(isinstance(c, RideConfig) for c in configs):
        raise TypeError("run_rides: every config must be a RideConfig")
    for c in configs[1:]:
        for k in keys:
            if getattr(c, k) != getattr(configs[0], k):
                raise ValueError(
                    f"run_rides: all configs must share {', '.join(keys)}; {k} = "
                    f"{getattr(c, k)!r} differs from {getattr(configs[0], k)!r}"
                )


def _check_chunk(configs, datas, state, sensordata, i0: int, n: int, dt: float, qadr) -> None:
    """Raise RideDivergedError if a chunk of rollout steps [i0, i0 + n) went wrong.

    Checks MuJoCo warnings, non-finite state or sensors, the time not advancing (MuJoCo
    resets a diverged simulation) and bounce/pitch leaving the small-angle model's range.
    ``qadr`` are the qpos addresses of bounce and pitch. Shared by the rig and drive modes.
    """
    for d in datas:
        bad = [mujoco.mjtWarning(w).name for w in range(len(d.warning)) if d.warning[w].number]
        if bad:
            raise _diverged(configs[0], (i0 + n) * dt, f"MuJoCo warnings {', '.join(bad)}")
    for b, c in enumerate(configs):
        st, sd = state[b], sensordata[b]
        if not (np.all(np.isfinite(st)) and np.all(np.isfinite(sd))):
            row = int(np.argmax(~np.isfinite(st).all(axis=1) | ~np.isfinite(sd).all(axis=1)))
            raise _diverged(c, (i0 + row) * dt, "non-finite state")
        expected_end = (i0 + n) * dt
        if abs(st[-1, 0] - expected_end) > 1e-6 * max(1.0, expected_end):
            raise _diverged(c, float(st[-1, 0]), "simulation reset, time did not advance")
        q = st[:, 1 + np.array(qadr)]
        out = (np.abs(q[:, 1]) > _MAX_PITCH_RAD) | (np.abs(q[:, 0]) > _MAX_BOUNCE_M)
        if np.any(out):
            raise _diverged(
                c,
                (i0 + int(np.argmax(out)) + 1) * dt,
                f"|pitch| > {_MAX_PITCH_RAD} rad or |bounce| > {_MAX_BOUNCE_M} m",
            )


def run_ride(config: RideConfig) -> RideResult:
    """Simulate one ride on one thread (see :func:`run_rides`)."""
    return run_rides([config], nthread=1)[0]


def run_rides(configs, nthread: int | None = None) -> list[RideResult]:
    """Simulate several rides in one batched rollout.

    Parameters
    ----------
    configs : sequence of RideConfig
        Rides that share duration, output rate, time step, integrator and statistics window
        (vehicles, roads and speeds may differ).
    nthread : int, optional
        Threads of the rollout; default min(len(configs), os.cpu_count()).

    Returns
    -------
    list of RideResult
        In the order of ``configs``; each equals :func:`run_ride` of that config bit for bit.

    Raises
    ------
    RideDivergedError
        If any ride diverges; checked after each chunk.
    """
    configs = list(configs)
    if not configs:
        return []
    _check_batch(configs)
    c0 = configs[0]
    if c0.mode is Mode.DRIVE:
        from .drive import run_drive_rides  # sim.drive builds on this module

        return run_drive_rides(configs, nthread)
    nb = len(configs)
    nthread = min(nb, os.cpu_count() or 1) if nthread is None else max(1, min(nthread, nb))
    dt, dec, n_steps = c0.timestep_s, c0.decimation, c0.n_steps
    models = [build_model(c.vehicle, dt, c.integrator) for c in configs]
    m0 = models[0]
    datas = [mujoco.MjData(m0) for _ in range(nthread)]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.zeros((nb, mujoco.mj_stateSize(m0, spec)))
    for i, (m, c) in enumerate(zip(models, configs, strict=True)):
        # Start at rest with the contact points at the road height (static tyre deflection):
        # no spring step at t = 0 when the road does not start at height 0 (the dampers see
        # the road rate, a finite force). Also fails early if the road is too short.
        h, _ = c.wheel_inputs(np.array([0.0, c.n_steps * dt]))
        d = mujoco.MjData(m)
        wb, a, b_ = c.vehicle.wheelbase_m, c.vehicle.a, c.vehicle.b
        pitch, bounce = m.joint("pitch").id, m.joint("bounce").id
        d.qpos[m.jnt_qposadr[pitch]] = (h[0, 0] - h[0, 1]) / wb
        d.qpos[m.jnt_qposadr[bounce]] = (b_ * h[0, 0] + a * h[0, 1]) / wb
        mujoco.mj_getState(m, d, state0[i], spec)
    act = [m0.actuator(f"{s}_tyre").id for s in ("front", "rear")]
    sens = {
        name: m0.sensor_adr[m0.sensor(name).id]
        for name in (
            "bounce_m",
            "pitch_rad",
            "pitch_rate_rad_s",
            "chassis_angacc_rad_s2",
            "front_tyre_force_n",
            "rear_tyre_force_n",
        )
    }
    qadr = [m0.jnt_qposadr[m0.joint(j).id] for j in ("bounce", "pitch")]
    ctrl_shift = 0.5 * dt if c0.integrator is Integrator.RK4 else 0.0
    n_out = c0.n_output
    out = {
        "bounce_m": np.empty((nb, n_out)),
        "pitch_rad": np.empty((nb, n_out)),
        "pitch_rate_rad_s": np.empty((nb, n_out)),
        "pitch_acc_rad_s2": np.empty((nb, n_out)),
        "tyre_force_n": np.empty((nb, n_out, 2)),
    }
    start_step = math.ceil(c0.stats_start_s / dt - 1e-9)
    counters = [_LiftOffCounter(start_step, dt) for _ in configs]
    chunk = max(dec, (CHUNK_STEPS // dec) * dec)  # whole output periods per chunk
    nstate = state0.shape[1]
    k_out = 0
    for i0 in range(0, n_steps, chunk):
        n = min(chunk, n_steps - i0)
        if i0 == 0 or n != chunk:  # buffers reused by every full chunk
            ctrl = np.zeros((nb, n, m0.nu))
            state = np.empty((nb, n, nstate))
            sensordata = np.empty((nb, n, m0.nsensordata))
        t_ctrl = (i0 + np.arange(n)) * dt + ctrl_shift
        for b, c in enumerate(configs):
            h, r = c.wheel_inputs(t_ctrl)
            ctrl[b][:, act] = tyre_control(c.vehicle, h, r)
        rollout.rollout(models, datas, state0, ctrl, state=state, sensordata=sensordata)
        _check_chunk(configs, datas, state, sensordata, i0, n, dt, qadr)
        for b in range(nb):
            sd = sensordata[b]
            force = sd[:, [sens["front_tyre_force_n"], sens["rear_tyre_force_n"]]]
            counters[b].add(i0, force)
        first = (-i0) % dec
        pick = np.arange(first, n, dec)
        kk = slice(k_out, k_out + pick.size)
        sd = sensordata[:, pick]
        out["bounce_m"][:, kk] = sd[:, :, sens["bounce_m"]]
        out["pitch_rad"][:, kk] = sd[:, :, sens["pitch_rad"]]
        out["pitch_rate_rad_s"][:, kk] = sd[:, :, sens["pitch_rate_rad_s"]]
        # Global angular acceleration; the pitch axis is -y, so pitch_acc = -angacc_y.
        out["pitch_acc_rad_s2"][:, kk] = -sd[:, :, sens["chassis_angacc_rad_s2"] + 1]
        out["tyre_force_n"][:, kk, 0] = sd[:, :, sens["front_tyre_force_n"]]
        out["tyre_force_n"][:, kk, 1] = sd[:, :, sens["rear_tyre_force_n"]]
        k_out += pick.size
        state0 = np.ascontiguousarray(state[:, -1, :])
    t_out = np.arange(n_out) * (dec * dt)
    results = []
    for b, c in enumerate(configs):
        road_m, _ = c.wheel_inputs(t_out)
        force = out["tyre_force_n"][b]
        results.append(
            RideResult(
                config=c,
                t_s=t_out.copy(),
                bounce_m=out["bounce_m"][b].copy(),
                pitch_rad=out["pitch_rad"][b].copy(),
                pitch_rate_rad_s=out["pitch_rate_rad_s"][b].copy(),
                pitch_acc_rad_s2=out["pitch_acc_rad_s2"][b].copy(),
                road_m=np.asarray(road_m, dtype=float),
                tyre_force_n=force.copy(),
                in_contact=force > 0.0,
                liftoff=counters[b].result(start_step * dt),
            )
        )
    return results
