"""Drive-mode rides: the vehicle travels over the road as height fields (models.mjcf_drive).

The road is sampled at ``DriveOptions.spacing_m`` along the paths of the front and rear shoe
(plus :data:`_PATH_MARGIN_M`, clipped to the road's domain) into two height fields; with
``DriveOptions.wheel_radius`` each is the rigid-disc envelope (:func:`roads.envelope.
disc_envelope`) for that wheel's radius less the shoe's own sphere radius (the sphere adds
the rest: a Minkowski sum of discs). The vehicle starts at rest vertically on the surfaces,
moving at V, and the speed servo's target (its only control) is V throughout; all other
controls are zero, so the rollout needs no per-step inputs. Time base, chunking, decimation,
lift-off statistics and divergence checks as :mod:`sim.ride`.
"""

from __future__ import annotations

import math
import os

import mujoco
import numpy as np
from mujoco import rollout

from models.mjcf_drive import SHOE_RADIUS_M, HeightProfile, build_drive_model
from roads.envelope import disc_envelope

from .ride import (
    _MAX_BOUNCE_M,
    _MAX_PITCH_RAD,
    CHUNK_STEPS,
    RideConfig,
    RideResult,
    _check_batch,
    _diverged,
    _LiftOffCounter,
)

__all__ = ["drive_profiles", "run_drive_rides"]

# Road sampled this far beyond each shoe's planned path [m] (servo speed error, envelope).
_PATH_MARGIN_M = 1.0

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
    "front_contact_pos_m",
    "rear_contact_pos_m",
    "front_contact_force_n",
    "rear_contact_force_n",
)


def _domain(road) -> tuple[float, float]:
    """Distances [m] on which the road is defined (sampled roads: their samples)."""
    if hasattr(road, "samples"):
        s, _ = road.samples()
        return float(s[0]), float(s[-1])
    return -math.inf, math.inf


def drive_profiles(config: RideConfig) -> tuple[HeightProfile, HeightProfile]:
    """Surfaces under the front and rear shoe (world x = distance along the road [m])."""
    v, opts = config.vehicle, config.drive
    lo_dom, hi_dom = _domain(config.road)
    s0, travel = config.start_distance_m, config.speed_m_s * config.duration_s
    out = []
    for axle, offset in ((v.front, 0.0), (v.rear, v.wheelbase_m)):
        lo = max(s0 - offset - _PATH_MARGIN_M, lo_dom)
        hi = min(s0 - offset + travel + _PATH_MARGIN_M, hi_dom)
        n = int(math.floor((hi - lo) / opts.spacing_m)) + 1
        x = lo + opts.spacing_m * np.arange(n)
        h = config.road.height_m(x)
        if opts.wheel_radius:
            h = disc_envelope(h, opts.spacing_m, max(axle.wheel_radius_m - SHOE_RADIUS_M, 0.0))
        out.append(HeightProfile(float(lo), opts.spacing_m, h))
    return out[0], out[1]


def _initial_state(model, config, front, rear) -> np.ndarray:
    v = config.vehicle
    d = mujoco.MjData(model)
    x_cg = config.start_distance_m - v.a
    h1 = float(front.at(x_cg + v.a))
    h2 = float(rear.at(x_cg - v.b))
    d.qpos[model.joint("drive").qposadr[0]] = x_cg
    d.qvel[model.joint("drive").dofadr[0]] = config.speed_m_s
    d.qpos[model.joint("pitch").qposadr[0]] = (h1 - h2) / v.wheelbase_m
    d.qpos[model.joint("bounce").qposadr[0]] = (v.b * h1 + v.a * h2) / v.wheelbase_m
    d.qpos[model.joint("front_shoe_z").qposadr[0]] = h1
    d.qpos[model.joint("rear_shoe_z").qposadr[0]] = h2
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, d, state, spec)
    return state


