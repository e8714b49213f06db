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
      chassis [drive: slide x, bounce, pitch]   as in the rig, travelling along x; sites
                                    front/rear_wheel_centre; the speed servo acts on x (or at
                                    the ground point)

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
acts on the chassis's x (force at the centre of gravity), or with
``DriveOptions.drive_at_ground`` on the fixed tendon ``x + h phi``, the point cg_height_m below
the centre of gravity.

Unsprung mass (rig and drive): an unsprung vehicle has its axles rigidly on the body, so the
chassis is one rigid body with the file's totals, mass m at the joint origin and pitch inertia
J (the axles' ``unsprung_mass_kg`` is inside them); the wheels are visual geoms and the wheel
centres sites of that body. One body per vehicle is also what makes a step cheap: three bodies
(welded axle bodies) cost 1.6 times as much per vehicle-step. The Fiala mode's wheels spin, so
there they are bodies of their own (:func:`build_mjcf`).

Many vehicles in one model (:func:`build_mjcf_batch`): the same per-vehicle elements, names
prefixed ``v0_``, ``v1_``, ...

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
    "batch_prefix",
    "build_mjcf",
    "build_mjcf_batch",
    "build_model",
    "build_model_batch",
    "element_names",
    "sensor_column",
    "sensor_columns",
    "state_column",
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

    @property
    def is_joint(self) -> bool:
        """A copy of a joint's position or velocity (``jointpos``, ``jointvel``): the state
        holds the same number (:func:`state_column`)."""
        return self.element in ("jointpos", "jointvel")

    @property
    def joint(self) -> str:
        """The joint of a joint sensor (its ``joint="..."`` target)."""
        return self.target.split('"')[1]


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
    # Not in the rig: its pitch acceleration is (a F1 - b F2) / J exactly (sim.ride), and this
    # sensor alone costs a fifth of the rig's step (mj_rnePostConstraint in every RK4 stage).
    Sensor(
        "chassis_angacc_rad_s2",
        "frameangacc",
        'objtype="body" objname="chassis"',
        "rad/s^2",
        _TRAVEL,
    ),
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


def state_column(model: mujoco.MjModel, name: str) -> int:
    """Column of ``model``'s full physics state (``mjSTATE_FULLPHYSICS``: time, qpos, qvel,
    ...) holding what the joint sensor ``name`` of :data:`SENSORS` records: its joint's qpos
    (``jointpos``) or qvel (``jointvel``), the same number to the bit. The state of a step's
    start is what its sensors see (rollout's state row i is the state after step i)."""
    sensor = next((s for s in SENSORS if s.name == name and s.is_joint), None)
    if sensor is None:
        joints = [s.name for s in SENSORS if s.is_joint]
        raise KeyError(f"{name!r} is not a joint sensor; allowed: {', '.join(joints)}")
    joint = model.joint(sensor.joint)
    if sensor.element == "jointpos":
        return 1 + int(joint.qposadr[0])
    return 1 + model.nq + int(joint.dofadr[0])


def sensor_columns(model: mujoco.MjModel) -> dict[str, int]:
    """Every :func:`sensor_column` of ``model``: name -> column of its sensordata (looked up
    once: a name lookup in the compiled model costs tens of microseconds)."""
    from .tyre import SENSOR_COLUMNS

    out = {model.sensor(i).name: int(model.sensor_adr[i]) for i in range(model.nsensor)}
    if "tyres" in out:
        out |= {c: out["tyres"] + j for j, (c, _) in enumerate(SENSOR_COLUMNS)}
    return out


def sensor_column(model: mujoco.MjModel, name: str) -> int:
    """Column of ``model``'s sensordata holding the quantity ``name``: a sensor of
    :data:`SENSORS`, or in the Fiala mode a column of the tyre plugin's sensor. A model built
    with ``joint_sensors=False`` (what the rides step) has no joint sensor: KeyError; their
    numbers are in its state (:func:`state_column`)."""
    columns = sensor_columns(model)
    if name not in columns:
        raise KeyError(f"{name!r} is not recorded by this model; allowed: {', '.join(columns)}")
    return columns[name]


def element_names(
    mode: Mode = Mode.RIG,
    drive: DriveOptions | None = None,
    *,
    visual: bool = True,
    joint_sensors: bool = True,
) -> dict:
    """Names of every element of the model, by MuJoCo object type, in model order (with
    ``visual=False``, no geoms; with ``joint_sensors=False``, no joint sensors:
    :func:`build_mjcf`)."""
    names = _element_names(mode, drive or DriveOptions())
    if not visual:
        names["geom"] = ()
    if not joint_sensors:
        joint = {s.name for s in SENSORS if s.is_joint}
        names["sensor"] = tuple(n for n in names["sensor"] if n not in joint)
    return names


def _element_names(mode: Mode, drive: DriveOptions) -> dict:
    sensors = tuple(s.name for s in SENSORS if mode in s.modes)
    if mode is Mode.FIALA:
        return {
            "body": (
                "world",
                "front_contact",
                "rear_contact",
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
            "body": ("world", "chassis"),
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
            "chassis",
        ),
        "joint": ("drive", "bounce", "pitch"),
        "geom": ("chassis_box", "front_wheel", "rear_wheel"),
        "site": ("front_contact", "rear_contact", "front_wheel_centre", "rear_wheel_centre"),
        "tendon": tendons + (("drive_point",) if drive.drive_at_ground else ()),
        "actuator": ("front_tyre", "rear_tyre", "drive"),
        "sensor": sensors,
    }


def _num(x: float) -> str:
    return repr(float(x))


def _wheel_parts(vehicle: Vehicle) -> list[tuple[float, float, float, float]]:
    """(mass [kg], x [m], z [m], own Iyy [kg m^2]) of each spinning wheel relative to the CG
    (the Fiala mode): the unsprung mass (at least :data:`_WHEEL_TOKEN_KG`, so MuJoCo accepts a
    moving body) and the file's spin inertia."""
    parts = []
    for axle, x in ((vehicle.front, vehicle.a), (vehicle.rear, -vehicle.b)):
        z = axle.wheel_radius_m - vehicle.cg_height_m
        mass = max(axle.unsprung_mass_kg, _WHEEL_TOKEN_KG)
        parts.append((mass, x, z, axle.wheel_inertia_kg_m2))
    return parts


def _chassis_inertial(vehicle: Vehicle):
    """The Fiala chassis' own mass [kg], CoM (x, z) [m] and pitch inertia about its CoM
    [kg m^2]: the file's totals less the spinning wheels'."""
    parts = _wheel_parts(vehicle)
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
            f"wheels at their axles (they alone need {vehicle.J - j_c:.6g} kg m^2 in the Fiala "
            "model); allowed: pitch_inertia_kg_m2 > that, or smaller unsprung_mass_kg or "
            "wheel_inertia_kg_m2"
        )
    return mass_c, x_c, z_c, j_c


