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

import functools
import math
import os
import threading
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np
from mujoco import rollout

from porpoise.models import (
    DEFAULT_INTEGRATOR,
    DEFAULT_TIMESTEP_S,
    SENSORS,
    DrivenAxles,
    DriveOptions,
    Integrator,
    Mode,
    Vehicle,
    build_mjcf_batch,
    sensor_columns,
    state_column,
)
from porpoise.roads import Road

from .batch import BatchLayout
from .divergence import (
    RideDivergedError,
    check_chunk,
    chunk_within_limits,
    quiet_mujoco_log,
    road_limits,
)
from .liftoff import LiftOffCounter, LiftOffStats
from .road_input import control_time_s, road_input
from .runtime import mujoco_profiler_off
from .steady_stop import SteadyStop, StopRecord

__all__ = [
    "CHUNK_STEPS",
    "COMMON_DATASETS",
    "DATASET_UNITS",
    "DEFAULT_OUTPUT_RATE_HZ",
    "RideConfig",
    "RideResult",
    "VEHICLES_PER_MODEL",
    "run_ride",
    "run_rides",
]

DEFAULT_OUTPUT_RATE_HZ = 200.0
CHUNK_STEPS = 20_000
# Most values (state and sensors of every ride) held per chunk: 1e7 doubles, 80 MB.
_CHUNK_VALUES = 10_000_000
_FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS
# The columns of the small state check_chunk gets: time, bounce, pitch (qadr 0, 1 after 1).
_CHECK_QADR = [0, 1]
# Chunk length [s] of rides with a stopping rule: how late after converging a ride can end.
_STOP_CHUNK_S = 1.0

