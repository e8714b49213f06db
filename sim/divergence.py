"""Divergence checks of a ride, after each chunk of native rollout steps.

A ride has diverged when, at some step,

- MuJoCo raised a warning (``rollout`` then stops and repeats the last state: the time
  stops advancing),
- the state or a sensor is not finite, or the time did not advance by one step,
- the body left the small-angle model's range *relative to the road under its wheels*:
  |z - z_road| > :data:`MAX_BOUNCE_M` or |phi - phi_road| > :data:`MAX_PITCH_RAD`, with
  z_road = (b h1 + a h2)/(a + b) and phi_road = (h1 - h2)/(a + b) the bounce and pitch at
  which both contact points sit on the road (h1, h2 under the front and rear wheel). A road
  that climbs 2 m is not a divergence; a body 2 m above (or below) its road is.

The error names the check, the ride, the step and its time, and the cause
(:class:`DivergenceCause`), decided on the linearised vehicle (:mod:`porpoise.sim.stepping`):
if the integrator's one-step map grows the vehicle's fastest mode at this step, the model is
too stiff for the step (the message gives that mode and the largest stable step); if not, the
step is fine and the input threw the vehicle out of the model's range (a wild road, or a
vehicle that cannot stand: a static axle load of 0).
"""

from __future__ import annotations

import enum

import mujoco
import numpy as np

from porpoise.models import static_axle_loads

from .stepping import step_check

__all__ = [
    "MAX_BOUNCE_M",
    "MAX_PITCH_RAD",
    "DivergenceCause",
    "RideDivergedError",
    "check_chunk",
    "chunk_within_limits",
    "road_limits",
    "quiet_mujoco_log",
]

# Beyond these the small-angle tendon kinematics (and any real vehicle) are meaningless:
# 0.5 rad is 29 degrees of pitch against the road, 2 m a tyre 2 m off (or into) the road.
MAX_PITCH_RAD = 0.5
MAX_BOUNCE_M = 2.0
# Time track tolerance: the state's time is a sum of steps, exact to round-off (1e-9 s over
# 1e6 steps of 1 ms is 1e3 times the accumulated round-off).
_TIME_RTOL = 1e-9


class DivergenceCause(enum.Enum):
    """Why a ride diverged."""

    STEP = "The model is too stiff for this time step"
    INPUT = "The input threw the vehicle out of the model's range"


class RideDivergedError(RuntimeError):
    """The simulation diverged or left the model's range; the message says what to change.

    Attributes
    ----------
    cause : DivergenceCause
    check : str
        Which check tripped.
    step : int
        Steps done when it tripped (the state after step ``step``).
    time_s : float
        Time of that state [s], ``step * timestep_s``.
    """

    def __init__(self, message: str, cause: DivergenceCause, check: str, step: int, time_s: float):
        super().__init__(message)
        self.cause = cause
        self.check = check
        self.step = step
        self.time_s = time_s


_QUIET = [False]


def quiet_mujoco_log() -> None:
    """Stop MuJoCo writing ``MUJOCO_LOG.TXT`` into the working directory (and printing its
    warnings): every warning it counts is reported by :func:`check_chunk` instead."""
    if _QUIET[0]:
        return
    config = mujoco.MjLogConfig.get()
    config.logto_file = False
    config.logto_console = False
    config.set()
    _QUIET[0] = True


def _diverged(config, step: int, check: str) -> RideDivergedError:
    v = config.vehicle
    t_s = step * config.timestep_s
    where = f"ride diverged at step {step} (t = {t_s:.6g} s): {check}"
    sc = step_check(v, config.timestep_s, config.integrator, config.mode)
    if not sc.stable:
        damped = "overdamped" in sc.fastest and config.integrator.name != "IMPLICITFAST"
        return RideDivergedError(
            f"{where}. {DivergenceCause.STEP.value}: {sc.describe()}; use timestep_s <= "
            f"{sc.stable_below_s:.3g} s" + (" or integrator implicitfast" if damped else ""),
            DivergenceCause.STEP,
            check,
            step,
            t_s,
        )
    loads = static_axle_loads(v)
    hint = ""
    if min(loads.front_n, loads.rear_n) <= 0.0:
        hint = (
            f"; the vehicle cannot stand on both axles (static loads front {loads.front_n:.4g} N, "
            f"rear {loads.rear_n:.4g} N: a = {v.a!r} m, b = {v.b!r} m)"
        )
    return RideDivergedError(
        f"{where}. {DivergenceCause.INPUT.value}, not the time step ({sc.describe()}): check "
        f"the road under the wheels (amplitude, steps, slope) and the vehicle{hint}",
        DivergenceCause.INPUT,
        check,
        step,
        t_s,
    )


def _first(mask: np.ndarray) -> int | None:
    hits = np.flatnonzero(mask)
    return int(hits[0]) if hits.size else None