def _axle_geoms(
    side: str, axle, x_m: float, cg_height_m: float, site: bool, p: str = "", visual: bool = True
) -> str:
    """An axle of the rigid vehicle: its wheel (visual, with ``visual``) at the wheel centre,
    x_m ahead of the CG and wheel_radius_m above the road, optionally a
    ``<side>_wheel_centre`` site there. The axle is part of the chassis body (the unsprung
    mass is inside the file's m and J)."""
    r = axle.wheel_radius_m
    pos = f"{_num(x_m)} 0 {_num(r - cg_height_m)}"
    centre = ""
    if site:
        centre = f'\n      <site name="{p}{side}_wheel_centre" pos="{pos}" size="0.02"/>'
    if not visual:
        return centre
    return f"""
      <geom name="{p}{side}_wheel" type="cylinder" size="{_num(r)} {_num(0.25 * r)}" pos="{pos}"
            zaxis="0 1 0" rgba="0.15 0.15 0.15 1"/>{centre}"""


def _travel_joint(p: str) -> str:
    """The travelling modes' slide along the road (the speed servo's joint ``drive``), the
    chassis's first joint: the vehicle's x, then its bounce and pitch about the moved origin
    (MuJoCo composes a body's joints in order). A carriage body of its own for it, as this
    model first had, cost 5 % of a Fiala vehicle-step (benchmarks/bench_ride.py)."""
    return f'\n      <joint name="{p}drive" type="slide" axis="1 0 0"/>'


