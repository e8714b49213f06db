"""How the road reaches the MuJoCo vehicle in a ride: per-step controls, precomputed per chunk.

One class per :class:`~porpoise.models.Mode`, each with the same four members that the ride
loop (:func:`porpoise.sim.run_rides`) uses: ``model``, ``control_spec``, ``initial_state()``
and ``controls(time_s)``; ``extra(...)`` adds the mode's own recorded series.

Rig (:class:`RigInput`). Each axle's tyre is driven from below by the road height and rate
at that axle, x1(t) = h(V t) and x2(t) = h(V t - (a + b)), through the actuator controls
ctrl = k x + c dx/dt (:func:`porpoise.models.tyre_control`, k and c read from the compiled
model). The vehicle starts at rest with the contact points at the road height at t = 0.

Drive (:class:`DriveInput`). The contact geometry of each axle comes from the road for the
nominal path (front wheel centre at s(t) = start_distance_m + V t, rear (a + b) behind; world
x = distance along the road) by :class:`porpoise.roads.WheelContact`: the road directly below
the wheel centre (point follower) or, with ``DriveOptions.wheel_radius``, the rigid disc's
contact point. With ``horizontal_forces`` off, ctrl = k x + c dx/dt of the effective road x
(road, or envelope minus R), as the rig; on, the contact point P is the mocap body's position,
the unit normal n (contact -> wheel centre) its frame's z axis, and ctrl = c V (n_x + n_z dc/ds),
the contact point's normal velocity that MuJoCo's length rate n . v_W misses (mocap bodies
have zero velocity; the term n' . (W - P) vanishes on the nominal path, where W - P = R n).
The drive servo's control is V, the rate of its target. The vehicle starts at rest
vertically, travelling at V.

Time base (both): row i of rollout's ``sensordata`` is computed in the ``mj_forward`` of step
i, at t_i = i dt, from the state *before* that step's integration, with the control of step
i. Controls are therefore the road at t_i (Euler, implicitfast). RK4 holds the control over
the step, which behaves as the road at the step's midpoint, so for RK4 controls (and mocap
poses) are sampled at t_i + dt/2 (a zero-order hold at t_i would lag by dt/2: 0.5 degrees at
6 Hz and 1 ms); :func:`control_time_s`.
"""

from __future__ import annotations

import functools
import threading

import mujoco
import numpy as np

from porpoise.models import (
    SERVO_TIME_CONSTANT_S,
    SPEED_CONTROL_HZ,
    DrivenAxles,
    Integrator,
    Mode,
    build_model,
    static_axle_loads,
    tyre_control,
    tyre_gains,
)
from porpoise.roads import WheelContact

__all__ = ["DriveInput", "FialaInput", "RigInput", "control_time_s", "road_input"]

_FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


@functools.lru_cache(maxsize=256)
def _model(vehicle, timestep_s, integrator, mode, drive) -> mujoco.MjModel:
    """The one-vehicle model, compiled once per vehicle, step, integrator, mode and options
    (read only: rides never change their model), without the geoms that only show it and
    the joint sensors, whose numbers the rides read from the state (sim.ride)."""
    return build_model(
        vehicle,
        timestep_s,
        integrator,
        mode=mode,
        drive=drive,
        visual=False,
        joint_sensors=False,
    )


_DATAS = threading.local()


def _zeroed(out: np.ndarray | None, shape: tuple) -> np.ndarray:
    """``out`` set to zero (the caller's array, of exactly ``shape``), or new zeros."""
    if out is None:
        return np.zeros(shape)
    if out.shape != shape:
        raise ValueError(f"out has shape {out.shape}; allowed: {shape}")
    out[...] = 0.0
    return out


def _fresh_data(model: mujoco.MjModel) -> mujoco.MjData:
    """A data of ``model`` in its reset state: one per model and thread, reused (initial
    states only set and read it)."""
    cache = getattr(_DATAS, "by_model", None)
    if cache is None:
        cache = _DATAS.by_model = {}
    entry = cache.get(id(model))
    if entry is None or entry[0] is not model:
        if len(cache) > 64:
            cache.clear()
        entry = cache[id(model)] = (model, mujoco.MjData(model))
    mujoco.mj_resetData(model, entry[1])
    return entry[1]


