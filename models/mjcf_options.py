"""Options of the MuJoCo vehicle: how the road reaches the tyres, the drive switches, integration.

- :class:`Mode`: ``RIG`` (each tyre driven from below by the road at its axle), ``DRIVE``
  (the vehicle travels; each tyre pushes from a contact point on the road) or ``FIALA`` (the
  full multibody check: rolling wheels on a Fiala tyre, driven by torque, on the exact road).
- :class:`DriveOptions`: the switches of the drive mode (wheel radius, exact geometry, speed
  servo at the ground) and of the Fiala mode (:class:`DrivenAxles`, touch-only tyre law,
  drawbar pull).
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
    "SPEED_CONTROL_HZ",
    "DriveOptions",
    "DrivenAxles",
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
    #: The vehicle travels on rolling wheels (spin inertia) with Fiala tyres (touch-only normal
    #: force, longitudinal slip force, rolling resistance) at the rigid-disc contact on the
    #: exact road, driven by torque at the wheels (models/tyre/fiala.c).
    FIALA = "fiala"


class DrivenAxles(enum.Enum):
    """Where the Fiala mode's speed controller acts (value = the campaign key's value)."""

    #: A servo at the centre of gravity (as the drive mode); the wheels roll freely.
    CG = "cg"
    FRONT = "front"
    REAR = "rear"
    #: Both axles, the torque split in proportion to the static axle loads.
    BOTH = "both"
    #: No drive at all: the vehicle coasts on free-rolling wheels (a coast-down test).
    NONE = "none"


DEFAULT_TIMESTEP_S = 1e-3
DEFAULT_INTEGRATOR = Integrator.RK4

#: Time constant of the drive mode's speed servo on the vehicle mass [s]: a critically damped
#: PD on the nominal position x0 + V t, kd = m / tau, kp = m / (4 tau^2) (no drift from a mean
#: force).
SERVO_TIME_CONSTANT_S = 0.002

#: Natural frequency of the Fiala mode's PI speed controller at the driven wheels [Hz],
#: critically damped on the vehicle mass: F = m (2 w (V - v) + w^2 (x_target - x)),
#: w = 2 pi SPEED_CONTROL_HZ. A driver or engine governor holds the speed slowly: 0.2 Hz is
#: below every ride mode (the bounce and pitch modes are near 2 Hz) and far below the
#: tyres' slip dynamics, so the controller neither fights the pitch motion nor the slip.
SPEED_CONTROL_HZ = 0.2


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
    driven_axles : DrivenAxles
        Fiala mode: where the speed controller acts (torque at the wheels, or ``CG``).
    touch_only : bool
        Fiala mode: the normal force k d + c d' acts only while the tyre is compressed (the
        Fiala tyre); False: max(0, k d + c d'), the rig's law (for the ablation).
    drawbar_pull_n : float
        Fiala mode: a horizontal pull backwards on the body [N], >= 0 (a tractor's implement).
    drawbar_height_m : float
        Its height above the road at static equilibrium [m], >= 0.
    """

    wheel_radius: bool = False
    horizontal_forces: bool = False
    drive_at_ground: bool = False
    spacing_m: float = 0.005
    driven_axles: DrivenAxles = DrivenAxles.CG
    touch_only: bool = True
    drawbar_pull_n: float = 0.0
    drawbar_height_m: float = 0.5

    def __post_init__(self) -> None:
        for name in ("wheel_radius", "horizontal_forces", "drive_at_ground", "touch_only"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"{name} = {getattr(self, name)!r} is not a bool")
        s = self.spacing_m
        if isinstance(s, bool) or not (isinstance(s, int | float) and math.isfinite(s) and s > 0):
            raise ValueError(f"spacing_m = {s!r} is out of range; allowed: finite and > 0 m")
        if not isinstance(self.driven_axles, DrivenAxles):
            raise TypeError(
                f"driven_axles = {self.driven_axles!r} is not a DrivenAxles; allowed: "
                f"{', '.join(d.value for d in DrivenAxles)}"
            )
        for name in ("drawbar_pull_n", "drawbar_height_m"):
            x = getattr(self, name)
            if isinstance(x, bool) or not (
                isinstance(x, int | float) and math.isfinite(x) and x >= 0
            ):
                raise ValueError(f"{name} = {x!r} is out of range; allowed: finite and >= 0")

    def fiala_defaults(self) -> bool:
        """The Fiala-only switches are at their defaults (as the rig and drive modes need)."""
        d = DriveOptions()
        return (self.driven_axles, self.touch_only, self.drawbar_pull_n) == (
            d.driven_axles,
            d.touch_only,
            d.drawbar_pull_n,
        )

    def drive_defaults(self) -> bool:
        """The drive-mode switches are off (as the rig and Fiala modes need)."""
        return not (self.wheel_radius or self.horizontal_forces or self.drive_at_ground)

    def to_attrs(self) -> dict:
        """Plain values for result metadata."""
        return {
            "wheel_radius": self.wheel_radius,
            "horizontal_forces": self.horizontal_forces,
            "drive_at_ground": self.drive_at_ground,
            "spacing_m": float(self.spacing_m),
            "driven_axles": self.driven_axles.value,
            "touch_only": self.touch_only,
            "drawbar_pull_n": float(self.drawbar_pull_n),
            "drawbar_height_m": float(self.drawbar_height_m),
        }
