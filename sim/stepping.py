"""The time step against the vehicle: is a MuJoCo integrator stable and accurate at this step?

With both tyres on the road the vehicle is the linear system M q'' + C q' + K q = f(t),
q = (z, phi) (:func:`porpoise.models.stiffness_matrix`, :func:`porpoise.models.damping_matrix`;
the tyres are MuJoCo actuators, so nothing else is stiff). Each integrator advances the
state x = (q, q') by a linear one-step map S(dt), dx' = A x with
A = [[0, I], [-M^-1 K, -M^-1 C]]:

- ``RK4``: S = I + hA + (hA)^2/2 + (hA)^3/6 + (hA)^4/24, h = dt;
- ``EULER`` (MuJoCo's semi-implicit Euler; the tyre dampers are actuators, integrated
  explicitly): v+ = v + h M^-1 (-K q - C v), q+ = q + h v+;
- ``IMPLICITFAST`` (implicit in the velocity-dependent actuator forces):
  v+ = v + h (M + h C)^-1 (-K q - C v), q+ = q + h v+.

The step is stable when the spectral radius of S (the growth per step of the worst mode) is
at most 1. A tyre off the road only removes its spring and damper, so contact is the
stiffest state: a step that is stable here is stable for the whole ride. The drive mode adds
the speed servo on the travel along x, critically damped at 1/(2 tau) per second
(:data:`porpoise.models.SERVO_TIME_CONSTANT_S`).

Accuracy: the integrator's modes are log(eig(S))/h; their relative distance from eig(A) is
the error in frequency and decay rate it puts on the vehicle's own modes.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from porpoise.models import (
    SERVO_TIME_CONSTANT_S,
    Integrator,
    Mode,
    Vehicle,
    damping_matrix,
    stiffness_matrix,
)

__all__ = [
    "MAX_HOLD_LOSS",
    "MAX_MODAL_ERROR",
    "MIN_STEPS_PER_PERIOD",
    "SettingWarning",
    "StepCheck",
    "input_hold_loss",
    "setting_warnings",
    "step_check",
]

#: Fewer steps than this per period of the fastest mode is questionable: a landing after a
#: flight lasts about half a period of the tyre mode, so it is then resolved by fewer than 10
#: steps and the lift-off statistics change with the step (measured on k = 1e9 N/m: 14 steps
#: per period at 1 ms).
MIN_STEPS_PER_PERIOD = 20.0
#: Largest relative error of the integrator's modes (frequency and decay rate) that passes
#: without a warning: 1 %, ten times the 0.1 % agreement the default step is validated to.
MAX_MODAL_ERROR = 0.01
#: Largest loss of a harmonic input's amplitude by the control's hold over one step,
#: 1 - sin(pi f dt) / (pi f dt), that passes without a warning: 1 % (f dt > 0.078).
MAX_HOLD_LOSS = 0.01
# The f dt at which the hold loses MAX_HOLD_LOSS: 1 - sin x / x = x^2 / 6 to first order.
_HOLD_FDT = math.sqrt(6.0 * MAX_HOLD_LOSS) / math.pi


def _state_matrix(vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, C, K) of the vehicle in contact, with the drive servo as a third coordinate."""
    m = np.diag([vehicle.m, vehicle.J])
    return m, damping_matrix(vehicle), stiffness_matrix(vehicle)


def _servo(vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, C, K) of the drive mode's speed servo: kd = m / tau, kp = m / (4 tau^2)."""
    tau = SERVO_TIME_CONSTANT_S
    return (
        np.array([[vehicle.m]]),
        np.array([[vehicle.m / tau]]),
        np.array([[vehicle.m / (4.0 * tau * tau)]]),
    )


def _continuous(m, c, k) -> np.ndarray:
    n = m.shape[0]
    minv = np.linalg.inv(m)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ k, -minv @ c]])