def _chassis_body(
    v: Vehicle, sites: bool, p: str = "", travel: bool = False, visual: bool = True
) -> str:
    """The chassis at the centre of gravity with its bounce and pitch joints (after the
    travelling slide with ``travel``): one rigid body of the file's mass m and pitch inertia J
    (axles and all)."""
    h = v.cg_height_m
    axles = _axle_geoms("front", v.front, v.a, h, sites, p, visual) + _axle_geoms(
        "rear", v.rear, -v.b, h, sites, p, visual
    )
    box = _box(v, p, visual, "      ")
    return f"""
    <body name="{p}chassis" pos="0 0 {_num(h)}">{_travel_joint(p) if travel else ""}
      <joint name="{p}bounce" type="slide" axis="0 0 1"/>
      <joint name="{p}pitch" type="hinge" axis="0 -1 0"/>
      <inertial pos="0 0 0" mass="{_num(v.m)}"
                diaginertia="{_num(v.J)} {_num(v.J)} {_num(v.J)}"/>{box}{axles}
    </body>"""


def _box(v: Vehicle, p: str, visual: bool, indent: str) -> str:
    """The chassis's box (visual only; nothing without ``visual``)."""
    if not visual:
        return ""
    box_len = v.wheelbase_m + v.front.wheel_radius_m + v.rear.wheel_radius_m
    return f"""
{indent}<geom name="{p}chassis_box" type="box" size="{_num(box_len / 2)} 1 0.3"
{indent}      pos="{_num((v.a - v.b) / 2)} 0 0.3" rgba="0.9 0.6 0.1 1"/>"""


def _fiala_chassis(v: Vehicle, p: str = "", visual: bool = True) -> str:
    """The Fiala mode's chassis: spinning wheels on hinges (axis +y: positive = rolling
    forward), each with the unsprung mass and the file's spin inertia, and the tyre plugin."""
    mass_c, x_c, z_c, j_c = _chassis_inertial(v)
    h = v.cg_height_m
    wheels = []
    for (side, axle, x), (mass, _, _, iyy) in zip(
        (("front", v.front, v.a), ("rear", v.rear, -v.b)), _wheel_parts(v), strict=True
    ):
        r = axle.wheel_radius_m
        geom = ""
        if visual:
            geom = f"""
          <geom name="{p}{side}_wheel" type="cylinder" size="{_num(r)} {_num(0.25 * r)}"
                zaxis="0 1 0" rgba="0.15 0.15 0.15 1"/>"""
        # A disc's inertia about a diameter is half that about its axis (roll and yaw are not
        # degrees of freedom here; this only keeps MuJoCo's triangle inequality).
        wheels.append(
            f"""
        <body name="{p}{side}_wheel" pos="{_num(x)} 0 {_num(r - h)}">
          <joint name="{p}{side}_spin" type="hinge" axis="0 1 0"/>
          <inertial pos="0 0 0" mass="{_num(mass)}"
                    diaginertia="{_num(iyy / 2)} {_num(iyy)} {_num(iyy / 2)}"/>{geom}
          <site name="{p}{side}_wheel_centre" size="0.02"/>
        </body>"""
        )
    box = _box(v, p, visual, "        ")
    return f"""
      <body name="{p}chassis" pos="0 0 {_num(h)}">{_travel_joint(p)}
        <joint name="{p}bounce" type="slide" axis="0 0 1"/>
        <joint name="{p}pitch" type="hinge" axis="0 -1 0"/>
        <inertial pos="{_num(x_c)} 0 {_num(z_c)}" mass="{_num(mass_c)}"
                  diaginertia="{_num(j_c)} {_num(j_c)} {_num(j_c)}"/>{box}
        <plugin instance="{p}tyres"/>{"".join(wheels)}
      </body>"""


