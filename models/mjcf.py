"""The MuJoCo vehicle: one MJCF builder for the rig and drive modes.

Rig mode (:attr:`Mode.RIG`). The chassis is one body with a slide joint ``bounce`` (z, up)
and a hinge ``pitch`` (axis 0 -1 0, so positive = nose-up with x forward) at the centre of
gravity; ``qpos = 0`` is the static equilibrium on a flat road. The tyres are *not* MuJoCo
contacts (whose softness is scaled by MuJoCo's own effective-mass estimate, not in N/m): each
tyre is a fixed tendon whose length is the small-angle contact-point displacement of the
paper, ``L1 = z + a phi`` (``front_tyre``) and ``L2 = z - b phi`` (``rear_tyre``), driven by a
``general`` actuator with ``gainprm = 1``, affine bias ``[F_static, -k, -c]`` and
``forcerange = [0, large]``::

    F = clamp(ctrl + F_static - k L - c dL/dt, 0, large)

With the per-step control ``ctrl = k x(t) + c dx/dt(t)`` carrying the road height x and rate
at that axle (:func:`tyre_control`, which reads k and c back from the compiled actuators),
this is exactly the unilateral tyre ``F = max(0, F_static + k (x - L) + c (dx/dt - dL/dt))``:
the force is zero while the tyre would pull (the wheel is off the road), and it lands again.

Drive mode (:attr:`Mode.DRIVE`)::

    world
      front_contact, rear_contact   mocap bodies, placed each step at the tyre's contact point
      carriage  [drive: slide x]    massless; the speed servo acts here (or at the ground point)
        chassis [bounce, pitch]     as in the rig
          front_axle, rear_axle     the file's unsprung masses, welded; site at the wheel centre

The contact point is geometry, computed from the road for the nominal path x(t) = x0 + V t
(:func:`porpoise.roads.wheel_path`) and fed per step (no MuJoCo contacts: a rigid disc or a
contact shoe on a sampled height field chatters). The tyre is the rig's unilateral actuator;
its transmission depends on ``DriveOptions.horizontal_forces``:

- off: the rig's fixed tendon ``z + a phi`` (``z - b phi``), bias F_static, and the road
  enters through ctrl = k x + c dx/dt with x the effective road under the wheel (the road, or
  the disc envelope minus R). Vertical force, small-angle kinematics: exactly the rig.
- on: a *site* transmission from the wheel-centre site ``{side}_wheel_centre`` to the refsite
  ``{side}_contact`` on the mocap body, gear ``0 0 1 0 0 0``: the length is
  L = n . (W - P), the wheel centre W relative to the contact point P along the mocap frame's
  z axis, which is set each step to the unit normal n from P to the nominal wheel centre.
  Bias F_static + k R (L = R at rest), so F = F_static + k (R - L) - c dL/dt: the force acts
  at the actual wheel centre along the road normal, with the actual lever arms of the
  pitched body (its longitudinal component on a slope, the m g (h - R) pitch term). MuJoCo's
  dL/dt is n . v_W only (mocap bodies have zero velocity), so ctrl = c n . v_P adds the
  contact point's motion. A site/refsite length was chosen over a spatial tendon |W - P|:
  with P on the nominal path, a wheel centre displaced along the road by pitch, (h - R) phi,
  would tilt a tendon by (h - R) phi / R and add a spurious horizontal stiffness F/R.

Drive servo: a ``general`` actuator with an integrator activation, act' = ctrl = V and
F = kp (act - x) - kd dx/dt, critically damped (:data:`SERVO_TIME_CONSTANT_S`), on the target
act = x0 + (kd / kp) V + V t. The activation is part of the state and integrated with it, so
the servo holds the nominal path: a mean resistance gives no drift, only F / kp of offset. It
acts on the carriage's x (force at the centre of gravity), or with
``DriveOptions.drive_at_ground`` on the fixed tendon ``x + h phi``, the point cg_height_m below
the centre of gravity.

Unsprung mass (both modes): an unsprung vehicle has its axles rigidly on the body, so each
axle is a named body welded to the chassis at the axle position and wheel-centre height, with
the file's ``unsprung_mass_kg`` (a solid cylinder of the wheel radius and length equal to the
radius, axis along y). The chassis body's own mass, centre of mass and inertia are reduced so
that the totals are exactly the file's: mass m, centre of gravity at the joint origin, pitch
inertia J about it.

Every element is named (:func:`element_names`, tested); the sensors of both modes come from
one table, :data:`SENSORS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from .linear import static_axle_loads
from .mjcf_options import (
    DEFAULT_INTEGRATOR,
    DEFAULT_TIMESTEP_S,
    SERVO_TIME_CONSTANT_S,
    DrivenAxles,
    DriveOptions,
    Integrator,
    Mode,
)
from .vehicle import GRAVITY_M_S2, Vehicle

__all__ = [
    "SENSORS",
    "Sensor",
    "axle_inertia_kg_m2",
    "build_mjcf",
    "build_model",
    "element_names",
    "sensor_column",
    "tyre_control",
    "tyre_gains",
]

# Upper actuator force limit [N]: far above any tyre load, only there because MuJoCo's
# forcerange needs two finite numbers. Divergence is caught by sim.ride, not by this cap.
_FORCE_CAP_N = 1e12
_SIDES = ("front", "rear")
# A spinning wheel body without unsprung mass still needs a mass [kg] (taken off the chassis).
_WHEEL_TOKEN_KG = 1.0


@dataclass(frozen=True)
class Sensor:
    """One MuJoCo sensor of the vehicle.

    Attributes
    ----------
    name : str
        Sensor name, with its unit in the name.
    element : str
        MJCF sensor element (``jointpos``, ``actuatorfrc``, ...).
    target : str
        Its attribute, e.g. ``joint="bounce"``.
    units : str
    modes : tuple of Mode
        The models that have it.
    """

    name: str
    element: str
    target: str
    units: str
    modes: tuple = (Mode.RIG, Mode.DRIVE, Mode.FIALA)


_TRAVEL = (Mode.DRIVE, Mode.FIALA)
_FIALA = (Mode.FIALA,)
_NOT_FIALA = (Mode.RIG, Mode.DRIVE)

#: The sensors of the vehicle, in model order. The Fiala mode's tyre forces are columns of its
#: plugin's sensor ``tyres`` (:data:`porpoise.models.tyre.SENSOR_COLUMNS`).
SENSORS = (
    Sensor("bounce_m", "jointpos", 'joint="bounce"', "m"),
    Sensor("pitch_rad", "jointpos", 'joint="pitch"', "rad"),
    Sensor("bounce_rate_m_s", "jointvel", 'joint="bounce"', "m/s"),
    Sensor("pitch_rate_rad_s", "jointvel", 'joint="pitch"', "rad/s"),
    Sensor("chassis_angacc_rad_s2", "frameangacc", 'objtype="body" objname="chassis"', "rad/s^2"),
    Sensor(
        "front_tyre_force_n", "actuatorfrc", 'actuator="front_tyre"', "N", (Mode.RIG, Mode.DRIVE)
    ),
    Sensor("rear_tyre_force_n", "actuatorfrc", 'actuator="rear_tyre"', "N", _NOT_FIALA),
    Sensor("drive_force_n", "actuatorfrc", 'actuator="drive"', "N", _TRAVEL),
    Sensor("position_m", "jointpos", 'joint="drive"', "m", _TRAVEL),
    Sensor("speed_m_s", "jointvel", 'joint="drive"', "m/s", _TRAVEL),
    Sensor("front_spin_rad_s", "jointvel", 'joint="front_spin"', "rad/s", _FIALA),
    Sensor("rear_spin_rad_s", "jointvel", 'joint="rear_spin"', "rad/s", _FIALA),
    Sensor("tyres", "plugin", 'instance="tyres"', "see porpoise.models.tyre", _FIALA),
)


def sensor_column(model: mujoco.MjModel, name: str) -> int:
    """Column of ``model``'s sensordata holding the quantity ``name``: a sensor of
    :data:`SENSORS`, or in the Fiala mode a column of the tyre plugin's sensor."""
    from .tyre import SENSOR_COLUMNS

    try:
        return int(model.sensor_adr[model.sensor(name).id])
    except KeyError:
        columns = [c for c, _ in SENSOR_COLUMNS]
        if name not in columns:
            raise
        return int(model.sensor_adr[model.sensor("tyres").id]) + columns.index(name)