def _step_map(m, c, k, h: float, integrator: Integrator) -> np.ndarray:
    """S(h) of the module docstring for the system (m, c, k)."""
    n = m.shape[0]
    if integrator is Integrator.RK4:
        ha = h * _continuous(m, c, k)
        s = np.eye(2 * n)
        term = np.eye(2 * n)
        for i in range(1, 5):
            term = term @ ha / i
            s = s + term
        return s
    solve = np.linalg.inv(m + h * c) if integrator is Integrator.IMPLICITFAST else np.linalg.inv(m)
    # v+ = v + h solve (-K q - C v); q+ = q + h v+.
    dv_dq, dv_dv = -h * solve @ k, np.eye(n) - h * solve @ c
    return np.block([[np.eye(n) + h * dv_dq, h * dv_dv], [dv_dq, dv_dv]])


def _growth(systems, h: float, integrator: Integrator) -> float:
    return max(
        float(np.max(np.abs(np.linalg.eigvals(_step_map(*s, h, integrator))))) for s in systems
    )


def _modal_error(systems, h: float, integrator: Integrator) -> float:
    """Largest relative distance of the integrator's modes log(eig S)/h from eig A."""
    worst = 0.0
    for s in systems:
        exact = np.linalg.eigvals(_continuous(*s))
        mu = np.linalg.eigvals(_step_map(*s, h, integrator)).astype(complex)
        if np.any(mu == 0):
            return math.inf
        numeric = np.log(mu) / h
        # Pair each exact mode with the nearest numerical one (4 modes: 24 pairings).
        best = min(
            max(abs(numeric[j] - exact[i]) / abs(exact[i]) for i, j in enumerate(p))
            for p in itertools.permutations(range(exact.size))
        )
        worst = max(worst, float(best))
    return worst


@dataclass(frozen=True)
class StepCheck:
    """How an integrator at a time step treats the linearised vehicle, tyres on the road.

    Attributes
    ----------
    timestep_s : float
    integrator : Integrator
    fastest_rate_1_s : float
        Largest |eigenvalue| of the vehicle in contact [1/s] (its fastest mode).
    fastest : str
        What that mode is: "a mode of natural frequency F Hz" or "an overdamped mode (the
        tyre damping)".
    growth_per_step : float
        Spectral radius of the one-step map (> 1: unstable).
    stable_below_s : float
        Largest stable time step [s] (to 0.1 %), for the message.
    modal_error : float
        Largest relative error of the integrator's modes (frequency and decay rate).
    servo : bool
        Whether the drive servo was included (drive mode).
    """

    timestep_s: float
    integrator: Integrator
    fastest_rate_1_s: float
    fastest: str
    growth_per_step: float
    stable_below_s: float
    modal_error: float
    servo: bool = False

    @property
    def stable(self) -> bool:
        # Round-off in eig of a 4x4 matrix: 1e-12 above 1 is still a decaying or neutral mode.
        return self.growth_per_step <= 1.0 + 1e-12

    @property
    def steps_per_period(self) -> float:
        """Steps per period 2 pi / |lambda| of the fastest mode."""
        return 2.0 * math.pi / (self.fastest_rate_1_s * self.timestep_s)

    def describe(self) -> str:
        """One clause: the fastest mode and what the step does to it."""
        return (
            f"the fastest mode of the vehicle on its tyres is {self.fastest} (|lambda| = "
            f"{self.fastest_rate_1_s:.4g} 1/s); {self.integrator.name} at timestep_s = "
            f"{self.timestep_s!r} multiplies the worst mode by {self.growth_per_step:.4g} per "
            f"step and is stable up to {self.stable_below_s:.3g} s"
        )

    def warnings(self) -> list[str]:
        """What is questionable about the step (empty if nothing)."""
        out = []
        if not self.stable:
            return out  # refused, not warned about
        if self.steps_per_period < MIN_STEPS_PER_PERIOD:
            out.append(
                f"timestep_s = {self.timestep_s!r} resolves the fastest mode ({self.fastest}) "
                f"by {self.steps_per_period:.3g} steps per period, fewer than "
                f"{MIN_STEPS_PER_PERIOD:g}: tyre landings and lift-off statistics will change "
                f"with the step; use timestep_s <= "
                f"{2.0 * math.pi / (MIN_STEPS_PER_PERIOD * self.fastest_rate_1_s):.3g} s"
            )
        if self.modal_error > MAX_MODAL_ERROR:
            out.append(
                f"timestep_s = {self.timestep_s!r} with {self.integrator.name} shifts the "
                f"vehicle's modes (frequency and decay rate) by up to "
                f"{100.0 * self.modal_error:.3g} % (more than {100.0 * MAX_MODAL_ERROR:g} %): "
                "results will change with the step; use a smaller timestep_s or RK4"
            )
        return out


