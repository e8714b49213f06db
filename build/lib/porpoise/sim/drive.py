"""Drive-mode rides: the vehicle travels; its tyres push from contact points on the road.

The contact geometry of each axle comes from the road for the nominal path (front wheel centre
at s(t) = start_distance_m + V t, rear (a + b) behind; world x = distance along the road) by
:class:`roads.envelope.WheelContact`: the road directly below the wheel centre (point
follower) or, with ``DriveOptions.wheel_radius``, the rigid disc's contact point. It enters
per step, precomputed like the rig's road input (no Python loop per step):

- ``horizontal_forces`` off: ctrl = k x + c dx/dt of the effective road x (road, or envelope
  minus R), exactly :func:`models.mjcf.tyre_control`;
- on: the contact point P as the mocap body's position, the unit normal n (contact -> wheel
  centre) as its frame's z axis, and ctrl = c n . v_P = c V (n_x + n_z dc/ds), the contact
  point's normal velocity that MuJoCo's length rate n . v_W misses (mocap bodies have zero
  velocity; the term n' . (W - P) vanishes on the nominal path, where W - P = R n).

The drive servo's control is V, the rate of its target on the nominal path. Controls and
mocap poses are sampled at t_i + dt/2 for RK4, as in :mod:`sim.ride`; time base, chunking,
decimation, lift-off statistics and divergence checks as there. The vehicle starts at rest
vertically, the carriage at V.
"""

from __future__ import annotations

import math
import os

import mujoco
import numpy as np
from mujoco import rollout

from porpoise.models.mjcf import Integrator
from porpoise.models.mjcf_drive import SERVO_TIME_CONSTANT_S, build_drive_model
from porpoise.roads.envelope import WheelContact

from .ride import (
    CHUNK_STEPS,
    RideConfig,
    RideResult,
    _check_batch,
    _check_chunk,
    _LiftOffCounter,
)

__all__ = ["DriveGeometry", "run_drive_rides"]

_SENSORS = (
    "bounce_m",
    "pitch_rad",
    "pitch_rate_rad_s",
    "chassis_angacc_rad_s2",
    "front_tyre_force_n",
    "rear_tyre_force_n",
    "drive_force_n",
    "position_m",
    "speed_m_s",
)