def element_names(mode: Mode = Mode.RIG, drive: DriveOptions | None = None) -> dict:
    """Names of every element of the model, by MuJoCo object type, in model order."""
    drive = drive or DriveOptions()
    sensors = tuple(s.name for s in SENSORS if mode in s.modes)
    if mode is Mode.FIALA:
        return {
            "body": (
                "world",
                "front_contact",
                "rear_contact",
                "carriage",
                "chassis",
                "front_wheel",
                "rear_wheel",
            ),
            "joint": ("drive", "bounce", "pitch", "front_spin", "rear_spin"),
            "geom": ("chassis_box", "front_wheel", "rear_wheel"),
            "site": ("front_contact", "rear_contact", "front_wheel_centre", "rear_wheel_centre"),
            "tendon": (),
            "actuator": ("drive", "slip"),
            "sensor": sensors,
        }
    if mode is Mode.RIG:
        return {
            "body": ("world", "chassis", "front_axle", "rear_axle"),
            "joint": ("bounce", "pitch"),
            "geom": ("road", "chassis_box", "front_wheel", "rear_wheel"),
            "site": (),
            "tendon": ("front_tyre", "rear_tyre"),
            "actuator": ("front_tyre", "rear_tyre"),
            "sensor": sensors,
        }
    tendons = () if drive.horizontal_forces else ("front_tyre", "rear_tyre")
    return {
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
        "tendon": tendons + (("drive_point",) if drive.drive_at_ground else ()),
        "actuator": ("front_tyre", "rear_tyre", "drive"),
        "sensor": sensors,
    }


