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
vertically, the carriage at V.

Time base (both): row i of rollout's ``sensordata`` is computed in the ``mj_forward`` of step
i, at t_i = i dt, from the state *before* that step's integration, with the control of step
i. Controls are therefore the road at t_i (Euler, implicitfast). RK4 holds the control over
the step, which behaves as the road at the step's midpoint, so for RK4 controls (and mocap
poses) are sampled at t_i + dt/2 (a zero-order hold at t_i would lag by dt/2: 0.5 degrees at
6 Hz and 1 ms); :func:`control_time_s`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from porpoise.models import (
    SERVO_TIME_CONSTANT_S,
    Integrator,
    Mode,
    build_model,
    tyre_control,
    tyre_gains,
)
from porpoise.roads import WheelContact

__all__ = ["DriveInput", "RigInput", "control_time_s", "road_input"]

_FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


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
    """The rig: each tyre driven from below by the road at its axle (module docstring)."""

    control_spec = mujoco.mjtState.mjSTATE_CTRL

    def __init__(self, config):
        self.config = config
        self.model = build_model(config.vehicle, config.timestep_s, config.integrator)
        self._act = [self.model.actuator(f"{s}_tyre").id for s in ("front", "rear")]

    def initial_state(self) -> np.ndarray:
        """At rest with the contact points at the road height (static tyre deflection): no
        spring step at t = 0 when the road does not start at height 0 (the dampers see the
        road rate, a finite force). Also fails early if the road is too short."""
        c = self.config
        h, _ = c.wheel_inputs(np.array([0.0, c.n_steps * c.timestep_s]))
        d = mujoco.MjData(self.model)
        _at_rest_on(self.model, d, (h[0, 0], h[0, 1]), c.vehicle)
        return _state(self.model, d)

    def controls(self, time_s) -> np.ndarray:
        """Control rows (n, nu): the tyres' ctrl = k x + c dx/dt at ``time_s``."""
        t = np.asarray(time_s, dtype=float)
        out = np.zeros((t.size, self.model.nu))
        h, r = self.config.wheel_inputs(t)
        out[:, self._act] = tyre_control(self.model, h, r)
        return out

    def extra(self, series: dict, t_out: np.ndarray) -> dict:
        """The rig records nothing beyond the common series."""
        return {}