def run_drive_rides(configs, nthread: int | None = None) -> list[RideResult]:
    """Simulate drive-mode rides in one batched rollout (same contract as
    :func:`sim.ride.run_rides`, which dispatches here for ``Mode.DRIVE``)."""
    configs = list(configs)
    if not configs:
        return []
    _check_batch(configs)
    c0 = configs[0]
    nb = len(configs)
    nthread = min(nb, os.cpu_count() or 1) if nthread is None else max(1, min(nthread, nb))
    dt, dec, n_steps = c0.timestep_s, c0.decimation, c0.n_steps
    models, state0 = [], []
    for c in configs:
        front, rear = drive_profiles(c)
        m = build_drive_model(
            c.vehicle, c.drive, front, rear, c.speed_m_s, c.timestep_s, c.integrator
        )
        models.append(m)
        state0.append(_initial_state(m, c, front, rear))
    state0 = np.array(state0)
    m0 = models[0]
    datas = [mujoco.MjData(m0) for _ in range(nthread)]
    sens = {name: m0.sensor_adr[m0.sensor(name).id] for name in _SENSORS}
    qadr = [m0.joint(j).qposadr[0] for j in ("bounce", "pitch")]
    i_drive = m0.actuator("drive").id
    n_out = c0.n_output
    keys = ("bounce_m", "pitch_rad", "pitch_rate_rad_s", "pitch_acc_rad_s2")
    keys += ("position_m", "speed_m_s", "drive_force_n")
    out = {k: np.empty((nb, n_out)) for k in keys}
    for k in ("tyre_force_n", "contact_x_m", "surface_m", "contact_force_n"):
        out[k] = np.empty((nb, n_out, 2))
    start_step = math.ceil(c0.stats_start_s / dt - 1e-9)
    counters = [_LiftOffCounter(start_step, dt) for _ in configs]
    chunk = max(dec, (CHUNK_STEPS // dec) * dec)
    nstate = state0.shape[1]
    k_out = 0
    for i0 in range(0, n_steps, chunk):
        n = min(chunk, n_steps - i0)
        if i0 == 0 or n != chunk:
            ctrl = np.zeros((nb, n, m0.nu))
            for b, c in enumerate(configs):
                ctrl[b, :, i_drive] = c.speed_m_s
            state = np.empty((nb, n, nstate))
            sensordata = np.empty((nb, n, m0.nsensordata))
        rollout.rollout(models, datas, state0, ctrl, state=state, sensordata=sensordata)
        for d in datas:
            bad = [mujoco.mjtWarning(w).name for w in range(len(d.warning)) if d.warning[w].number]
            if bad:
                raise _diverged(c0, (i0 + n) * dt, f"MuJoCo warnings {', '.join(bad)}")
        for b, c in enumerate(configs):
            st, sd = state[b], sensordata[b]
            if not (np.all(np.isfinite(st)) and np.all(np.isfinite(sd))):
                raise _diverged(c, (i0 + n) * dt, "non-finite state")
            if abs(st[-1, 0] - (i0 + n) * dt) > 1e-6 * max(1.0, (i0 + n) * dt):
                raise _diverged(c, float(st[-1, 0]), "simulation reset, time did not advance")
            q = st[:, 1 + np.array(qadr)]
            if np.max(np.abs(q[:, 1])) > _MAX_PITCH_RAD or np.max(np.abs(q[:, 0])) > _MAX_BOUNCE_M:
                raise _diverged(
                    c, (i0 + n) * dt, f"|pitch| > {_MAX_PITCH_RAD} rad or |bounce| > 2 m"
                )
            force = sd[:, [sens["front_tyre_force_n"], sens["rear_tyre_force_n"]]]
            counters[b].add(i0, force)
        pick = np.arange((-i0) % dec, n, dec)
        kk = slice(k_out, k_out + pick.size)
        sd = sensordata[:, pick]
        for k in ("bounce_m", "pitch_rad", "pitch_rate_rad_s", "position_m", "speed_m_s"):
            out[k][:, kk] = sd[:, :, sens[k]]
        out["drive_force_n"][:, kk] = sd[:, :, sens["drive_force_n"]]
        out["pitch_acc_rad_s2"][:, kk] = -sd[:, :, sens["chassis_angacc_rad_s2"] + 1]
        for j, side in enumerate(("front", "rear")):
            out["tyre_force_n"][:, kk, j] = sd[:, :, sens[f"{side}_tyre_force_n"]]
            out["contact_x_m"][:, kk, j] = sd[:, :, sens[f"{side}_contact_pos_m"]]
            out["surface_m"][:, kk, j] = sd[:, :, sens[f"{side}_contact_pos_m"] + 2]
            # netforce is reported in the global frame: index 2 is the vertical component.
            out["contact_force_n"][:, kk, j] = sd[:, :, sens[f"{side}_contact_force_n"] + 2]
        k_out += pick.size
        state0 = np.ascontiguousarray(state[:, -1, :])
    t_out = np.arange(n_out) * (dec * dt)
    results = []
    for b, c in enumerate(configs):
        v = c.vehicle
        road_m = c.road.height_m(np.clip(out["contact_x_m"][b], *_domain(c.road)))
        bounce, pitch = out["bounce_m"][b], out["pitch_rad"][b]
        cg_z = v.cg_height_m + bounce
        # Line of action: the centre of gravity, or the point cg_height_m below it (ground).
        point_z = cg_z - v.cg_height_m * np.cos(pitch) if c.drive.drive_at_ground else cg_z
        force = out["tyre_force_n"][b]
        extra = {
            "position_m": out["position_m"][b].copy(),
            "speed_m_s": out["speed_m_s"][b].copy(),
            "drive_force_n": out["drive_force_n"][b].copy(),
            "drive_height_m": point_z - out["surface_m"][b].mean(axis=1),
            "surface_m": out["surface_m"][b].copy(),
            "contact_force_n": out["contact_force_n"][b].copy(),
        }
        results.append(
            RideResult(
                config=c,
                t_s=t_out.copy(),
                bounce_m=bounce.copy(),
                pitch_rad=pitch.copy(),
                pitch_rate_rad_s=out["pitch_rate_rad_s"][b].copy(),
                pitch_acc_rad_s2=out["pitch_acc_rad_s2"][b].copy(),
                road_m=np.asarray(road_m, dtype=float),
                tyre_force_n=force.copy(),
                in_contact=force > 0.0,
                liftoff=counters[b].result(start_step * dt),
                extra=extra,
            )
        )
    return results