def axle_inertia_kg_m2(mass_kg: float, wheel_radius_m: float) -> tuple[float, float, float]:
    """Own inertia of an axle body about its centre (Ixx, Iyy, Izz) [kg m^2].

    A solid cylinder of radius r and length r, axis along y: Iyy = m r^2 / 2,
    Ixx = Izz = m (3 r^2 + r^2) / 12 = m r^2 / 3 (satisfies MuJoCo's triangle inequality).
    """
    r2 = wheel_radius_m * wheel_radius_m
    return (mass_kg * r2 / 3.0, mass_kg * r2 / 2.0, mass_kg * r2 / 3.0)


def _num(x: float) -> str:
    return repr(float(x))


def _wheel_parts(vehicle: Vehicle, spinning: bool) -> list[tuple[float, float, float, float]]:
    """(mass [kg], x [m], z [m], own Iyy [kg m^2]) of each axle's body relative to the CG.

    Welded axles (rig, drive) are solid cylinders of the unsprung mass; spinning wheels (the
    Fiala mode) carry the unsprung mass (at least :data:`_WHEEL_TOKEN_KG`, so MuJoCo accepts a
    moving body) and the file's spin inertia."""
    parts = []
    for axle, x in ((vehicle.front, vehicle.a), (vehicle.rear, -vehicle.b)):
        z = axle.wheel_radius_m - vehicle.cg_height_m
        if spinning:
            mass = max(axle.unsprung_mass_kg, _WHEEL_TOKEN_KG)
            parts.append((mass, x, z, axle.wheel_inertia_kg_m2))
        else:
            iyy = axle_inertia_kg_m2(axle.unsprung_mass_kg, axle.wheel_radius_m)[1]
            parts.append((axle.unsprung_mass_kg, x, z, iyy))
    return parts