class DriveGeometry:
    """Contact geometry of both axles of one ride along its nominal path.

    Parameters
    ----------
    config : RideConfig
        A drive-mode ride; the disc search covers the whole path (plus one step).
    """

    def __init__(self, config: RideConfig):
        v, opts = config.vehicle, config.drive
        self.config = config
        s0, v_ms = config.start_distance_m, config.speed_m_s
        lo = s0 - v.wheelbase_m - v_ms * config.timestep_s
        hi = s0 + v_ms * (config.duration_s + config.timestep_s)
        radii = [a.wheel_radius_m if opts.wheel_radius else 0.0 for a in (v.front, v.rear)]
        shared = {r: WheelContact(config.road, r, lo, hi, opts.spacing_m) for r in set(radii)}
        self.contacts = [shared[r] for r in radii]
        front, rear = self.paths(np.zeros(1))
        h1, h2 = float(front.surface_m[0]), float(rear.surface_m[0])
        self.initial_pitch_rad = (h1 - h2) / v.wheelbase_m
        self.initial_bounce_m = (v.b * h1 + v.a * h2) / v.wheelbase_m
        # Length of the servo's transmission at t = 0: x, or x + h phi at the ground point.
        self.initial_drive_length_m = config.start_distance_m - v.a
        if opts.drive_at_ground:
            self.initial_drive_length_m += v.cg_height_m * self.initial_pitch_rad

    def paths(self, time_s):
        """:class:`roads.envelope.WheelPath` of the front and rear axle at times ``time_s``."""
        c, v = self.config, self.config.vehicle
        s = c.start_distance_m + c.speed_m_s * np.asarray(time_s, dtype=float)
        return self.contacts[0].at(s), self.contacts[1].at(s - v.wheelbase_m)

    def controls(self, model, time_s) -> np.ndarray:
        """Per-step control rows [ctrl (nu), mocap_pos (2 x 3), mocap_quat (2 x 4)] or [ctrl]."""
        c, v = self.config, self.config.vehicle
        t = np.asarray(time_s, dtype=float)
        horizontal = c.drive.horizontal_forces
        out = np.zeros((t.size, model.nu + (14 if horizontal else 0)))
        out[:, model.actuator("drive").id] = c.speed_m_s  # rate of the servo's target
        for side, axle, path in zip(
            ("front", "rear"), (v.front, v.rear), self.paths(t), strict=True
        ):
            k, damp = axle.tyre_stiffness_n_m, axle.tyre_damping_n_s_m
            col = model.actuator(f"{side}_tyre").id
            if not horizontal:
                out[:, col] = k * path.surface_m + damp * c.speed_m_s * path.slope
                continue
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

    def initial_state(self, model) -> np.ndarray:
        """At rest vertically on the effective road at t = 0, the carriage at V."""
        c, v = self.config, self.config.vehicle
        d = mujoco.MjData(model)
        d.qpos[model.joint("drive").qposadr[0]] = c.start_distance_m - v.a
        d.qvel[model.joint("drive").dofadr[0]] = c.speed_m_s
        d.qpos[model.joint("pitch").qposadr[0]] = self.initial_pitch_rad
        d.qpos[model.joint("bounce").qposadr[0]] = self.initial_bounce_m
        # Servo target x0 + (kd / kp) V (models.mjcf_drive): kd / kp = 4 tau.
        act = model.actuator_actadr[model.actuator("drive").id]
        d.act[act] = self.initial_drive_length_m + 4.0 * SERVO_TIME_CONSTANT_S * c.speed_m_s
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.empty(mujoco.mj_stateSize(model, spec))
        mujoco.mj_getState(model, d, state, spec)
        return state


