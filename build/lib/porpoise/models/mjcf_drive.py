"""The MuJoCo vehicle in drive mode: it travels forward; the tyres act between wheel and road.

Topology (names in :data:`DRIVE_ELEMENT_NAMES`)::

    world
      front_contact, rear_contact   mocap bodies, placed each step at the tyre's contact point
      carriage  [drive: slide x]    massless; the speed servo acts here (or at the ground point)
        chassis [bounce: slide z, pitch: hinge -y] at the centre of gravity, as in models.mjcf
          front_axle, rear_axle     the file's unsprung masses, welded; site at the wheel centre

No MuJoCo contacts (``<flag contact="disable"/>``, as the rig): a rigid disc or a contact shoe on a
sampled height field chatters. The contact point is geometry, computed from the road for the
nominal path x(t) = x0 + V t (:func:`roads.envelope.wheel_path`) and fed per step.

Tyre: the rig's unilateral ``general`` actuator, ``gainprm = 1``, affine bias ``[b0, -k, -c]``,
force clamped to [0, large] (compression only; lift-off and landing happen by themselves).
Its transmission depends on ``DriveOptions.horizontal_forces``:

- off: the rig's fixed tendon ``z + a phi`` (``z - b phi``), b0 = F_static, and the road
  enters through ctrl = k x + c dx/dt with x the effective road under the wheel (the road, or
  the disc envelope minus R). Vertical force, small-angle kinematics: exactly the rig.
- on: a *site* transmission from the wheel-centre site ``{side}_wheel_centre`` to the refsite
  ``{side}_contact`` on the mocap body, gear ``0 0 1 0 0 0``: the length is
  L = n . (W - P), the wheel centre W relative to the contact point P along the mocap frame's
  z axis, which is set each step to the unit normal n from P to the nominal wheel centre
  (vertical for a point follower; the disc's radius through the contact point otherwise).
  b0 = F_static + k R (L = R at rest), so F = F_static + k (R - L) - c dL/dt: the force acts at
  the actual wheel centre along the road normal at the contact, with the actual lever arms of
  the pitched body (its longitudinal component on a slope, the m g (h - R) pitch term). MuJoCo's
  dL/dt is n . v_W only (mocap bodies have zero velocity), so ctrl = c n . v_P adds the
  contact point's motion (zero for a disc rolling smoothly over the road; V h' for a point).
  A site/refsite length was chosen over a spatial tendon |W - P|: with P on the nominal path,
  a wheel centre displaced along the road by pitch, (h - R) phi, would tilt a tendon by
  (h - R) phi / R and add a spurious horizontal stiffness F/R; the projection on n rolls.

Drive: a ``general`` actuator with an integrator activation, act' = ctrl = V and
F = kp (act - x) - kd dx/dt, a critically damped PD servo (:data:`SERVO_TIME_CONSTANT_S`) on the
target act = x0 + (kd / kp) V + V t. The activation is part of the state and integrated with
it (the target moves inside RK4's stages), so the servo holds the nominal path x0 + V t: a mean
resistance gives no drift, only F / kp of offset. It acts on the
carriage's x (force at the centre of gravity), or with ``DriveOptions.drive_at_ground`` on the
fixed tendon ``x + h phi``, the point cg_height_m below the centre of gravity: the force then
acts at the road and the servo holds that point on the path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco

from .linear import static_axle_loads
from .mjcf import (
    _FORCE_CAP_N,
    DEFAULT_INTEGRATOR,
    DEFAULT_TIMESTEP_S,
    Integrator,
    _axle_body,
    _chassis_inertial,
    _num,
)
from .vehicle import GRAVITY_M_S2, Vehicle

__all__ = [
    "DRIVE_ELEMENT_NAMES",
    "SERVO_TIME_CONSTANT_S",
    "DriveOptions",
    "build_drive_mjcf",
    "build_drive_model",
]

#: Time constant of the speed servo on the vehicle mass [s]: a critically damped PD on the
#: nominal position x0 + V t, kd = m / tau, kp = m / (4 tau^2) (no drift from a mean force).
SERVO_TIME_CONSTANT_S = 0.002

DRIVE_ELEMENT_NAMES = {
    "body": (
        "world",
        "front_contact",
        "rear_contact",
        "carriage",
        "chassis",
        "front_axle",
        "rear_axle",
    ),
    "joint": ("drive", "bounce", "pitch"),
    "geom": ("chassis_box", "front_wheel", "rear_wheel"),
    "site": ("front_contact", "rear_contact", "front_wheel_centre", "rear_wheel_centre"),
    "actuator": ("front_tyre", "rear_tyre", "drive"),
    "sensor": (
        "bounce_m",
        "pitch_rad",
        "bounce_rate_m_s",
        "pitch_rate_rad_s",
        "chassis_angacc_rad_s2",
        "front_tyre_force_n",
        "rear_tyre_force_n",
        "drive_force_n",
        "position_m",
        "speed_m_s",
    ),
}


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
        Grid of the disc-contact search [m], > 0 (:func:`roads.envelope.wheel_path`).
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


def build_drive_mjcf(
    vehicle: Vehicle,
    options: DriveOptions,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    integrator: Integrator = DEFAULT_INTEGRATOR,
    gravity_m_s2: float = GRAVITY_M_S2,
) -> str:
    """MJCF XML of the vehicle in drive mode.

    Parameters
    ----------
    vehicle : Vehicle
    options : DriveOptions
    timestep_s, integrator, gravity_m_s2 : as :func:`models.mjcf.build_mjcf`.

    Returns
    -------
    str
        The model; with the carriage at x = 0, ``qpos = 0`` is static equilibrium on a flat
        road at height 0 (mocap bodies at the contact points below the wheel centres).
    """
    if not isinstance(options, DriveOptions):
        raise TypeError(f"options = {options!r} is not a DriveOptions")
    if not (math.isfinite(timestep_s) and timestep_s > 0.0):
        raise ValueError(f"timestep_s = {timestep_s!r} is out of range; allowed: > 0 s")
    if not isinstance(integrator, Integrator):
        raise TypeError(f"integrator = {integrator!r} is not an Integrator")
    v = vehicle
    h = v.cg_height_m
    loads = static_axle_loads(v, gravity_m_s2)
    mass_c, x_c, z_c, j_c = _chassis_inertial(v)
    box_len = v.wheelbase_m + v.front.wheel_radius_m + v.rear.wheel_radius_m
    kd = v.m / SERVO_TIME_CONSTANT_S
    kp = v.m / (4.0 * SERVO_TIME_CONSTANT_S**2)
    servo = (
        f'dyntype="integrator" gainprm="{_num(kp)}" biastype="affine" '
        f'biasprm="0 {_num(-kp)} {_num(-kd)}" ctrllimited="false"'
    )
    sides = (("front", v.front, v.a, loads.front_n), ("rear", v.rear, -v.b, loads.rear_n))

    mocaps, tendons, tyres = [], [], []
    for side, axle, x, load in sides:
        k, c = axle.tyre_stiffness_n_m, axle.tyre_damping_n_s_m
        mocaps.append(
            f'<body name="{side}_contact" mocap="true" pos="{_num(x)} 0 0">'
            f'<site name="{side}_contact" size="0.02" rgba="0.8 0.1 0.1 1"/></body>'
        )
        common = (
            f'gainprm="1" biastype="affine" ctrllimited="false" forcelimited="true" '
            f'forcerange="0 {_FORCE_CAP_N!r}"'
        )
        if options.horizontal_forces:
            b0 = load + k * axle.wheel_radius_m
            tyres.append(
                f'<general name="{side}_tyre" site="{side}_wheel_centre" refsite="{side}_contact" '
                f'gear="0 0 1 0 0 0" biasprm="{_num(b0)} {_num(-k)} {_num(-c)}" {common}/>'
            )
        else:
            tendons.append(
                f'<fixed name="{side}_tyre"><joint joint="bounce" coef="1"/>'
                f'<joint joint="pitch" coef="{_num(x)}"/></fixed>'
            )
            tyres.append(
                f'<general name="{side}_tyre" tendon="{side}_tyre" '
                f'biasprm="{_num(load)} {_num(-k)} {_num(-c)}" {common}/>'
            )
    if options.drive_at_ground:
        tendons.append(
            f'<fixed name="drive_point"><joint joint="drive" coef="1"/>'
            f'<joint joint="pitch" coef="{_num(h)}"/></fixed>'
        )
        drive = f'<general name="drive" tendon="drive_point" {servo}/>'
    else:
        drive = f'<general name="drive" joint="drive" {servo}/>'
    tendon_block = f"<tendon>\n    {chr(10).join(tendons)}\n  </tendon>" if tendons else ""
    nl = "\n    "
    return f"""<mujoco model="porpoise_{v.name}_drive">
  <!-- Generated by models.mjcf_drive.build_drive_mjcf from {v.source}; do not edit by hand. -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{_num(timestep_s)}" integrator="{integrator.value}"
          gravity="0 0 {_num(-gravity_m_s2)}">
    <flag contact="disable" constraint="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" group="1"/>
  </default>
  <worldbody>
    {nl.join(mocaps)}
    <body name="carriage" pos="0 0 0">
      <joint name="drive" type="slide" axis="1 0 0"/>
      <!-- MuJoCo refuses a massless body with a joint: a negligible token mass. -->
      <inertial pos="0 0 0" mass="1e-3" diaginertia="1e-6 1e-6 1e-6"/>
      <body name="chassis" pos="0 0 {_num(h)}">
        <joint name="bounce" type="slide" axis="0 0 1"/>
        <joint name="pitch" type="hinge" axis="0 -1 0"/>
        <inertial pos="{_num(x_c)} 0 {_num(z_c)}" mass="{_num(mass_c)}"
                  diaginertia="{_num(j_c)} {_num(j_c)} {_num(j_c)}"/>
        <geom name="chassis_box" type="box" size="{_num(box_len / 2)} 1 0.3"
              pos="{_num((v.a - v.b) / 2)} 0 0.3" rgba="0.9 0.6 0.1 1"/>{
        _axle_body("front", v.front, v.a, h, site=True)
    }{_axle_body("rear", v.rear, -v.b, h, site=True)}
      </body>
    </body>
  </worldbody>
  {tendon_block}
  <actuator>
    {nl.join(tyres)}
    {drive}
  </actuator>
  <sensor>
    <jointpos name="bounce_m" joint="bounce"/>
    <jointpos name="pitch_rad" joint="pitch"/>
    <jointvel name="bounce_rate_m_s" joint="bounce"/>
    <jointvel name="pitch_rate_rad_s" joint="pitch"/>
    <frameangacc name="chassis_angacc_rad_s2" objtype="body" objname="chassis"/>
    <actuatorfrc name="front_tyre_force_n" actuator="front_tyre"/>
    <actuatorfrc name="rear_tyre_force_n" actuator="rear_tyre"/>
    <actuatorfrc name="drive_force_n" actuator="drive"/>
    <jointpos name="position_m" joint="drive"/>
    <jointvel name="speed_m_s" joint="drive"/>
  </sensor>
</mujoco>
"""


def build_drive_model(
    vehicle: Vehicle,
    options: DriveOptions,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    integrator: Integrator = DEFAULT_INTEGRATOR,
    gravity_m_s2: float = GRAVITY_M_S2,
) -> mujoco.MjModel:
    """Compiled :class:`mujoco.MjModel` of :func:`build_drive_mjcf` (same parameters)."""
    return mujoco.MjModel.from_xml_string(
        build_drive_mjcf(vehicle, options, timestep_s, integrator, gravity_m_s2)
    )