def _chassis_inertial(vehicle: Vehicle, spinning: bool = False):
    """Chassis-only mass [kg], CoM (x, z) [m] and pitch inertia about its CoM [kg m^2]."""
    parts = _wheel_parts(vehicle, spinning)
    mass_c = vehicle.m - sum(p[0] for p in parts)
    # Total CoM at the origin: mass_c * r_c + sum(m_i r_i) = 0.
    x_c = -sum(p[0] * p[1] for p in parts) / mass_c
    z_c = -sum(p[0] * p[2] for p in parts) / mass_c
    # Parallel axes about the total CoM (the joint origin): J = Jc + mc|rc|^2 + sum(Ii + mi|ri|^2).
    j_c = (
        vehicle.J
        - mass_c * (x_c**2 + z_c**2)
        - sum(p[3] + p[0] * (p[1] ** 2 + p[2] ** 2) for p in parts)
    )
    if not j_c > 0.0:
        raise ValueError(
            f"{vehicle.source}: pitch_inertia_kg_m2 = {vehicle.J!r} is too small for the "
            f"unsprung masses at their axles (the axles alone need {vehicle.J - j_c:.6g} kg m^2); "
            "allowed: pitch_inertia_kg_m2 > that, or smaller unsprung_mass_kg"
        )
    return mass_c, x_c, z_c, j_c


def _axle_body(side: str, axle, x_m: float, cg_height_m: float, site: bool) -> str:
    """An axle welded to the chassis: its unsprung mass at the wheel centre (x_m ahead of the
    CG, wheel_radius_m above the road), a visual wheel, optionally a ``<side>_wheel_centre``
    site."""
    r = axle.wheel_radius_m
    inertial = ""
    if axle.unsprung_mass_kg > 0.0:
        ixx, iyy, izz = axle_inertia_kg_m2(axle.unsprung_mass_kg, r)
        inertial = (
            f'<inertial pos="0 0 0" mass="{_num(axle.unsprung_mass_kg)}" '
            f'diaginertia="{_num(ixx)} {_num(iyy)} {_num(izz)}"/>'
        )
    centre = f'<site name="{side}_wheel_centre" size="0.02"/>' if site else ""
    return f"""
        <body name="{side}_axle" pos="{_num(x_m)} 0 {_num(r - cg_height_m)}">
          {inertial}
          <geom name="{side}_wheel" type="cylinder" size="{_num(r)} {_num(0.25 * r)}"
                zaxis="0 1 0" rgba="0.15 0.15 0.15 1"/>{centre}
        </body>"""


def _chassis_body(v: Vehicle, sites: bool) -> str:
    """The chassis at the centre of gravity with its bounce and pitch joints and axles."""
    mass_c, x_c, z_c, j_c = _chassis_inertial(v)
    h = v.cg_height_m
    box_len = v.wheelbase_m + v.front.wheel_radius_m + v.rear.wheel_radius_m
    axles = _axle_body("front", v.front, v.a, h, sites) + _axle_body("rear", v.rear, -v.b, h, sites)
    return f"""
    <body name="chassis" pos="0 0 {_num(h)}">
      <joint name="bounce" type="slide" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 -1 0"/>
      <inertial pos="{_num(x_c)} 0 {_num(z_c)}" mass="{_num(mass_c)}"
                diaginertia="{_num(j_c)} {_num(j_c)} {_num(j_c)}"/>
      <geom name="chassis_box" type="box" size="{_num(box_len / 2)} 1 0.3"
            pos="{_num((v.a - v.b) / 2)} 0 0.3" rgba="0.9 0.6 0.1 1"/>{axles}
    </body>"""