def step_check(
    vehicle: Vehicle, timestep_s: float, integrator: Integrator, mode: Mode = Mode.RIG
) -> StepCheck:
    """:class:`StepCheck` of ``vehicle`` at ``timestep_s`` [s] with ``integrator``."""
    systems = [_state_matrix(vehicle)] + ([_servo(vehicle)] if mode is Mode.DRIVE else [])
    lam = np.linalg.eigvals(_continuous(*systems[0]))
    fastest = lam[np.argmax(np.abs(lam))]
    rate = float(abs(fastest))
    if abs(fastest.imag) > 1e-9 * rate:
        what = f"a mode of natural frequency {rate / (2.0 * math.pi):.4g} Hz"
    else:
        what = "an overdamped mode (the tyre damping)"
    growth = _growth(systems, timestep_s, integrator)
    if growth <= 1.0 + 1e-12:
        stable_below = timestep_s
        hi = timestep_s
        while _growth(systems, hi, integrator) <= 1.0 + 1e-12 and hi < 1e3:
            stable_below, hi = hi, 2.0 * hi
    else:
        stable_below, hi = 0.0, timestep_s
    lo = stable_below
    if hi > lo:
        if lo == 0.0:
            lo = hi
            while _growth(systems, lo, integrator) > 1.0 + 1e-12 and lo > 1e-12:
                lo /= 2.0
        while hi - lo > 1e-3 * lo:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _growth(systems, mid, integrator) <= 1.0 + 1e-12 else (lo, mid)
        stable_below = lo
    return StepCheck(
        timestep_s=float(timestep_s),
        integrator=integrator,
        fastest_rate_1_s=rate,
        fastest=what,
        growth_per_step=growth,
        stable_below_s=stable_below,
        modal_error=_modal_error(systems[:1], timestep_s, integrator),
        servo=mode is Mode.DRIVE,
    )


def input_hold_loss(freq_hz: float, timestep_s: float) -> float:
    """Amplitude lost by holding a harmonic input of ``freq_hz`` over each step:
    1 - sin(pi f dt) / (pi f dt) (the control is constant over a step)."""
    x = math.pi * freq_hz * timestep_s
    return 1.0 - math.sin(x) / x if x > 0.0 else 0.0


class SettingWarning(UserWarning):
    """A setting that runs, but whose results are questionable (the message says why)."""


def setting_warnings(
    vehicle: Vehicle,
    timestep_s: float,
    integrator: Integrator,
    mode: Mode = Mode.RIG,
    input_freq_hz=(),
    output_rate_hz: float | None = None,
) -> list[str]:
    """Why a ride's step is questionable for ``vehicle`` and its harmonic inputs [Hz].

    The step against the fastest mode (:meth:`StepCheck.warnings`), the hold of each input
    over a step (:data:`MAX_HOLD_LOSS`) and, with ``output_rate_hz``, inputs at or above
    the output Nyquist frequency (the stored series alias them).
    """
    check = step_check(vehicle, timestep_s, integrator, mode)
    out = [f"vehicle {vehicle.name}: {w}" for w in check.warnings()]
    for f in sorted(set(input_freq_hz)):
        loss = input_hold_loss(f, timestep_s)
        if loss > MAX_HOLD_LOSS:
            out.append(
                f"an input of {f:.6g} Hz is held over steps of timestep_s = {timestep_s!r} "
                f"({1.0 / (f * timestep_s):.3g} steps per period): {100.0 * loss:.3g} % of its "
                f"amplitude is lost; use timestep_s <= {_HOLD_FDT / f:.3g} s"
            )
        if output_rate_hz is not None and f >= 0.5 * output_rate_hz:
            out.append(
                f"an input of {f:.6g} Hz is at or above the Nyquist frequency "
                f"{0.5 * output_rate_hz:.6g} Hz of output_rate_hz = {output_rate_hz!r}: the "
                "recorded series alias it"
            )
    return out