def _fixed_tendon(name: str, coefs: dict[str, float], p: str = "") -> str:
    joints = "".join(f'<joint joint="{p}{j}" coef="{_num(c)}"/>' for j, c in coefs.items())
    return f'<fixed name="{p}{name}">{joints}</fixed>'


def _tyre(side: str, transmission: str, bias0_n: float, k: float, c: float, p: str = "") -> str:
    """The unilateral tyre actuator: F = clamp(ctrl + bias0 - k L - c L', 0, cap)."""
    return (
        f'<general name="{p}{side}_tyre" {transmission} gainprm="1" biastype="affine" '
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


def _prefixed(target: str, p: str) -> str:
    """A sensor's target attributes with the vehicle's name prefix on the element names."""
    if not p:
        return target
    out = []
    for part in target.split(" "):
        key, _, value = part.partition("=")
        out.append(part if key == "objtype" else f'{key}="{p}{value.strip(chr(34))}"')
    return " ".join(out)


@dataclass(frozen=True)
class _Parts:
    """One vehicle's MJCF fragments (its names carry the prefix)."""

    world: str
    tendons: list
    actuators: list
    sensors: list
    plugin: str
    nuserdata: int


def _vehicle_parts(
    v: Vehicle,
    mode,
    drive,
    gravity_m_s2,
    p: str,
    userdata_adr: int,
    visual: bool,
    joint_sensors: bool = True,
) -> _Parts:
    loads = static_axle_loads(v, gravity_m_s2)
    sides = (
        ("front", v.front, v.a, loads.front_n, v.k1, v.c1),
        ("rear", v.rear, -v.b, loads.rear_n, v.k2, v.c2),
    )
    if mode is Mode.FIALA:
        chassis = _fiala_chassis(v, p, visual)
    else:
        chassis = _chassis_body(
            v, sites=mode is Mode.DRIVE, p=p, travel=mode is Mode.DRIVE, visual=visual
        )
    tendons, actuators, bodies, plugin, nuserdata = [], [], [], "", 0
    for side, axle, x, load, k, c in sides:
        if mode is not Mode.RIG:
            bodies.append(
                f'<body name="{p}{side}_contact" mocap="true" pos="{_num(x)} 0 0">'
                f'<site name="{p}{side}_contact" size="0.02" rgba="0.8 0.1 0.1 1"/></body>'
            )
        if mode is Mode.FIALA:
            continue  # the tyres are the plugin's
        if mode is Mode.DRIVE and drive.horizontal_forces:
            site = f'site="{p}{side}_wheel_centre" refsite="{p}{side}_contact" gear="0 0 1 0 0 0"'
            actuators.append(_tyre(side, site, load + k * axle.wheel_radius_m, k, c, p))
        else:
            tendons.append(_fixed_tendon(f"{side}_tyre", {"bounce": 1.0, "pitch": x}, p))
            actuators.append(_tyre(side, f'tendon="{p}{side}_tyre"', load, k, c, p))
    if mode is Mode.RIG:
        world = chassis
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
            from .tyre import plugin_config

            config = plugin_config(v, drive, loads, userdata_adr=userdata_adr, prefix=p)
            keys = "".join(f'<config key="{k}" value="{x}"/>' for k, x in config.items())
            plugin = f'<instance name="{p}tyres">{keys}</instance>'
            nuserdata = 2
        if drive.drive_at_ground:
            tendons.append(_fixed_tendon("drive_point", {"drive": 1.0, "pitch": v.cg_height_m}, p))
            actuators.append(f'<general name="{p}drive" tendon="{p}drive_point" {servo}/>')
        else:
            actuators.append(f'<general name="{p}drive" joint="{p}drive" {servo}/>')
        if mode is Mode.FIALA:
            # The slip states (the plugin's activations); no force of its own.
            actuators.append(
                f'<plugin name="{p}slip" instance="{p}tyres" joint="{p}front_spin" actdim="2"/>'
            )
        world = "\n    ".join(bodies) + chassis
    sensors = [
        f'<{s.element} name="{p}{s.name}" {_prefixed(s.target, p)}/>'
        for s in SENSORS
        if mode in s.modes and (joint_sensors or not s.is_joint)
    ]
    return _Parts(world, tendons, actuators, sensors, plugin, nuserdata)


def batch_prefix(index: int) -> str:
    """Name prefix of vehicle ``index`` in a model of several (:func:`build_mjcf_batch`)."""
    return f"v{index}_"


def build_mjcf(
    vehicle: Vehicle,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    integrator: Integrator = DEFAULT_INTEGRATOR,
    gravity_m_s2: float = GRAVITY_M_S2,
    *,
    mode: Mode = Mode.RIG,
    drive: DriveOptions | None = None,
    visual: bool = True,
    joint_sensors: bool = True,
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
    visual : bool
        With the geoms that only show the vehicle (road plane, chassis box, wheels; True) or
        without (what the rides step: MuJoCo places every geom at every stage of a step, 13 %
        of a batched rig step). Nothing else differs: the geoms have no contacts and no mass
        (``inertiafromgeom="false"``), so a ride is the same to the bit with or without them.
    joint_sensors : bool
        With the sensors that copy a joint's position or velocity (:attr:`Sensor.is_joint`:
        bounce, pitch, their rates, travel, wheel spins; True) or without (what the rides
        step: the state holds the same numbers, :func:`state_column`, and these sensors
        cost 4-5 % of a batched rig or Fiala step).

    Returns
    -------
    str
        The model; ``qpos = 0`` is static equilibrium on a flat road at height 0 (travelling modes:
        with the chassis at x = 0), element names as :func:`element_names`.
    """
    physics = (timestep_s, integrator, gravity_m_s2, mode, drive)
    return _assemble([vehicle], [""], *physics, vehicle.name, visual, joint_sensors)


def build_mjcf_batch(
    vehicles,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    integrator: Integrator = DEFAULT_INTEGRATOR,
    gravity_m_s2: float = GRAVITY_M_S2,
    *,
    mode: Mode = Mode.RIG,
    drive: DriveOptions | None = None,
    visual: bool = True,
    joint_sensors: bool = True,
) -> str:
    """MJCF XML of several independent vehicles in one model (one native step moves them all).

    Vehicle i is :func:`build_mjcf`'s model with every element name prefixed by
    :func:`batch_prefix` ``(i)`` (``v0_chassis``, ``v1_front_tyre``, ...); nothing couples
    them (no contacts, no shared element), so each moves as in its own model. Its elements
    are contiguous and in that model's order: every part of the state, the controls and the
    sensors of the batch is the vehicles' own parts one after another
    (:class:`porpoise.sim.ride` packs and unpacks them that way, and checks it). Parameters as
    :func:`build_mjcf`; ``vehicles`` may differ in their parameters, not in mode or options.
    """
    vehicles = list(vehicles)
    if not vehicles:
        raise ValueError("vehicles is empty; allowed: one or more porpoise.models.Vehicle")
    prefixes = [batch_prefix(i) for i in range(len(vehicles))]
    name = f"batch_{len(vehicles)}_{vehicles[0].name}"
    physics = (timestep_s, integrator, gravity_m_s2, mode, drive)
    return _assemble(vehicles, prefixes, *physics, name, visual, joint_sensors)


# MuJoCo's passive forces (joint and tendon springs and dampers, gravity compensation, fluid
# forces, passive plugins) are all off in the modes that have none (rig and drive: the tyres
# and the servo are actuators). mj_passive then skips its loops: 7 % of a batched rig step.
# Not in the Fiala mode, whose tyre plugin computes its forces as passive forces.
_NO_PASSIVE = ' spring="disable" damper="disable"'


def _assemble(
    vehicles,
    prefixes,
    timestep_s,
    integrator,
    gravity_m_s2,
    mode,
    drive,
    name,
    visual,
    joint_sensors=True,
) -> str:
    drive = DriveOptions() if drive is None else drive
    _check_args(timestep_s, integrator, gravity_m_s2, mode, drive)
    parts, userdata = [], 0
    for v, p in zip(vehicles, prefixes, strict=True):
        parts.append(
            _vehicle_parts(v, mode, drive, gravity_m_s2, p, userdata, visual, joint_sensors)
        )
        userdata += parts[-1].nuserdata
    extension = size = ""
    if mode is Mode.FIALA:
        from .tyre import PLUGIN_NAME, load_plugin

        load_plugin()
        instances = "".join(q.plugin for q in parts)
        extension = f'<extension><plugin plugin="{PLUGIN_NAME}">{instances}</plugin></extension>'
        size = f'<size nuserdata="{userdata}"/>'
    world = "".join(q.world for q in parts)
    if mode is Mode.RIG and visual:
        v = vehicles[0]
        box_len = v.wheelbase_m + v.front.wheel_radius_m + v.rear.wheel_radius_m
        world = (
            f'<geom name="road" type="plane" size="{_num(2 * box_len)} 2 0.1" pos="0 0 0"\n'
            f'          rgba="0.5 0.5 0.45 1"/>{world}'
        )
    nl = "\n    "
    tendons = [t for q in parts for t in q.tendons]
    actuators = [a for q in parts for a in q.actuators]
    sensors = [x for q in parts for x in q.sensors]
    tendon_block = f"<tendon>\n    {nl.join(tendons)}\n  </tendon>" if tendons else ""
    suffix = "" if mode is Mode.RIG else f"_{mode.value}"
    sources = sorted({v.source for v in vehicles}, key=str)
    return f"""<mujoco model="porpoise_{name}{suffix}">
  <!-- Generated by porpoise.models from {", ".join(map(str, sources))}; do not edit. -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{_num(timestep_s)}" integrator="{integrator.value}"
          gravity="0 0 {_num(-gravity_m_s2)}">
    <!-- No contacts or constraints: the tyres are actuators (a third faster per step). -->
    <flag contact="disable" constraint="disable"{"" if mode is Mode.FIALA else _NO_PASSIVE}/>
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
    {nl.join(sensors)}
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
    visual: bool = True,
    joint_sensors: bool = True,
) -> mujoco.MjModel:
    """Compiled :class:`mujoco.MjModel` of :func:`build_mjcf` (same parameters)."""
    options = {"mode": mode, "drive": drive, "visual": visual, "joint_sensors": joint_sensors}
    xml = build_mjcf(vehicle, timestep_s, integrator, gravity_m_s2, **options)
    return mujoco.MjModel.from_xml_string(xml)


def build_model_batch(
    vehicles,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    integrator: Integrator = DEFAULT_INTEGRATOR,
    gravity_m_s2: float = GRAVITY_M_S2,
    *,
    mode: Mode = Mode.RIG,
    drive: DriveOptions | None = None,
    visual: bool = True,
    joint_sensors: bool = True,
) -> mujoco.MjModel:
    """Compiled :class:`mujoco.MjModel` of :func:`build_mjcf_batch` (same parameters)."""
    options = {"mode": mode, "drive": drive, "visual": visual, "joint_sensors": joint_sensors}
    xml = build_mjcf_batch(vehicles, timestep_s, integrator, gravity_m_s2, **options)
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