#: Vehicles per MuJoCo model by mode (:func:`run_rides`), chosen by
#: ``benchmarks/bench_ride.py``: per-vehicle step rate against vehicles per model, the
#: smallest count within a few percent of the best. Measured on one thread (M vehicle-steps
#: per second): rig 1: 0.22, 4: 0.51, 8: 0.64, 16: 0.73, 32: 0.81, 64: 0.87; Fiala 1: 0.11,
#: 4: 0.14, 8: 0.14, 16: 0.17, 32: 0.17. The drive mode, between the two, takes the Fiala
#: mode's count. More vehicles per model also means longer waits for a pack's slowest ride.
VEHICLES_PER_MODEL = {Mode.RIG: 32, Mode.DRIVE: 16, Mode.FIALA: 16}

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
                # to 10 digits: a suggestion rounded to 6 (166.667) fails the 1e-6 test
                f"(e.g. {step_rate / max(1, round(ratio)):.10g} Hz)"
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
        if self.mode is Mode.FIALA:
            self._check_holds_its_path()

    def _check_holds_its_path(self) -> None:
        """A Fiala vehicle must keep its constant-speed path on a road with height (module
        docstring of porpoise.sim.road_input: the road reaches the tyres along it)."""
        from porpoise.models import max_drawbar_pull_n

        bound = self.road.height_bound_m()
        if bound is not None and bound == 0.0:
            return  # a flat road: where the vehicle is does not matter (a coast-down, a stall)
        if self.drive.driven_axles is DrivenAxles.NONE:
            # The road reaches the tyres along the path s0 + V t (their contact frames are
            # precomputed controls, sim/road_input.py): a coasting vehicle slows down and
            # falls behind it (85 m after 30 s at 12 m/s), where each tyre's tangent plane
            # no longer describes the road under it.
            raise ValueError(
                f"driven_axles = 'none' is not allowed on a {type(self.road).__name__}"
                " (its height reaches the tyres along the constant-speed path s0 + V t, "
                "which a coasting vehicle leaves); allowed: 'cg', 'front', 'rear' or "
                "'both', or 'none' on a flat road (a harmonic road of amplitude 0: a "
                "coast-down)"
            )
        pull = self.drive.drawbar_pull_n
        limit = max_drawbar_pull_n(
            self.vehicle, self.drive.driven_axles, self.drive.drawbar_height_m
        )
        if pull > 0.0 and pull >= limit:
            raise ValueError(
                f"drawbar_pull_n = {pull!r} is out of range on a {type(self.road).__name__}: "
                f"the {self.drive.driven_axles.value} axle(s) hold at most {limit:.6g} N at "
                "constant speed (each driven tyre's peak force at its load under the pull, "
                "within the drivetrain's torque limit, less the rolling resistance), so the "
                "vehicle would slow down and leave the constant-speed path its road is fed "
                f"along; allowed: a pull below {limit:.6g} N (within about 8 % of it the start "
                "transient can still stall it), or a flat road"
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
    stop : StopRecord
        How the ride ended: its duration, or a stopping rule (``run_rides(..., stops=...)``).
    extra : dict of str to ndarray
        Drive mode only (units in :data:`DATASET_UNITS`): position_m, speed_m_s (n,) along
        the road; drive_force_n (n,) the servo force that holds the speed; drive_height_m (n,)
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
    stop: StopRecord = field(default=None, repr=False)

    def datasets(self) -> dict[str, np.ndarray]:
        """The recorded arrays by dataset name (keys of :meth:`units`)."""
        return {name: getattr(self, name) for name in COMMON_DATASETS} | dict(self.extra)

    def units(self) -> dict[str, str]:
        """Units of each of :meth:`datasets`."""
        return {name: DATASET_UNITS[name] for name in self.datasets()}


def _check_batch(configs: list[RideConfig]) -> None:
    keys = ("output_rate_hz", "timestep_s", "integrator", "mode", "drive")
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


def run_rides(
    configs,
    nthread: int | None = None,
    initial_states=None,
    *,
    vehicles_per_model: int | None = None,
    errors: str = "raise",
    stops=None,
) -> list:
    """Simulate several rides in one native rollout, many vehicles per MuJoCo model.

    The rides are packed into models of up to ``vehicles_per_model`` independent vehicles
    (:func:`porpoise.models.build_model_batch`; :mod:`porpoise.sim.batch` maps the vectors),
    as many models as threads at least, and stepped together: one step of a model moves all
    its vehicles, so the per-step overhead is shared. Each ride's result equals its ride in a
    model of its own to round-off (tested: bit for bit on this machine), whatever it was
    packed with.

    Parameters
    ----------
    configs : sequence of RideConfig
        Rides that share output rate, time step, integrator, mode and drive options
        (vehicles, roads, speeds, durations and statistics windows may differ). A ride
        shorter than the longest is stepped on with its road continued and cut at its own
        duration (its result is its ride alone), so its road must reach as far: harmonic
        roads always do; a finite profile that does not is refused like a road too short.
    nthread : int, optional
        Threads of the rollout; default min(len(configs), os.cpu_count()).
    initial_states : sequence of (ndarray or None), optional
        Per ride, a ``final_state`` of an earlier ride of the same model to continue from
        (its time is reset to 0, the ride's own clock); None starts at rest on the road.
    vehicles_per_model : int, optional
        Most vehicles in one model; default :data:`VEHICLES_PER_MODEL` of the mode (measured,
        benchmarks/bench_ride.py). 1 gives one model per ride.
    errors : {"raise", "return"}
        On a diverging ride: raise its :class:`RideDivergedError` (default), or return it in
        that ride's place and finish the others. A diverging vehicle stops its whole model, so
        its model's rides are then run again one vehicle per model (the others' results are
        unchanged by that, to round-off).
    stops : sequence of (SteadyStop or None), optional
        Per ride, a rule that ends it once its steady response is measured
        (:mod:`porpoise.sim.steady_stop`); its series then end there, and ``stop`` of its
        result says when and with what error. Default: every ride runs its duration.

    Returns
    -------
    list of RideResult (or RideDivergedError with ``errors="return"``)
        In the order of ``configs``.

    Raises
    ------
    RideDivergedError
        If any ride diverges (``errors="raise"``); checked after each chunk.
    """
    configs = list(configs)
    if not configs:
        return []
    if errors not in ("raise", "return"):
        raise ValueError(f"errors = {errors!r} is not allowed; allowed: 'raise', 'return'")
    _check_batch(configs)
    quiet_mujoco_log()  # no MUJOCO_LOG.TXT in the working directory
    c0 = configs[0]
    nb = len(configs)
    nthread = min(nb, os.cpu_count() or 1) if nthread is None else max(1, min(nthread, nb))
    if vehicles_per_model is None:
        vehicles_per_model = VEHICLES_PER_MODEL[c0.mode]
    if not (isinstance(vehicles_per_model, int) and vehicles_per_model >= 1):
        raise ValueError(
            f"vehicles_per_model = {vehicles_per_model!r} is out of range; allowed: an integer >= 1"
        )
    stops = [None] * nb if stops is None else list(stops)
    if len(stops) != nb or not all(r is None or isinstance(r, SteadyStop) for r in stops):
        raise ValueError(
            f"stops has {len(stops)} entries; allowed: one SteadyStop or None per config ({nb})"
        )
    # Every road input spans the longest ride (packed rides step together); results are cut
    # at each ride's own duration.
    longest = max(c.duration_s for c in configs)
    inputs = [road_input(replace(c, duration_s=longest)) for c in configs]
    starts = _initial_states(inputs, initial_states)
    n_models = max(nthread, -(-nb // vehicles_per_model))
    size = -(-nb // n_models)
    n_models = -(-nb // size)
    # Vehicle j of model p is ride packs[p][j]; a short last model repeats its first ride
    # (stepped, never returned), so that every model has the same size for one rollout.
    packs = [list(range(p * size, min(nb, (p + 1) * size))) for p in range(n_models)]
    packs = [pack + [pack[0]] * (size - len(pack)) for pack in packs]
    try:
        return _run_packs(configs, inputs, starts, packs, nthread, stops)
    except RideDivergedError as error:
        if size == 1:
            if errors == "raise":
                raise
            return _one_by_one(configs, inputs, starts, stops, error)
    return _one_by_one(configs, inputs, starts, stops, None, errors)


def _columns(batch: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """``batch[:, :, cols]``, as a view where the columns are evenly spaced (one column of
    each vehicle of a model is: :class:`~porpoise.sim.batch.BatchLayout`), else a copy."""
    step = int(cols[1] - cols[0]) if cols.size > 1 else 1
    if step > 0 and np.array_equal(cols, cols[0] + step * np.arange(cols.size)):
        return batch[:, :, cols[0] : cols[-1] + 1 : step]
    return batch[:, :, cols]


def _gather(batch: np.ndarray, index: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """The rides' own vectors (n_rides, n, width) from the models' (n_models, n, batch_width):
    ``index`` (size, width) maps each vehicle's columns, ``rows`` picks model * size + vehicle."""
    n_models, n = batch.shape[:2]
    size, width = index.shape
    if size == 1 and np.array_equal(index[0], np.arange(width)) and width == batch.shape[2]:
        return batch[rows]
    own = batch[:, :, index]  # (n_models, n, size, width)
    return own.transpose(0, 2, 1, 3).reshape(n_models * size, n, width)[rows]


def _gather_tyre_major(batch: np.ndarray, index: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """As :func:`_gather`, but (n_rides, width, n): the steps last, the layout
    :class:`~porpoise.sim.liftoff.LiftOffCounter` reduces over. Each column of the vehicles
    is copied from its strided view (4 times faster than a fancy index at 32 per model)."""
    n_models, n = batch.shape[:2]
    size, width = index.shape
    out = np.empty((n_models, size, width, n))
    for w in range(width):
        out[:, :, w, :] = _columns(batch, index[:, w]).transpose(0, 2, 1)
    out = out.reshape(n_models * size, width, n)
    return out if np.array_equal(rows, np.arange(out.shape[0])) else out[rows]


def _one_by_one(configs, inputs, starts, stops, error, errors="return") -> list:
    """Each ride in a model of its own, its divergence its own (in place, or raised)."""
    if error is not None and len(configs) == 1:
        return [error]
    out = []
    for i in range(len(configs)):
        try:
            one = _run_packs(
                [configs[i]], [inputs[i]], starts[i : i + 1], [[0]], 1, stops[i : i + 1]
            )
            out.append(one[0])
        except RideDivergedError as e:
            if errors == "raise":
                raise
            out.append(e)
    return out


def _run_packs(configs, inputs, starts, packs, nthread, stops) -> list[RideResult]:
    """The rides stepped in ``packs`` (lists of ride indices, all of one size) of vehicles per
    model, each until its duration or its stopping rule (``stops``, per ride a
    :class:`~porpoise.sim.steady_stop.SteadyStop` or None); raises the first divergence."""
    c0 = configs[0]
    nb, size = len(configs), len(packs[0])
    dt, dec, rate = c0.timestep_s, c0.decimation, c0.output_rate_hz
    own_steps = np.array([c.n_steps for c in configs])  # each ride's own length
    n_steps = int(own_steps.max())
    m0 = inputs[0].model
    spec = inputs[0].control_spec

    def setup(packs):
        """The models of ``packs`` and the maps between their vectors and the rides'."""
        size = len(packs[0])
        if size == 1:
            models = [inputs[p[0]].model for p in packs]
        else:
            models = [_batch_model(tuple(configs[j].vehicle for j in p), c0) for p in packs]
        state_map = BatchLayout(m0, models[0], size, _FULL)
        ctrl_map = BatchLayout(m0, models[0], size, spec)
        sensor_cols = BatchLayout.sensors(m0, models[0], size)
        datas = [mujoco.MjData(models[0]) for _ in range(min(nthread, len(packs)))]
        return size, models, state_map, ctrl_map, sensor_cols, datas

    size, models, state_map, ctrl_map, sensor_cols, datas = setup(packs)
    state0 = np.stack([state_map.pack(starts[p]) for p in packs])
    columns, joint_state = _recorded_columns(m0, c0.mode)
    tyre_cols = [columns[f"{s}_tyre_force_n"] for s in ("front", "rear")]
    series_cols = [columns[name] for name in ("pitch_rad", "bounce_m")]
    qadr = [m0.joint(j).qposadr[0] for j in ("bounce", "pitch")]
    limits = road_limits(configs)  # |bounce|, |pitch| that cannot be out of range
    own_out = [c.n_output for c in configs]
    n_out = max(own_out)
    t_out = np.arange(n_out) * (dec * dt)
    nsd = m0.nsensordata
    # At the output samples: the sensors, then the joint sensors' numbers from the state.
    recorded = np.empty((nb, n_out, nsd + joint_state.size))
    start_steps = np.array([math.ceil(c.stats_start_s / dt - 1e-9) for c in configs])
    counter = LiftOffCounter(start_steps, dt, nb)
    # Whole output periods per chunk, and a bounded chunk memory for large batches; with
    # stopping rules, short chunks (the rides stop within about a second of converging).
    per_step = len(packs) * size * (state_map.width + m0.nsensordata)
    chunk = min(CHUNK_STEPS, max(1, _CHUNK_VALUES // per_step))
    if any(stops):
        chunk = min(chunk, round(_STOP_CHUNK_S / dt))
    chunk = max(dec, (chunk // dec) * dec)
    checks = [
        None if rule is None else list(rule.check_samples(rate, own_out[i]))
        for i, rule in enumerate(stops)
    ]
    ends = np.array(own_out)  # output samples kept per ride
    errors = np.full(nb, np.nan)
    stopped = np.zeros(nb, dtype=bool)  # ended: at steady state, or at its own duration
    steady = np.zeros(nb, dtype=bool)  # ended by its stopping rule
    final = np.empty((nb, state_map.width))
    live = list(range(len(packs)))  # models still stepping
    k_out = 0
    scratch = _thread_scratch()
    for i0 in range(0, n_steps, chunk):
        n = min(chunk, n_steps - i0)
        t_ctrl = control_time_s(c0, i0, n)
        rides = sorted({i for k in live for i in packs[k]})
        own = scratch.get("own", (nb, n, ctrl_map.width))  # rows of live rides are written
        for i in rides:
            inputs[i].controls(t_ctrl, out=own[i])
        ctrl = scratch.get("ctrl", (len(live), n, ctrl_map.batch_width))
        for row_k, k in enumerate(live):
            ctrl_map.pack(_rows(own, packs[k]), out=ctrl[row_k])
        with mujoco_profiler_off():
            state, sensordata = rollout.rollout(
                [models[k] for k in live], datas[: len(live)], state0[live], ctrl,
                control_spec=spec, persistent_pool=len(datas) > 1,
                state=scratch.get("state", (len(live), n, state_map.batch_width)),
                sensordata=scratch.get("sensordata", (len(live), n, models[0].nsensordata)),
            )  # fmt: skip
        # Ride i is vehicle j of live model k at its first place: row k * size + j.
        first = {}
        for row_k, k in enumerate(live):
            for j, i in enumerate(packs[k]):
                first.setdefault(i, row_k * size + j)
        going = [i for i in rides if not stopped[i]]
        rows = np.array([first[i] for i in going])
        # Only what is used leaves the batch arrays: the time, bounce and pitch of every
        # step (divergence checks), the tyre forces of every step (lift-off), all sensors and
        # the joint sensors' numbers (from the states) at the output samples, the state where
        # a ride ends. Everything is gathered only if something is not finite (check_chunk
        # then names the ride and the step).
        pick = np.arange((-i0) % dec, n, dec)
        going_configs = [inputs[i].config for i in going]  # their roads span the chunk
        if np.isfinite(state).all() and np.isfinite(sensordata).all():
            # Most chunks are shown in range by two columns of the states; the others are
            # checked against their roads step by step.
            abs_max = np.stack(
                [np.abs(_columns(state, state_map.index[:, 1 + a])).max(axis=1) for a in qadr],
                axis=-1,
            ).reshape(-1, 2)[rows]  # (rides, 2): largest |bounce|, |pitch| in the chunk
            time_s = state[:, :, state_map.index[0, 0]]
            if not chunk_within_limits(datas, time_s, abs_max, limits[going], i0, n, dt):
                checks_cols = state_map.index[:, [0, 1 + qadr[0], 1 + qadr[1]]]
                small = _gather(state, checks_cols, rows)
                check_chunk(going_configs, datas, small, small[:, :, :0], i0, n, dt,
                            _CHECK_QADR)  # fmt: skip
        else:
            full_state = _gather(state, state_map.index, rows)
            full_sensors = _gather(sensordata, sensor_cols, rows)
            check_chunk(going_configs, datas, full_state, full_sensors, i0, n, dt,
                        qadr)  # fmt: skip
        at = slice(k_out, k_out + pick.size)
        recorded[going, at, :nsd] = _gather(sensordata[:, pick], sensor_cols, rows)
        # What a joint sensor records at step i is the state at its start: row i - 1 of the
        # chunk's states, or the state the chunk started from.
        before = state[:, np.maximum(pick - 1, 0)]
        if pick.size and pick[0] == 0:
            before[:, 0] = state0[live]
        recorded[going, at, nsd:] = _gather(before, state_map.index[:, joint_state], rows)
        k_out += pick.size
        # Stopping rules: every check time now recorded, in order.
        stop_rows = {}
        for g, i in enumerate(going):
            while checks[i] and checks[i][0] <= k_out:
                sample = checks[i].pop(0)
                series = [recorded[i, :sample, col] for col in series_cols]
                errors[i] = stops[i].change(t_out[:sample], series, sample, rate)
                if errors[i] <= stops[i].rtol:
                    stop_rows[g] = sample * dec - i0  # steps of this chunk it keeps
                    ends[i] = sample
                    checks[i] = []
                    steady[i] = True
            if g not in stop_rows and own_steps[i] <= i0 + n:  # its own duration is reached
                stop_rows[g] = own_steps[i] - i0
        forces = _gather_tyre_major(sensordata, sensor_cols[:, tyre_cols], rows)
        whole = [g for g in range(len(going)) if g not in stop_rows]
        counter.add(i0, forces[whole], [going[g] for g in whole])
        last = _gather(state[:, -1:], state_map.index, rows)[:, 0]
        ending = {}  # steps kept -> the rides that end there (all at once: one count each)
        for g, keep in stop_rows.items():
            ending.setdefault(keep, []).append(g)
        for keep, gs in ending.items():
            counter.add(i0, forces[gs, :, :keep], [going[g] for g in gs])
            at = _gather(state[:, keep - 1 : keep], state_map.index, rows[gs])
            final[[going[g] for g in gs]] = at[:, 0]
            stopped[[going[g] for g in gs]] = True
        for g in whole:
            final[going[g]] = last[g]
        state0[live] = state[:, -1, :]
        live = [k for k in live if not all(stopped[i] for i in packs[k])]
        if not live:
            break
        # Rides that ended leave their models: once at most half the vehicles stepped are
        # still wanted, the others go on in fewer or smaller models from where they are (each
        # vehicle's arithmetic is its own, so their results do not change).
        wanted = list(dict.fromkeys(i for k in live for i in packs[k] if not stopped[i]))
        if size > 1 and 2 * len(wanted) <= len(live) * size:
            now = {}  # ride -> its state, from the first model it sits in
            for k in live:
                for j, row in zip(packs[k], state_map.unpack(state0[k]), strict=True):
                    now.setdefault(j, row)
            n_models = min(len(live), len(wanted))
            new_size = -(-len(wanted) // n_models)
            packs = [wanted[q : q + new_size] for q in range(0, len(wanted), new_size)]
            packs = [pack + [pack[0]] * (new_size - len(pack)) for pack in packs]
            size, models, state_map, ctrl_map, sensor_cols, datas = setup(packs)
            state0 = np.stack([state_map.pack(np.array([now[j] for j in p])) for p in packs])
            live = list(range(len(packs)))
    out = []
    for b, inp in enumerate(inputs):
        rule = stops[b]
        duration = configs[b].duration_s
        if steady[b]:
            record = StopRecord("steady", ends[b] * dec * dt, errors[b], rule.rtol, rule.window_s)
        elif rule is not None:
            record = StopRecord("duration", duration, errors[b], rule.rtol, rule.window_s)
        else:
            record = StopRecord("duration", duration, np.nan, np.nan, np.nan)
        e = ends[b]
        liftoff = counter.result(start_steps[b] * dt, b)
        result = _result(inp, recorded[b, :e], columns, t_out[:e], liftoff, final[b], record)
        out.append(replace(result, config=configs[b]))
    return out


class _Scratch:
    """Reused chunk arrays: a C-contiguous view of the first values of one flat buffer per
    name, grown when a larger shape is asked for.

    Why: every chunk of a batch needs its controls, states and sensors (tens of MB each), and
    freshly allocated memory is paid for by a page fault per 4 KiB page on first touch. On
    the 2-core virtual machine these campaigns are measured on that first touch costs up to
    10 ms per MB when the host has taken the pages back (measured: 0.02 s to 0.97 s to touch
    100 MB in a fresh process), more than the rollout of the chunk itself. A view is only
    valid until the next ``get`` of its name.
    """

    def __init__(self) -> None:
        self._buffers: dict[str, np.ndarray] = {}

    def get(self, name: str, shape: tuple) -> np.ndarray:
        size = math.prod(shape)
        buffer = self._buffers.get(name)
        if buffer is None or buffer.size < size:
            buffer = self._buffers[name] = np.empty(size)
        return buffer[:size].reshape(shape)


_SCRATCH = threading.local()


def _thread_scratch() -> _Scratch:
    """This thread's :class:`_Scratch`, kept from ride to ride.

    Why not one per call: a batch's state array is tens of MB (a full-model sweep step of 12
    rides: about 50 MB), above the 32 MiB from which glibc maps each allocation afresh, and
    numpy asks for transparent huge pages for large arrays, so every call paid the kernel's
    zeroing of fresh 2 MiB pages while the rollout copied its first states in (measured: 8 %
    of a full-model sweep step's samples in ``clear_page_erms`` under ``mj_getState``).
    ``_run_packs`` does not return views of it, and it never runs re-entrantly in a thread.
    """
    scratch = getattr(_SCRATCH, "scratch", None)
    if scratch is None:
        scratch = _SCRATCH.scratch = _Scratch()
    return scratch


@functools.lru_cache(maxsize=64)
def _batch_model_cached(xml: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(xml)


def _batch_model(vehicles: tuple, config: RideConfig) -> mujoco.MjModel:
    """The compiled model of ``vehicles`` in the mode of ``config`` (cached by its MJCF)."""
    xml = build_mjcf_batch(
        vehicles,
        config.timestep_s,
        config.integrator,
        mode=config.mode,
        drive=config.drive,
        visual=False,
        joint_sensors=False,
    )
    return _batch_model_cached(xml)


def _rows(array: np.ndarray, rows: list) -> np.ndarray:
    """``array[rows]``: a view where the rows are consecutive (a pack mostly is; a copy of a
    chunk's controls cost 4 % of a full-model sweep step), a copy otherwise."""
    if rows == list(range(rows[0], rows[0] + len(rows))):
        return array[rows[0] : rows[0] + len(rows)]
    return array[rows]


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


def _recorded_columns(model: mujoco.MjModel, mode: Mode) -> tuple[dict, np.ndarray]:
    """What the engine records at each output sample of a ride of the stepped ``model``:
    its sensordata, then the numbers of the joint sensors it lacks, from the state. Returns
    name -> column of such a row (every quantity :func:`porpoise.models.sensor_column` names)
    and the state columns of those joint sensors (:func:`porpoise.models.state_column`)."""
    columns = sensor_columns(model)
    joint = [s.name for s in SENSORS if mode in s.modes and s.is_joint and s.name not in columns]
    columns |= {name: model.nsensordata + j for j, name in enumerate(joint)}
    return columns, np.array([state_column(model, name) for name in joint], dtype=np.intp)


def _result(inp, recorded, columns, t_out, liftoff: LiftOffStats, final_state, stop) -> RideResult:
    """One ride's series from its recorded rows (n_out, nsensordata + the joint sensors read
    from the state): ``columns`` maps each quantity to its (first) column
    (:func:`_recorded_columns`)."""

    def read(name: str) -> np.ndarray:
        return recorded[:, columns[name]].copy()

    force = np.column_stack([read("front_tyre_force_n"), read("rear_tyre_force_n")])
    if inp.config.mode is Mode.RIG:
        # The rig's joint-space inertia is diag(m, J) with the pitch hinge at the centre of
        # gravity (no gravity or Coriolis term in pitch), and the tyres act on the tendons
        # z + a phi and z - b phi: J phi'' = a F1 - b F2, what MuJoCo's qacc is (tested
        # against the frameangacc sensor of the drive mode with its switches off).
        v = inp.config.vehicle
        pitch_acc = (v.a * force[:, 0] - v.b * force[:, 1]) / v.J
    else:
        # Global angular acceleration; the pitch axis is -y, so pitch_acc = -angacc_y.
        pitch_acc = -recorded[:, columns["chassis_angacc_rad_s2"] + 1]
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
        stop=stop,
    )