def _fiala_chassis(v: Vehicle) -> str:
    """The Fiala mode's chassis: spinning wheels on hinges (axis +y: positive = rolling
    forward), each with the unsprung mass and the file's spin inertia, and the tyre plugin."""
    mass_c, x_c, z_c, j_c = _chassis_inertial(v, spinning=True)
    h = v.cg_height_m
    box_len = v.wheelbase_m + v.front.wheel_radius_m + v.rear.wheel_radius_m
    wheels = []
    for (side, axle, x), (mass, _, _, iyy) in zip(
        (("front", v.front, v.a), ("rear", v.rear, -v.b)), _wheel_parts(v, True), strict=True
    ):
        r = axle.wheel_radius_m
        # A disc's inertia about a diameter is half that about its axis (roll and yaw are not
        # degrees of freedom here; this only keeps MuJoCo's triangle inequality).
        wheels.append(
            f"""
        <body name="{side}_wheel" pos="{_num(x)} 0 {_num(r - h)}">
          <joint name="{side}_spin" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 0" mass="{_num(mass)}"
                    diaginertia="{_num(iyy / 2)} {_num(iyy)} {_num(iyy / 2)}"/>
          <geom name="{side}_wheel" type="cylinder" size="{_num(r)} {_num(0.25 * r)}"
                zaxis="0 1 0" rgba="0.15 0.15 0.15 1"/>
          <site name="{side}_wheel_centre" size="0.02"/>
        </body>"""
        )
    return f"""
      <body name="chassis" pos="0 0 {_num(h)}">
        <joint name="bounce" type="slide" axis="0 0 1"/>
        <joint name="pitch" type="hinge" axis="0 -1 0"/>
        <inertial pos="{_num(x_c)} 0 {_num(z_c)}" mass="{_num(mass_c)}"
                  diaginertia="{_num(j_c)} {_num(j_c)} {_num(j_c)}"/>
        <geom name="chassis_box" type="box" size="{_num(box_len / 2)} 1 0.3"
              pos="{_num((v.a - v.b) / 2)} 0 0.3" rgba="0.9 0.6 0.1 1"/>
        <plugin instance="tyres"/>{"".join(wheels)}
      </body>"""


def _fixed_tendon(name: str, coefs: dict[str, float]) -> str:
    joints = "".join(f'<joint joint="{j}" coef="{_num(c)}"/>' for j, c in coefs.items())
    return f'<fixed name="{name}">{joints}</fixed>'


def _tyre(side: str, transmission: str, bias0_n: float, k: float, c: float) -> str:
    """The unilateral tyre actuator: F = clamp(ctrl + bias0 - k L - c L', 0, cap)."""
    return (
        f'<general name="{side}_tyre" {transmission} gainprm="1" biastype="affine" '
        f'biasprm="{_num(bias0_n)} {_num(-k)} {_num(-c)}" ctrllimited="false" '
        f'forcelimited="true" forcerange="0 {_FORCE_CAP_N!r}"/>'
    )


def _check_args(timestep_s, integrator, gravity_m_s2, mode, drive) -> None:
    if not (math.isfinite(timestep_s) and timestep_s > 0.0):
        raise ValueError(f"timestep_s = {timestep_s!r} is out of range; allowed: > 0 s")
    if not isinstance(integrator, Integrator):
        raise TypeError(
            f"integrator = {integrator!r} is not an Integrator; allowed: "
            f"{', '.join(i.name for i in Integrator)}"
        )
    if not (math.isfinite(gravity_m_s2) and gravity_m_s2 > 0.0):
        raise ValueError(f"gravity_m_s2 = {gravity_m_s2!r} is out of range; allowed: > 0 m/s^2")
    if not isinstance(mode, Mode):
        raise TypeError(
            f"mode = {mode!r} is not a Mode; allowed: {', '.join(m.name for m in Mode)}"
        )
    if not isinstance(drive, DriveOptions):
        raise TypeError(f"drive = {drive!r} is not a DriveOptions")
    if mode is Mode.RIG and drive != DriveOptions():
        raise ValueError(
            f"drive = {drive!r} is not allowed with mode = Mode.RIG; allowed: the defaults"
        )
    if mode is Mode.DRIVE and not drive.fiala_defaults():
        raise ValueError(
            f"driven_axles, touch_only and drawbar_pull_n of drive = {drive!r} act in "
            "Mode.FIALA only; allowed with Mode.DRIVE: their defaults"
        )
    if mode is Mode.FIALA and not drive.drive_defaults():
        raise ValueError(
            f"wheel_radius, horizontal_forces and drive_at_ground of drive = {drive!r} are "
            "Mode.DRIVE switches (Mode.FIALA always uses the disc contact and exact geometry); "
            "allowed with Mode.FIALA: their defaults"
        )


