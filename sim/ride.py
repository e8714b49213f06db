"""A ride: the MuJoCo vehicle at constant speed over a road, recorded at an output rate.

One engine for every :class:`~porpoise.models.Mode`: the mode's road input
(:mod:`porpoise.sim.road_input`) builds the model, its initial state and the per-step
controls, precomputed per chunk; the steps run natively in ``mujoco.rollout.rollout`` (no
Python loop per step), batched over rides; one list of sensors
(:data:`porpoise.models.SENSORS`) is recorded.

Long rides run in chunks of :data:`CHUNK_STEPS` steps, each continuing from the final state
of the previous one (bit for bit the same as one call), so memory stays bounded. The output is
decimated by *picking* every ``decimation``-th step (no averaging, which would bias
amplitudes by the sinc of the averaging window); the fast dynamics are resolved at the step
rate, and the lift-off statistics (:class:`~porpoise.sim.LiftOffStats`) are accumulated at the
step rate before decimation, so short flights are not lost.

A diverging run (non-finite state, MuJoCo warnings, time not advancing, or a state far
outside the small-angle model) raises :class:`~porpoise.sim.RideDivergedError` naming what to
change (:mod:`porpoise.sim.divergence`).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import mujoco
import numpy as np
from mujoco import rollout

from porpoise.models import (
    DEFAULT_INTEGRATOR,
    DEFAULT_TIMESTEP_S,
    DriveOptions,
    Integrator,
    Mode,
    Vehicle,
    sensor_column,
)
from porpoise.roads import Road

from .divergence import check_chunk
from .liftoff import LiftOffCounter, LiftOffStats
from .road_input import control_time_s, road_input

__all__ = [
    "CHUNK_STEPS",
    "COMMON_DATASETS",
    "DATASET_UNITS",
    "DEFAULT_OUTPUT_RATE_HZ",
    "RideConfig",
    "RideResult",
    "run_ride",
    "run_rides",
]

DEFAULT_OUTPUT_RATE_HZ = 200.0
CHUNK_STEPS = 20_000

#: Every dataset a ride can record, with its units.
DATASET_UNITS = {
    "t_s": "s",
    "bounce_m": "m",
    "pitch_rad": "rad",
    "pitch_rate_rad_s": "rad/s",
    "pitch_acc_rad_s2": "rad/s^2",
    "road_m": "m",
    "tyre_force_n": "N",
    "in_contact": "1",
    # Drive mode only:
    "position_m": "m",
    "speed_m_s": "m/s",
    "drive_force_n": "N",
    "drive_height_m": "m",
    "surface_m": "m",
    "contact_x_m": "m",
    "tyre_fx_n": "N",
    # Fiala mode only:
    "tyre_slip": "1",
    "wheel_torque_n_m": "N m",
    "wheel_spin_rad_s": "rad/s",
    "rolling_moment_n_m": "N m",
}
#: The datasets every ride has (the rest are its mode's extras).
COMMON_DATASETS = (
    "t_s",
    "bounce_m",
    "pitch_rad",
    "pitch_rate_rad_s",
    "pitch_acc_rad_s2",
    "road_m",
    "tyre_force_n",
    "in_contact",
)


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
        MuJoCo step [s], > 0 (default and its accuracy: :mod:`porpoise.models.mjcf_options`).
    integrator : Integrator
    stats_start_s : float
        Start [s] of the window of the lift-off statistics (0 = whole ride), < duration_s.
    start_distance_m : float
        Distance of the front wheel along the road at t = 0 [m] (default 0); the rear wheel is
        (a + b) behind it. Roads defined only on [0, L] (random, measured) need >= a + b.
    mode : Mode
        ``Mode.RIG`` (default) or ``Mode.DRIVE`` (:mod:`porpoise.sim.road_input`).
    drive : DriveOptions
        Switches of the drive mode (all off, the default, for rig rides).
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
            raise TypeError(f"drive = {self.drive!r} is not a porpoise.models.DriveOptions")
        if self.mode is Mode.RIG and self.drive != DriveOptions():
            raise ValueError(
                f"drive = {self.drive!r} is not allowed with mode = Mode.RIG; allowed: the "
                "default DriveOptions() (the switches act in Mode.DRIVE only)"
            )
        if not isinstance(self.vehicle, Vehicle):
            raise TypeError(f"vehicle = {self.vehicle!r} is not a porpoise.models.Vehicle")
        if not isinstance(self.road, Road):
            raise TypeError(f"road = {self.road!r} is not a porpoise.roads.Road")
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
    final_state : (n_state,) ndarray
        MuJoCo's ``mjSTATE_FULLPHYSICS`` state after the last step (time, qpos, qvel, act,
        ...): where a continuing ride (a frequency sweep) starts, ``run_rides(...,
        initial_states=...)``.
    extra : dict of str to ndarray
        Drive mode only (units in :data:`DATASET_UNITS`): position_m, speed_m_s (n,) of the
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
    final_state: np.ndarray = field(default=None, repr=False)
    extra: dict = field(default_factory=dict, repr=False)

    def datasets(self) -> dict[str, np.ndarray]:
        """The recorded arrays by dataset name (keys of :meth:`units`)."""
        return {name: getattr(self, name) for name in COMMON_DATASETS} | dict(self.extra)

    def units(self) -> dict[str, str]:
        """Units of each of :meth:`datasets`."""
        return {name: DATASET_UNITS[name] for name in self.datasets()}


def _check_batch(configs: list[RideConfig]) -> None:
    keys = (
        "duration_s",
        "output_rate_hz",
        "timestep_s",
        "integrator",
        "stats_start_s",
        "mode",
        "drive",
    )
    if not all(isinstance(c, RideConfig) for c in configs):
        raise TypeError("run_rides: every config must be a RideConfig")
    for c in configs[1:]:
        for k in keys:
            if getattr(c, k) != getattr(configs[0], k):
                raise ValueError(
                    f"run_rides: all configs must share {', '.join(keys)}; {k} = "
                    f"{getattr(c, k)!r} differs from {getattr(configs[0], k)!r}"
                )


def run_ride(config: RideConfig) -> RideResult:
    """Simulate one ride on one thread (see :func:`run_rides`)."""
    return run_rides([config], nthread=1)[0]


def run_rides(configs, nthread: int | None = None, initial_states=None) -> list[RideResult]:
    """Simulate several rides in one batched rollout.

    Parameters
    ----------
    configs : sequence of RideConfig
        Rides that share duration, output rate, time step, integrator, statistics window,
        mode and drive options (vehicles, roads and speeds may differ).
    nthread : int, optional
        Threads of the rollout; default min(len(configs), os.cpu_count()).
    initial_states : sequence of (ndarray or None), optional
        Per ride, a ``final_state`` of an earlier ride of the same model to continue from
        (its time is reset to 0, the ride's own clock); None starts at rest on the road.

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
    nb = len(configs)
    nthread = min(nb, os.cpu_count() or 1) if nthread is None else max(1, min(nthread, nb))
    dt, dec, n_steps = c0.timestep_s, c0.decimation, c0.n_steps
    inputs = [road_input(c) for c in configs]
    models = [i.model for i in inputs]
    m0 = models[0]
    state0 = _initial_states(inputs, initial_states)
    datas = [mujoco.MjData(m0) for _ in range(nthread)]
    tyre_cols = [sensor_column(m0, f"{s}_tyre_force_n") for s in ("front", "rear")]
    qadr = [m0.joint(j).qposadr[0] for j in ("bounce", "pitch")]
    n_out = c0.n_output
    recorded = np.empty((nb, n_out, m0.nsensordata))  # the sensors at the output samples
    start_step = math.ceil(c0.stats_start_s / dt - 1e-9)
    counters = [LiftOffCounter(start_step, dt) for _ in configs]
    chunk = max(dec, (CHUNK_STEPS // dec) * dec)  # whole output periods per chunk
    k_out = 0
    for i0 in range(0, n_steps, chunk):
        n = min(chunk, n_steps - i0)
        t_ctrl = control_time_s(c0, i0, n)
        ctrl = np.array([i.controls(t_ctrl) for i in inputs])
        if i0 == 0 or n != chunk:  # buffers reused by every full chunk
            state = np.empty((nb, n, state0.shape[1]))
            sensordata = np.empty((nb, n, m0.nsensordata))
        rollout.rollout(
            models,
            datas,
            state0,
            ctrl,
            control_spec=inputs[0].control_spec,
            state=state,
            sensordata=sensordata,
        )
        check_chunk(configs, datas, state, sensordata, i0, n, dt, qadr)
        for b in range(nb):
            counters[b].add(i0, sensordata[b][:, tyre_cols])
        pick = np.arange((-i0) % dec, n, dec)
        recorded[:, k_out : k_out + pick.size] = sensordata[:, pick]
        k_out += pick.size
        state0 = np.ascontiguousarray(state[:, -1, :])
    t_out = np.arange(n_out) * (dec * dt)
    return [
        _result(inp, recorded[b], t_out, counters[b].result(start_step * dt), state0[b])
        for b, inp in enumerate(inputs)
    ]


def _initial_states(inputs, given) -> np.ndarray:
    """Start states (nb, n_state): at rest on the road, or the given states at time 0."""
    given = [None] * len(inputs) if given is None else list(given)
    if len(given) != len(inputs):
        raise ValueError(
            f"initial_states has {len(given)} entries; allowed: one per config ({len(inputs)})"
        )
    out = []
    for inp, state in zip(inputs, given, strict=True):
        if state is None:
            out.append(inp.initial_state())
            continue
        state = np.array(state, dtype=float)
        n = mujoco.mj_stateSize(inp.model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        if state.shape != (n,) or not np.all(np.isfinite(state)):
            raise ValueError(
                f"initial_states: a state of shape {state.shape} is not allowed; allowed: a "
                f"finite mjSTATE_FULLPHYSICS vector of {n} values of the same model"
            )
        state[0] = 0.0  # the ride's own clock: controls are indexed from t = 0
        out.append(state)
    return np.array(out)


def _result(inp, recorded, t_out, liftoff: LiftOffStats, final_state) -> RideResult:
    """One ride's series from its recorded sensor rows (n_out, nsensordata)."""
    m = inp.model

    def read(name: str) -> np.ndarray:
        return recorded[:, sensor_column(m, name)].copy()

    # Global angular acceleration; the pitch axis is -y, so pitch_acc = -angacc_y.
    pitch_acc = -recorded[:, sensor_column(m, "chassis_angacc_rad_s2") + 1]
    force = np.column_stack([read("front_tyre_force_n"), read("rear_tyre_force_n")])
    road_m, _ = inp.config.wheel_inputs(t_out)
    return RideResult(
        config=inp.config,
        t_s=t_out.copy(),
        bounce_m=read("bounce_m"),
        pitch_rad=read("pitch_rad"),
        pitch_rate_rad_s=read("pitch_rate_rad_s"),
        pitch_acc_rad_s2=pitch_acc,
        road_m=np.asarray(road_m, dtype=float),
        tyre_force_n=force,
        in_contact=force > 0.0,
        liftoff=liftoff,
        final_state=np.array(final_state),
        extra=inp.extra(read, t_out),
    )
