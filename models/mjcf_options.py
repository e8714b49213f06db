"""Options of the MuJoCo vehicle: how the road reaches the tyres, the drive switches, integration.

- :class:`Mode`: ``RIG`` (each tyre driven from below by the road at its axle) or ``DRIVE``
  (the vehicle travels; each tyre pushes from a contact point on the road).
- :class:`DriveOptions`: the switches of the drive mode (wheel radius, exact geometry, speed
  servo at the ground).
- :class:`Integrator`, :data:`DEFAULT_TIMESTEP_S`, :data:`DEFAULT_INTEGRATOR`.

Default time step and integrator, by measurement (2-core machine, 1 mm harmonic input,
steady-state sine fit against |T(jw)| A of eq. (5); all six bundled vehicles, 0.3-6 Hz,
2-15 m/s): semi-implicit ``EULER`` errs to first order in dt, worst amplitude error 0.40 % at
1 ms (v1/v2 near 3 Hz; 0.28 % for base) and 0.16 % at 0.5 ms, phase below 0.35 and 0.17
degrees (largest at the pitch resonance, where the phase is steepest); ``IMPLICITFAST`` errs
as much with the opposite sign. Euler's error is relative to each axle's own response, so
where the front and rear contributions nearly cancel it is large relative to |T| (v1 at
10 m/s and 2.0 Hz: +2.2 % at 0.5 ms). Default: ``RK4`` at 1 ms, < 0.01 % and 0.002 degrees
everywhere including those points, at 3.5 times Euler's cost per step (docs/mjcf_model.md,
benchmarks/bench_ride.py).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

__all__ = [
    "DEFAULT_INTEGRATOR",
    "DEFAULT_TIMESTEP_S",
    "SERVO_TIME_CONSTANT_S",
    "DriveOptions",
    "Integrator",
    "Mode",
]


class Integrator(enum.Enum):
    """MuJoCo integrators offered for rides (value = MJCF ``option/@integrator``)."""

    EULER = "Euler"
    IMPLICITFAST = "implicitfast"
    RK4 = "RK4"


class Mode(enum.Enum):
    """How the road reaches the tyres (value = the name used in files and on the command line)."""

    #: Each tyre driven from below by the road at its axle; the paper's assumptions.
    RIG = "rig"
    #: The vehicle travels; each tyre pushes from a contact point computed from the road.
    DRIVE = "drive"


DEFAULT_TIMESTEP_S = 1e-3
DEFAULT_INTEGRATOR = Integrator.RK4

#: Time constant of the drive mode's speed servo on the vehicle mass [s]: a critically damped
#: PD on the nominal position x0 + V t, kd = m / tau, kp = m / (4 tau^2) (no drift from a mean
#: force).
SERVO_TIME_CONSTANT_S = 0.002


@dataclass(frozen=True)
class DriveOptions:
    """Switches of the drive mode; all off is the rig mode's physics plus travel.

    Parameters
    ----------
    wheel_radius : bool
        The tyre touches the road where a rigid disc of the axle's wheel_radius_m does (the
        argmax of the disc envelope; geometric filtering of short wavelengths); else a point
        follower of the road directly below the wheel centre.
    horizontal_forces : bool
        Exact geometry: the tyre force acts at the actual wheel centre along the road normal
        at the contact (longitudinal component on slopes, lever arms of the pitched body);
        else vertical through the rig's small-angle tendon ``z + a phi``.
    drive_at_ground : bool
        The speed servo acts at the road, cg_height_m below the centre of gravity, and holds
        that point's speed; else at the centre of gravity.
    spacing_m : float
        Grid of the disc-contact search [m], > 0 (:func:`porpoise.roads.wheel_path`).
    """

    wheel_radius: bool = False
    horizontal_forces: bool = False
    drive_at_ground: bool = False
    spacing_m: float = 0.005

    def __post_init__(self) -> None:
        for name in ("wheel_radius", "horizontal_forces", "drive_at_ground"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"{name} = {getattr(self, name)!r} is not a bool")
        s = self.spacing_m
        if isinstance(s, bool) or not (isinstance(s, int | float) and math.isfinite(s) and s > 0):
            raise ValueError(f"spacing_m = {s!r} is out of range; allowed: finite and > 0 m")

    def to_attrs(self) -> dict:
        """Plain values for result metadata."""
        return {
            "wheel_radius": self.wheel_radius,
            "horizontal_forces": self.horizontal_forces,
            "drive_at_ground": self.drive_at_ground,
            "spacing_m": float(self.spacing_m),
        }