class DriveInput:
    """The vehicle travels; its tyres push from contact points on the road (module docstring).

    The disc search covers the whole nominal path (plus one step).
    """

    def __init__(self, config):
        v, opts = config.vehicle, config.drive
        self.config = config
        self.model = build_model(
            v, config.timestep_s, config.integrator, mode=Mode.DRIVE, drive=opts
        )
        self.control_spec = mujoco.mjtState.mjSTATE_CTRL
        if opts.horizontal_forces:
            self.control_spec |= mujoco.mjtState.mjSTATE_MOCAP_POS
            self.control_spec |= mujoco.mjtState.mjSTATE_MOCAP_QUAT
        s0, v_ms = config.start_distance_m, config.speed_m_s
        lo = s0 - v.wheelbase_m - v_ms * config.timestep_s
        hi = s0 + v_ms * (config.duration_s + config.timestep_s)
        radii = [a.wheel_radius_m if opts.wheel_radius else 0.0 for a in (v.front, v.rear)]
        shared = {r: WheelContact(config.road, r, lo, hi, opts.spacing_m) for r in set(radii)}
        self.contacts = [shared[r] for r in radii]

    def paths(self, time_s):
        """:class:`porpoise.roads.WheelPath` of the front and rear axle at times ``time_s``."""
        c, v = self.config, self.config.vehicle
        s = c.start_distance_m + c.speed_m_s * np.asarray(time_s, dtype=float)
        return self.contacts[0].at(s), self.contacts[1].at(s - v.wheelbase_m)

    def controls(self, time_s) -> np.ndarray:
        """Per-step rows [ctrl (nu), mocap_pos (2 x 3), mocap_quat (2 x 4)], or [ctrl]."""
        c, model = self.config, self.model
        t = np.asarray(time_s, dtype=float)
        horizontal = c.drive.horizontal_forces
        out = np.zeros((t.size, model.nu + (14 if horizontal else 0)))
        out[:, model.actuator("drive").id] = c.speed_m_s  # rate of the servo's target
        front, rear = self.paths(t)
        tyres = [model.actuator(f"{s}_tyre").id for s in ("front", "rear")]
        if not horizontal:
            surface = np.column_stack([front.surface_m, rear.surface_m])
            rate = c.speed_m_s * np.column_stack([front.slope, rear.slope])
            out[:, tyres] = tyre_control(model, surface, rate)
            return out
        _, damping = tyre_gains(model)
        sides = zip(("front", "rear"), tyres, damping, (front, rear), strict=True)
        for side, col, damp, path in sides:
            nx, nz = path.normal
            out[:, col] = damp * c.speed_m_s * (nx + nz * path.slope)
            mid = model.body(f"{side}_contact").mocapid[0]
            px, pz = path.contact_m
            pos = model.nu + 3 * mid
            out[:, pos] = px
            out[:, pos + 2] = pz
            # Rotation about y by beta takes the frame's z axis to (sin beta, 0, cos beta) = n.
            half = 0.5 * np.arctan2(nx, nz)
            quat = model.nu + 6 + 4 * mid
            out[:, quat] = np.cos(half)
            out[:, quat + 2] = np.sin(half)
        return out

    def initial_state(self) -> np.ndarray:
        """At rest vertically on the effective road at t = 0, the carriage at V."""
        c, v, model = self.config, self.config.vehicle, self.model
        front, rear = self.paths(np.zeros(1))
        d = mujoco.MjData(model)
        d.qpos[model.joint("drive").qposadr[0]] = c.start_distance_m - v.a
        d.qvel[model.joint("drive").dofadr[0]] = c.speed_m_s
        _at_rest_on(model, d, (float(front.surface_m[0]), float(rear.surface_m[0])), v)
        # Length of the servo's transmission at t = 0: x, or x + h phi at the ground point.
        length = c.start_distance_m - v.a
        if c.drive.drive_at_ground:
            length += v.cg_height_m * d.qpos[model.joint("pitch").qposadr[0]]
        # Servo target x0 + (kd / kp) V (porpoise.models.mjcf): kd / kp = 4 tau.
        act = model.actuator_actadr[model.actuator("drive").id]
        d.act[act] = length + 4.0 * SERVO_TIME_CONSTANT_S * c.speed_m_s
        return _state(model, d)

    def extra(self, series: dict, t_out: np.ndarray) -> dict:
        """The drive mode's own series (units in porpoise.sim.DATASET_UNITS)."""
        c, v = self.config, self.config.vehicle
        paths = self.paths(t_out)
        road_m, _ = c.wheel_inputs(t_out)
        bounce, pitch = series["bounce_m"], series["pitch_rad"]
        cg_z = v.cg_height_m + bounce
        # Line of action: the centre of gravity, or the point cg_height_m below it (ground).
        point_z = cg_z - v.cg_height_m * np.cos(pitch) if c.drive.drive_at_ground else cg_z
        force = series["tyre_force_n"]
        nx = np.column_stack([p.normal[0] for p in paths])
        return {
            "position_m": series["position_m"],
            "speed_m_s": series["speed_m_s"],
            "drive_force_n": series["drive_force_n"],
            "drive_height_m": point_z - road_m.mean(axis=1),
            "surface_m": np.column_stack([p.surface_m for p in paths]),
            "contact_x_m": np.column_stack([p.contact_m[0] for p in paths]),
            "tyre_fx_n": force * nx if c.drive.horizontal_forces else np.zeros_like(force),
        }


def road_input(config) -> RigInput | DriveInput:
    """The road input of a ride's mode."""
    return DriveInput(config) if config.mode is Mode.DRIVE else RigInput(config)