def build_mjcf(
    vehicle: Vehicle,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    integrator: Integrator = DEFAULT_INTEGRATOR,
    gravity_m_s2: float = GRAVITY_M_S2,
    *,
    mode: Mode = Mode.RIG,
    drive: DriveOptions | None = None,
) -> str:
    """MJCF XML of the vehicle on unilateral tyres.

    Parameters
    ----------
    vehicle : Vehicle
    timestep_s : float
        MuJoCo time step [s], > 0.
    integrator : Integrator
    gravity_m_s2 : float
        Gravitational acceleration [m/s^2], > 0; also sets the static tyre loads.
    mode : Mode
        ``Mode.RIG`` (default), ``Mode.DRIVE`` or ``Mode.FIALA``.
    drive : DriveOptions, optional
        Switches of the drive and Fiala modes (default all off; must stay default for the
        rig; each mode refuses the other's switches).

    Returns
    -------
    str
        The model; ``qpos = 0`` is static equilibrium on a flat road at height 0 (drive: with
        the carriage at x = 0), element names as :func:`element_names`.
    """
    drive = DriveOptions() if drive is None else drive
    _check_args(timestep_s, integrator, gravity_m_s2, mode, drive)
    v = vehicle
    loads = static_axle_loads(v, gravity_m_s2)
    sides = (
        ("front", v.front, v.a, loads.front_n, v.k1, v.c1),
        ("rear", v.rear, -v.b, loads.rear_n, v.k2, v.c2),
    )
    if mode is Mode.FIALA:
        chassis = _fiala_chassis(v)
    else:
        chassis = _chassis_body(v, sites=mode is Mode.DRIVE)
    tendons, actuators, bodies, extension, size = [], [], [], "", ""
    for side, axle, x, load, k, c in sides:
        if mode is not Mode.RIG:
            bodies.append(
                f'<body name="{side}_contact" mocap="true" pos="{_num(x)} 0 0">'
                f'<site name="{side}_contact" size="0.02" rgba="0.8 0.1 0.1 1"/></body>'
            )
        if mode is Mode.FIALA:
            continue  # the tyres are the plugin's
        if mode is Mode.DRIVE and drive.horizontal_forces:
            site = f'site="{side}_wheel_centre" refsite="{side}_contact" gear="0 0 1 0 0 0"'
            actuators.append(_tyre(side, site, load + k * axle.wheel_radius_m, k, c))
        else:
            tendons.append(_fixed_tendon(f"{side}_tyre", {"bounce": 1.0, "pitch": x}))
            actuators.append(_tyre(side, f'tendon="{side}_tyre"', load, k, c))
    if mode is Mode.RIG:
        box_len = v.wheelbase_m + v.front.wheel_radius_m + v.rear.wheel_radius_m
        world = (
            f'<geom name="road" type="plane" size="{_num(2 * box_len)} 2 0.1" pos="0 0 0"\n'
            f'          rgba="0.5 0.5 0.45 1"/>{chassis}'
        )
    else:
        kd = v.m / SERVO_TIME_CONSTANT_S
        kp = v.m / (4.0 * SERVO_TIME_CONSTANT_S**2)
        if mode is Mode.FIALA and drive.driven_axles is not DrivenAxles.CG:
            # The target only: the plugin's controller drives the wheels (or nothing does).
            kp = kd = 0.0
        servo = (
            f'dyntype="integrator" gainprm="{_num(kp)}" biastype="affine" '
            f'biasprm="0 {_num(-kp)} {_num(-kd)}" ctrllimited="false"'
        )
        if mode is Mode.FIALA:
            from .tyre import PLUGIN_NAME, load_plugin, plugin_config

            load_plugin()
            config = plugin_config(v, drive, loads, userdata_adr=0)
            keys = "".join(f'<config key="{k}" value="{x}"/>' for k, x in config.items())
            extension = (
                f'<extension><plugin plugin="{PLUGIN_NAME}"><instance name="tyres">{keys}'
                "</instance></plugin></extension>"
            )
            size = '<size nuserdata="2"/>'
        if drive.drive_at_ground:
            tendons.append(_fixed_tendon("drive_point", {"drive": 1.0, "pitch": v.cg_height_m}))
            actuators.append(f'<general name="drive" tendon="drive_point" {servo}/>')
        else:
            actuators.append(f'<general name="drive" joint="drive" {servo}/>')
        if mode is Mode.FIALA:
            # The slip states (the plugin's activations); no force of its own.
            actuators.append('<plugin name="slip" instance="tyres" joint="front_spin" actdim="2"/>')
        # MuJoCo refuses a massless body with a joint: the carriage has a negligible mass.
        world = "\n    ".join(bodies) + (
            '\n    <body name="carriage" pos="0 0 0">'
            '\n      <joint name="drive" type="slide" axis="1 0 0"/>'
            '\n      <inertial pos="0 0 0" mass="1e-3" diaginertia="1e-6 1e-6 1e-6"/>'
            f"{chassis}\n    </body>"
        )
    sensors = "\n    ".join(
        f'<{s.element} name="{s.name}" {s.target}/>' for s in SENSORS if mode in s.modes
    )
    nl = "\n    "
    tendon_block = f"<tendon>\n    {nl.join(tendons)}\n  </tendon>" if tendons else ""
    suffix = "" if mode is Mode.RIG else f"_{mode.value}"
    return f"""<mujoco model="porpoise_{v.name}{suffix}">
  <!-- Generated by porpoise.models.build_mjcf from {v.source}; do not edit by hand. -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{_num(timestep_s)}" integrator="{integrator.value}"
          gravity="0 0 {_num(-gravity_m_s2)}">
    <!-- No contacts or constraints: the tyres are actuators (a third faster per step). -->
    <flag contact="disable" constraint="disable"/>
  </option>
  {size}
  {extension}
  <default>
    <geom contype="0" conaffinity="0" group="1"/>
  </default>
  <worldbody>
    {world}
  </worldbody>
  {tendon_block}
  <actuator>
    {nl.join(actuators)}
  </actuator>
  <sensor>
    {sensors}
  </sensor>
</mujoco>
"""