def run_drive_rides(configs, nthread: int | None = None) -> list[RideResult]:
    """Simulate drive-mode rides in one batched rollout (same contract as
    :func:`sim.ride.run_rides`, which dispatches here for ``Mode.DRIVE``); the rides must
    share their :class:`~models.mjcf_drive.DriveOptions`."""
    configs = list(configs)
    if not configs:
        return []
    _check_batch(configs)
    c0 = configs[0]
    for c in configs[1:]:
        if c.drive != c0.drive:
            raise ValueError(
                f"run_rides: drive rides in one batch must share drive = {c0.drive!r}; "
                f"got {c.drive!r}"
            )
    nb = len(configs)
    nthread = min(nb, os.cpu_count() or 1) if nthread is None else max(1, min(nthread, nb))
    dt, dec, n_steps = c0.timestep_s, c0.decimation, c0.n_steps
    models = [build_drive_model(c.vehicle, c.drive, dt, c.integrator) for c in configs]
    geoms = [DriveGeometry(c) for c in configs]
    state0 = np.array([g.initial_state(m) for g, m in zip(geoms, models, strict=True)])
    m0 = models[0]
    spec = mujoco.mjtState.mjSTATE_CTRL
    if c0.drive.horizontal_forces:
        spec |= mujoco.mjtState.mjSTATE_MOCAP_POS | mujoco.mjtState.mjSTATE_MOCAP_QUAT
    datas = [mujoco.MjData(m0) for _ in range(nthread)]
    sens = {name: m0.sensor_adr[m0.sensor(name).id] for name in _SENSORS}
    qadr = [m0.joint(j).qposadr[0] for j in ("bounce", "pitch")]
    ctrl_shift = 0.5 * dt if c0.integrator is Integrator.RK4 else 0.0
    n_out = c0.n_output
    keys = ("bounce_m", "pitch_rad", "pitch_rate_rad_s", "pitch_acc_rad_s2")
    keys += ("position_m", "speed_m_s", "drive_force_n")
    out = {k: np.empty((nb, n_out)) for k in keys}
    out["tyre_force_n"] = np.empty((nb, n_out, 2))
    start_step = math.ceil(c0.stats_start_s / dt - 1e-9)
    counters = [_LiftOffCounter(start_step, dt) for _ in configs]
    chunk = max(dec, (CHUNK_STEPS // dec) * dec)
    nstate = state0.shape[1]
    k_out = 0
    for i0 in range(0, n_steps, chunk):
        n = min(chunk, n_steps - i0)
        t_ctrl = (i0 + np.arange(n)) * dt + ctrl_shift
        ctrl = np.array([g.controls(m, t_ctrl) for g, m in zip(geoms, models, strict=True)])
        if i0 == 0 or n != chunk:
            state = np.empty((nb, n, nstate))
            sensordata = np.empty((nb, n, m0.nsensordata))
        rollout.rollout(
            models, datas, state0, ctrl, control_spec=spec, state=state, sensordata=sensordata
        )
        _check_chunk(configs, datas, state, sensordata, i0, n, dt, qadr)
        for b in range(nb):
            sd = sensordata[b]
            counters[b].add(i0, sd[:, [sens["front_tyre_force_n"], sens["rear_tyre_force_n"]]])
        pick = np.arange((-i0) % dec, n, dec)
        kk = slice(k_out, k_out + pick.size)
        sd = sensordata[:, pick]
        for k in ("bounce_m", "pitch_rad", "pitch_rate_rad_s", "position_m", "speed_m_s"):
            out[k][:, kk] = sd[:, :, sens[k]]
        out["drive_force_n"][:, kk] = sd[:, :, sens["drive_force_n"]]
        # Global angular acceleration; the pitch axis is -y, so pitch_acc = -angacc_y.
        out["pitch_acc_rad_s2"][:, kk] = -sd[:, :, sens["chassis_angacc_rad_s2"] + 1]
        for j, side in enumerate(("front", "rear")):
            out["tyre_force_n"][:, kk, j] = sd[:, :, sens[f"{side}_tyre_force_n"]]
        k_out += pick.size
        state0 = np.ascontiguousarray(state[:, -1, :])
    t_out = np.arange(n_out) * (dec * dt)
    return [
        _result(c, g, b, out, t_out, counters[b], start_step * dt)
        for b, (c, g) in enumerate(zip(configs, geoms, strict=True))
    ]


def _result(c, geom, b, out, t_out, counter, start_s) -> RideResult:
    v = c.vehicle
    paths = geom.paths(t_out)
    road_m, _ = c.wheel_inputs(t_out)
    bounce, pitch = out["bounce_m"][b], out["pitch_rad"][b]
    cg_z = v.cg_height_m + bounce
    # Line of action: the centre of gravity, or the point cg_height_m below it (ground).
    point_z = cg_z - v.cg_height_m * np.cos(pitch) if c.drive.drive_at_ground else cg_z
    force = out["tyre_force_n"][b].copy()
    nx = np.column_stack([p.normal[0] for p in paths])
    extra = {
        "position_m": out["position_m"][b].copy(),
        "speed_m_s": out["speed_m_s"][b].copy(),
        "drive_force_n": out["drive_force_n"][b].copy(),
        "drive_height_m": point_z - road_m.mean(axis=1),
        "surface_m": np.column_stack([p.surface_m for p in paths]),
        "contact_x_m": np.column_stack([p.contact_m[0] for p in paths]),
        "tyre_fx_n": force * nx if c.drive.horizontal_forces else np.zeros_like(force),
    }
    return RideResult(
        config=c,
        t_s=t_out.copy(),
        bounce_m=bounce.copy(),
        pitch_rad=pitch.copy(),
        pitch_rate_rad_s=out["pitch_rate_rad_s"][b].copy(),
        pitch_acc_rad_s2=out["pitch_acc_rad_s2"][b].copy(),
        road_m=np.asarray(road_m, dtype=float),
        tyre_force_n=force,
        in_contact=force > 0.0,
        liftoff=counter.result(start_s),
        extra=extra,
    )
