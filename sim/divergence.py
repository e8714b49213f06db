"""Divergence checks of a ride, after each chunk of native rollout steps."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from porpoise.models import DEFAULT_TIMESTEP_S, modes

__all__ = ["MAX_BOUNCE_M", "MAX_PITCH_RAD", "RideDivergedError", "check_chunk"]

# Beyond these the small-angle tendon kinematics (and any real vehicle) are meaningless.
MAX_PITCH_RAD = 0.5
MAX_BOUNCE_M = 2.0


class RideDivergedError(RuntimeError):
    """The simulation diverged or left the model's range; the message says what to change."""


def _diverged(config, t_s: float, reason: str) -> RideDivergedError:
    f_max = float(np.max(modes(config.vehicle).freq_hz))
    stable = 2.0 / (2.0 * math.pi * f_max)
    return RideDivergedError(
        f"ride diverged at t = {t_s:.6g} s ({reason}) with timestep_s = {config.timestep_s!r} "
        f"and integrator {config.integrator.name}: the time step is too large for this vehicle "
        f"(fastest natural mode {f_max:.4g} Hz; explicit integration is unstable above about "
        f"{stable:.3g} s and inaccurate well before); use timestep_s <= {DEFAULT_TIMESTEP_S!r} "
        "(the validated default), or check the road for unphysically large inputs"
    )


def check_chunk(configs, datas, state, sensordata, i0: int, n: int, dt: float, qadr) -> None:
    """Raise RideDivergedError if a chunk of rollout steps [i0, i0 + n) went wrong.

    Checks MuJoCo warnings, non-finite state or sensors, the time not advancing (MuJoCo
    resets a diverged simulation) and bounce/pitch leaving the small-angle model's range.
    ``qadr`` are the qpos addresses of bounce and pitch.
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
        out = (np.abs(q[:, 1]) > MAX_PITCH_RAD) | (np.abs(q[:, 0]) > MAX_BOUNCE_M)
        if np.any(out):
            raise _diverged(
                c,
                (i0 + int(np.argmax(out)) + 1) * dt,
                f"|pitch| > {MAX_PITCH_RAD} rad or |bounce| > {MAX_BOUNCE_M} m",
            )