def build_model(
    vehicle: Vehicle,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    integrator: Integrator = DEFAULT_INTEGRATOR,
    gravity_m_s2: float = GRAVITY_M_S2,
    *,
    mode: Mode = Mode.RIG,
    drive: DriveOptions | None = None,
) -> mujoco.MjModel:
    """Compiled :class:`mujoco.MjModel` of :func:`build_mjcf` (same parameters)."""
    xml = build_mjcf(vehicle, timestep_s, integrator, gravity_m_s2, mode=mode, drive=drive)
    return mujoco.MjModel.from_xml_string(xml)


def tyre_gains(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """Tyre stiffness k [N/m] and damping c [N s/m], front and rear, read from the compiled
    actuators ``front_tyre`` and ``rear_tyre`` (bias ``[b0, -k, -c]``): the model is the one
    source of truth for what the road input must use."""
    bias = np.array([model.actuator(f"{side}_tyre").biasprm[:3] for side in _SIDES])
    return -bias[:, 1], -bias[:, 2]


def tyre_control(model: mujoco.MjModel, height_m, rate_m_s) -> np.ndarray:
    """Actuator controls that put the road under the tyres, ctrl = k x + c dx/dt [N].

    Parameters
    ----------
    model : mujoco.MjModel
        The vehicle (k and c are read from its tyre actuators, :func:`tyre_gains`).
    height_m, rate_m_s : (n, 2) ndarray
        Road height [m] and rate [m/s] under the front (column 0) and rear (column 1) wheel.

    Returns
    -------
    (n, 2) ndarray
        Controls of the actuators ``front_tyre`` and ``rear_tyre``.
    """
    k, c = tyre_gains(model)
    return np.asarray(height_m) * k + np.asarray(rate_m_s) * c