def road_limits(configs) -> np.ndarray:
    """Per ride, the |bounce| [m] and |pitch| [rad] below which :func:`check_chunk` cannot
    find it out of range, (n, 2): ``MAX_BOUNCE_M - H`` and ``MAX_PITCH_RAD - 2 H / (a + b)``
    with H the road's :meth:`~porpoise.roads.Road.height_bound_m` (the road under the wheels,
    (b h1 + a h2)/(a + b) and (h1 - h2)/(a + b), is within H and 2 H/(a + b)); -inf where the
    road has no bound (such a ride is always checked against its road)."""
    out = np.full((len(configs), 2), -np.inf)
    for i, c in enumerate(configs):
        h = c.road.height_bound_m()
        if h is not None:
            out[i] = MAX_BOUNCE_M - h, MAX_PITCH_RAD - 2.0 * h / c.vehicle.wheelbase_m
    return out


def chunk_within_limits(datas, time_s, abs_max, limits, i0: int, n: int, dt: float) -> bool:
    """True if :func:`check_chunk` would find nothing in a chunk whose states are finite:
    no MuJoCo warning, the time of every model's rows (``time_s``, (models, n)) advancing
    step by step, and each ride's largest |bounce| and |pitch| over the chunk (``abs_max``,
    (rides, 2)) within its :func:`road_limits` (``limits``, (rides, 2)).

    Why: the exact check evaluates every ride's road at every step (as much numpy work as
    the road controls); this one reads two columns of the states. False only says "look
    closer": the caller then runs :func:`check_chunk`, which names the ride and step.
    """
    for d in datas:
        if any(d.warning[w].number for w in range(len(d.warning))):
            return False
    expected = (i0 + 1 + np.arange(n)) * dt
    if (np.abs(time_s - expected) > _TIME_RTOL * np.maximum(1.0, expected)).any():
        return False
    return bool((abs_max <= limits).all())


def check_chunk(configs, datas, state, sensordata, i0: int, n: int, dt: float, qadr) -> None:
    """Raise RideDivergedError if a chunk of rollout steps [i0, i0 + n) went wrong.

    Row r of ``state[b]`` is ride b's state after step i0 + r + 1. ``qadr`` are the qpos
    addresses of bounce and pitch. The earliest failing step of any ride is reported (the
    step whose state first fails a check; for a MuJoCo warning, the step that raised it).
    """
    warned = []
    for d in datas:
        warned += [mujoco.mjtWarning(w).name for w in range(len(d.warning)) if d.warning[w].number]
    found = []  # (row, ride, check)
    steps = i0 + 1 + np.arange(n)
    for b, c in enumerate(configs):
        st, sd = state[b], sensordata[b]
        finite = np.isfinite(st).all(axis=1) & np.isfinite(sd).all(axis=1)
        row = _first(~finite)
        if row is not None:
            found.append((row, b, "the state or a sensor is not finite"))
        expected = steps * dt
        off = np.abs(st[:, 0] - expected) > _TIME_RTOL * np.maximum(1.0, expected)
        row = _first(off & finite)
        if row is not None:
            # rollout stops at the step that raised a warning (row - 1 holds its state) and
            # repeats that state to the end of the chunk: the step is i0 + row.
            why = f"MuJoCo warning {', '.join(warned)}" if warned else "the time did not advance"
            found.append((row - 1, b, f"{why} (the simulation stopped)"))
        h, _ = c.wheel_inputs(expected)
        v = c.vehicle
        z_road = (v.b * h[:, 0] + v.a * h[:, 1]) / v.wheelbase_m
        phi_road = (h[:, 0] - h[:, 1]) / v.wheelbase_m
        q = st[:, 1 + np.asarray(qadr)]
        dz, dphi = q[:, 0] - z_road, q[:, 1] - phi_road
        with np.errstate(invalid="ignore"):
            row = _first(np.abs(dz) > MAX_BOUNCE_M)
            if row is not None:
                found.append(
                    (
                        row,
                        b,
                        f"bounce relative to the road under the wheels {dz[row]:.4g} m, "
                        f"beyond +-{MAX_BOUNCE_M} m",
                    )
                )
            row = _first(np.abs(dphi) > MAX_PITCH_RAD)
            if row is not None:
                found.append(
                    (
                        row,
                        b,
                        f"pitch relative to the road under the wheels {dphi[row]:.4g} rad, "
                        f"beyond +-{MAX_PITCH_RAD} rad",
                    )
                )
    if not found:
        if warned:  # a warning that reset nothing we can see: say where it was counted
            check = f"MuJoCo warning {', '.join(warned)} in steps {i0 + 1}..{i0 + n}"
            raise _diverged(configs[0], i0 + n, check)
        return
    row, b, check = min(found)
    raise _diverged(configs[b], i0 + 1 + row, check)