def control_time_s(config, first_step: int, n_steps: int) -> np.ndarray:
    """Times [s] at which the controls of steps first_step ... + n_steps - 1 sample the road."""
    shift = 0.5 * config.timestep_s if config.integrator is Integrator.RK4 else 0.0
    return (first_step + np.arange(n_steps)) * config.timestep_s + shift


def _state(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    state = np.empty(mujoco.mj_stateSize(model, _FULL))
    mujoco.mj_getState(model, data, state, _FULL)
    return state


def _at_rest_on(model, data, surface_m: tuple[float, float], vehicle) -> None:
    """Bounce and pitch that put both contact points at the given heights (front, rear)."""
    h1, h2 = surface_m
    data.qpos[model.joint("pitch").qposadr[0]] = (h1 - h2) / vehicle.wheelbase_m
    data.qpos[model.joint("bounce").qposadr[0]] = (
        vehicle.b * h1 + vehicle.a * h2
    ) / vehicle.wheelbase_m


class RigInput:
    """The rig: each tyre driven from below by the road at its axle (module docstring).

    ``model`` is shared by every input of the same vehicle, step, integrator, mode and
    options (compiled once): read only."""

    control_spec = mujoco.mjtState.mjSTATE_CTRL

    def __init__(self, config):
        self.config = config
        self.model = ride_model(config)
        self._act = [self.model.actuator(f"{s}_tyre").id for s in ("front", "rear")]

    def initial_state(self) -> np.ndarray:
        """At rest with the contact points at the road height (static tyre deflection): no
        spring step at t = 0 when the road does not start at height 0 (the dampers see the
        road rate, a finite force). Also fails early if the road is too short."""
        c = self.config
        h, _ = c.wheel_inputs(np.array([0.0, c.n_steps * c.timestep_s]))
        d = _fresh_data(self.model)
        _at_rest_on(self.model, d, (h[0, 0], h[0, 1]), c.vehicle)
        return _state(self.model, d)

    def controls(self, time_s, out: np.ndarray | None = None) -> np.ndarray:
        """Control rows (n, nu): the tyres' ctrl = k x + c dx/dt at ``time_s`` (written into
        ``out`` if given, and returned)."""
        t = np.asarray(time_s, dtype=float)
        out = _zeroed(out, (t.size, self.model.nu))
        h, r = self.config.wheel_inputs(t)
        out[:, self._act] = tyre_control(self.model, h, r)
        return out

    def extra(self, read, t_out: np.ndarray) -> dict:
        """The rig records nothing beyond the common series."""
        return {}


class DriveInput:
    """The vehicle travels; its tyres push from contact points on the road (module docstring).

    The disc search covers the whole nominal path (plus one step).
    """

    def __init__(self, config):
        v, opts = config.vehicle, config.drive
        self.config = config
        self.model = ride_model(config)
        # The Fiala mode always rides the rigid disc with the exact geometry.
        self.disc = opts.wheel_radius or config.mode is Mode.FIALA
        self.exact = opts.horizontal_forces or config.mode is Mode.FIALA
        self.control_spec = mujoco.mjtState.mjSTATE_CTRL
        if self.exact:
            self.control_spec |= mujoco.mjtState.mjSTATE_MOCAP_POS
            self.control_spec |= mujoco.mjtState.mjSTATE_MOCAP_QUAT
        s0, v_ms = config.start_distance_m, config.speed_m_s
        lo = s0 - v.wheelbase_m - v_ms * config.timestep_s
        hi = s0 + v_ms * (config.duration_s + config.timestep_s)
        radii = [a.wheel_radius_m if self.disc else 0.0 for a in (v.front, v.rear)]
        shared = {r: WheelContact(config.road, r, lo, hi, opts.spacing_m) for r in set(radii)}
        self.contacts = [shared[r] for r in radii]

    def paths(self, time_s):
        """:class:`porpoise.roads.WheelPath` of the front and rear axle at times ``time_s``."""
        c, v = self.config, self.config.vehicle
        s = c.start_distance_m + c.speed_m_s * np.asarray(time_s, dtype=float)
        return self.contacts[0].at(s), self.contacts[1].at(s - v.wheelbase_m)

    def _width(self) -> int:
        """Columns of a control row: ctrl, then mocap pos and quat (2 x 3, 2 x 4)."""
        return self.model.nu + (14 if self.exact else 0)

    def controls(self, time_s, out: np.ndarray | None = None) -> np.ndarray:
        """Per-step rows [ctrl (nu), mocap_pos (2 x 3), mocap_quat (2 x 4)], or [ctrl]
        (written into ``out`` if given, and returned)."""
        c, model = self.config, self.model
        t = np.asarray(time_s, dtype=float)
        out = _zeroed(out, (t.size, self._width()))
        out[:, model.actuator("drive").id] = c.speed_m_s  # rate of the servo's target
        paths = self.paths(t)
        if not self.exact:
            tyres = [model.actuator(f"{s}_tyre").id for s in ("front", "rear")]
            surface = np.column_stack([p.surface_m for p in paths])
            rate = c.speed_m_s * np.column_stack([p.slope for p in paths])
            out[:, tyres] = tyre_control(model, surface, rate)
            return out
        for j, (side, path) in enumerate(zip(("front", "rear"), paths, strict=True)):
            nx, nz = path.normal
            mid = model.body(f"{side}_contact").mocapid[0]
            px, pz = path.contact_m
            pos = model.nu + 3 * mid
            out[:, pos] = px
            out[:, pos + 2] = pz
            # Rotation about y by beta takes the frame's z axis to (sin beta, 0, cos beta) = n
            # and its x axis to the road tangent (cos beta, 0, -sin beta).
            half = 0.5 * np.arctan2(nx, nz)
            quat = model.nu + 6 + 4 * mid
            out[:, quat] = np.cos(half)
            out[:, quat + 2] = np.sin(half)
            self._contact_rate(out, j, side, c.speed_m_s * (nx + nz * path.slope))
        return out

    def _contact_rate(self, out: np.ndarray, j: int, side: str, normal_rate_m_s) -> None:
        """Feed the contact point's normal velocity n . v_P: as c n . v_P on the tyre's ctrl."""
        _, damping = tyre_gains(self.model)
        out[:, self.model.actuator(f"{side}_tyre").id] = damping[j] * normal_rate_m_s

    def _start(self, d) -> None:
        """At rest vertically on the effective road at t = 0, travelling at V."""
        c, v, model = self.config, self.config.vehicle, self.model
        front, rear = self.paths(np.zeros(1))
        d.qpos[model.joint("drive").qposadr[0]] = c.start_distance_m - v.a
        d.qvel[model.joint("drive").dofadr[0]] = c.speed_m_s
        _at_rest_on(model, d, (float(front.surface_m[0]), float(rear.surface_m[0])), v)

    def initial_state(self) -> np.ndarray:
        """At rest vertically on the effective road at t = 0, travelling at V."""
        c, v, model = self.config, self.config.vehicle, self.model
        d = _fresh_data(model)
        self._start(d)
        # Length of the servo's transmission at t = 0: x, or x + h phi at the ground point.
        length = c.start_distance_m - v.a
        if c.drive.drive_at_ground:
            length += v.cg_height_m * d.qpos[model.joint("pitch").qposadr[0]]
        # Servo target x0 + (kd / kp) V (porpoise.models.mjcf): kd / kp = 4 tau.
        act = model.actuator_actadr[model.actuator("drive").id]
        d.act[act] = length + 4.0 * SERVO_TIME_CONSTANT_S * c.speed_m_s
        return _state(model, d)

    def _travel(self, read, t_out: np.ndarray) -> dict:
        """What every travelling mode records: travel, drive force, contact geometry."""
        paths = self.paths(t_out)
        return {
            "position_m": read("position_m"),
            "speed_m_s": read("speed_m_s"),
            "drive_force_n": read("drive_force_n"),
            "surface_m": np.column_stack([p.surface_m for p in paths]),
            "contact_x_m": np.column_stack([p.contact_m[0] for p in paths]),
        }

    def extra(self, read, t_out: np.ndarray) -> dict:
        """The drive mode's own series (units in porpoise.sim.DATASET_UNITS); ``read(name)``
        gives a recorded quantity (:func:`porpoise.models.sensor_column`) at the outputs."""
        c, v = self.config, self.config.vehicle
        road_m, _ = c.wheel_inputs(t_out)
        bounce, pitch = read("bounce_m"), read("pitch_rad")
        cg_z = v.cg_height_m + bounce
        # Line of action: the centre of gravity, or the point cg_height_m below it (ground).
        point_z = cg_z - v.cg_height_m * np.cos(pitch) if c.drive.drive_at_ground else cg_z
        force = np.column_stack([read("front_tyre_force_n"), read("rear_tyre_force_n")])
        nx = np.column_stack([p.normal[0] for p in self.paths(t_out)])
        return self._travel(read, t_out) | {
            "drive_height_m": point_z - road_m.mean(axis=1),
            "tyre_fx_n": force * nx if self.exact else np.zeros_like(force),
        }


class FialaInput(DriveInput):
    """The full multibody model: rolling wheels on Fiala tyres at the disc contact on the exact
    road (:mod:`porpoise.models.tyre`). The road reaches the plugin as the contact frames
    (mocap) and the contact points' normal velocities (userdata); the drive actuator's ctrl
    is V, the rate of the speed controller's target."""

    def __init__(self, config):
        super().__init__(config)
        self.control_spec |= mujoco.mjtState.mjSTATE_USERDATA

    def _width(self) -> int:
        return super()._width() + self.model.nuserdata

    def _contact_rate(self, out: np.ndarray, j: int, side: str, normal_rate_m_s) -> None:
        out[:, self.model.nu + 14 + j] = normal_rate_m_s  # userdata[j]

    def initial_state(self) -> np.ndarray:
        """At rest vertically on the road at t = 0, rolling at V; the controller's target
        preloaded with the steady resistance (rolling resistance and drawbar pull), so the
        ride starts in equilibrium on a flat road."""
        c, v, model = self.config, self.config.vehicle, self.model
        d = _fresh_data(model)
        self._start(d)
        for side, axle in (("front", v.front), ("rear", v.rear)):
            d.qvel[model.joint(f"{side}_spin").dofadr[0]] = c.speed_m_s / axle.wheel_radius_m
        loads = static_axle_loads(v)
        resistance = c.drive.drawbar_pull_n + (
            v.front.rolling_resistance * loads.front_n + v.rear.rolling_resistance * loads.rear_n
        )
        x0 = c.start_distance_m - v.a
        act = model.actuator_actadr[model.actuator("drive").id]
        if c.drive.driven_axles is DrivenAxles.CG:
            kp = model.actuator("drive").gainprm[0]
            d.act[act] = x0 + 4.0 * SERVO_TIME_CONSTANT_S * c.speed_m_s + resistance / kp
        elif c.drive.driven_axles is DrivenAxles.NONE:
            d.act[act] = x0
        else:
            w = 2.0 * np.pi * SPEED_CONTROL_HZ
            d.act[act] = x0 + resistance / (v.m * w * w)  # F = ki (x_target - x)
        return _state(model, d)

    def extra(self, read, t_out: np.ndarray) -> dict:
        """The Fiala mode's own series (units in porpoise.sim.DATASET_UNITS)."""
        pair = lambda name: np.column_stack([read(f"front_{name}"), read(f"rear_{name}")])  # noqa: E731
        out = self._travel(read, t_out)
        if self.config.drive.driven_axles not in (DrivenAxles.CG, DrivenAxles.NONE):
            out["drive_force_n"] = read("wheel_drive_force_n")
        # The wheels' angular velocity about their axle: the hinge's relative to the body plus
        # the body's (pitch is about -y, spin about +y).
        spin = pair("spin_rad_s") - read("pitch_rate_rad_s")[:, None]
        return out | {
            "tyre_fx_n": pair("tyre_fx_n"),
            "tyre_slip": pair("slip"),
            "wheel_torque_n_m": pair("wheel_torque_n_m"),
            "wheel_spin_rad_s": spin,
            "rolling_moment_n_m": pair("rolling_moment_n_m"),
        }


def ride_model(config) -> mujoco.MjModel:
    """The compiled one-vehicle model of a ride (``road_input(config).model``, shared and
    read only), without building its road input."""
    return _model(config.vehicle, config.timestep_s, config.integrator, config.mode, config.drive)


def road_input(config) -> RigInput | DriveInput | FialaInput:
    """The road input of a ride's mode."""
    return {Mode.RIG: RigInput, Mode.DRIVE: DriveInput, Mode.FIALA: FialaInput}[config.mode](config)
