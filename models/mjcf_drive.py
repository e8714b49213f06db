"""The MuJoCo vehicle in drive mode: it travels forward over the road as height fields.

Topology (names in :data:`DRIVE_ELEMENT_NAMES`)::

    world
      front_road, rear_road        hfield geoms, one per axle (each wheel sees its own surface)
      carriage  [drive: slide x]   massless; the speed servo acts here (or at the ground point)
        chassis [bounce: slide z, pitch: hinge -y] at the centre of gravity, as in models.mjcf
          front_axle, rear_axle    the file's unsprung masses, welded (exact m and J totals)
        front_shoe, rear_shoe      contact shoes on vertical slides (see below)

Tyre. A rigid disc or sphere on a sampled height field chatters: it touches several prisms
with tilted normals and the contact force jumps as contacts appear and vanish. Here the tyre is
split in two: a *contact shoe* (a heavy body on the carriage, :data:`SHOE_MASS_KG`, with a
sphere of :data:`SHOE_RADIUS_M`) rests on the road by a stiff, frictionless MuJoCo contact, and the
tyre's spring and damper in physical units act between shoe and chassis as the rig mode's
actuator (``general``, affine bias ``[F_static, -k, -c]``, force clamped to compression) on a
tendon whose length is the tyre deflection. The recorded tyre force is that actuator's force:
it depends only on the shoe's position and rate, so contact chatter of the light shoe does not
reach it. The shoe is pushed onto the road by the tyre force and by gravity only; when the
tyre force is zero the chassis rises off the shoe (lift-off) and lands again on it by itself.

Wheel radius. With ``DriveOptions.wheel_radius`` the height field under each shoe is not the
road but the rigid-disc envelope of the road for that wheel's radius (the centre path of a
disc rolling on the profile, minus R; :func:`roads.envelope.disc_envelope`), so the point
shoe moves as the lowest point of a rolling disc and the contact normal is the disc's
(normal of the offset curve = normal at the disc's contact point).

Horizontal forces (longitudinal tyre force on a sloped road): NOT available. The shoes are
children of the massless carriage at x = a, -b and slide vertically, and the tendon is the
rig's ``z + a phi - z_shoe``, so the longitudinal component of the contact force goes only into
the speed servo and the chassis sees exactly the rig mode's small-angle forces. Two attempts to
let it act at the contact point (shoe on the chassis; shoe with its own x slide tied to
``h phi`` by a tendon equality) failed by measurement: the margin contacts of the sphere with
the edges of neighbouring prisms give longitudinal forces of up to 80 kN against the true
F slope of about 100 N (docs/drive_mode.md). ``DriveOptions(horizontal_forces=True)`` raises.

Drive. A ``velocity`` actuator (gain ``kv``, time constant :data:`SERVO_TIME_CONSTANT_S` on
the vehicle's mass) holds the speed V. With ``DriveOptions.drive_at_ground`` it acts on the
tendon ``x + h phi`` (the longitudinal position of the point h below the centre of gravity,
the road), so the drive force acts at the ground and pitches the vehicle by F h; otherwise on
the carriage's x (at the centre of gravity, no moment).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from .linear import static_axle_loads
from .mjcf import (
    _FORCE_CAP_N,
    DEFAULT_INTEGRATOR,
    DEFAULT_TIMESTEP_S,
    Integrator,
    _chassis_inertial,
    _num,
    axle_inertia_kg_m2,
)
from .vehicle import GRAVITY_M_S2, Vehicle

__all__ = [
    "DRIVE_ELEMENT_NAMES",
    "CONTACT_MARGIN_M",
    "SERVO_TIME_CONSTANT_S",
    "SHOE_MASS_KG",
    "SHOE_RADIUS_M",
    "DriveOptions",
    "HeightProfile",
    "build_drive_mjcf",
    "build_drive_model",
]

#: Mass of each contact shoe [kg], below the tyre spring, in addition to the file's m. It rides
#: on the massless carriage, so in contact it does not load the chassis (the contact carries
#: its weight); heavy, so that a step without contact under the full tyre load moves it only
#: F dt^2 / m (0.07 mm), not through the surface. 5 kg chattered (tyre force spikes 5-20x).
SHOE_MASS_KG = 200.0
#: Radius of the shoe's contact sphere [m]. MuJoCo's sphere-prism distance saturates at -radius
#: once the centre is below the surface (measured), so the sphere must be larger than any
#: penetration; its own disc envelope is taken off the wheel radius (Minkowski sums of discs).
SHOE_RADIUS_M = 0.01
#: Contact margin [m]: the height fields are lowered by it and the contact acts from this far
#: above, so a shoe that loses the road for a step under the full tyre load is caught softly
#: instead of falling through.
CONTACT_MARGIN_M = 0.005
#: Time constant of the speed servo on the vehicle mass, kv = m / tau [s].
SERVO_TIME_CONSTANT_S = 0.01
# Shoe-road contact: hard (impedance 0.99) and critically damped at the smallest time constant
# MuJoCo allows (2 steps); its compliance is far below the tyre's (measured in docs/drive_mode.md).
_CONTACT_SOLIMP = "0.99 0.99 0.001 0.5 2"
_HFIELD_WIDTH_M = 1.0  # half-width in y; the surface does not vary across it
_HFIELD_BASE_M = 0.1

DRIVE_ELEMENT_NAMES = {
    "body": ("world", "carriage", "chassis", "front_axle", "rear_axle", "front_shoe", "rear_shoe"),
    "joint": ("drive", "bounce", "pitch", "front_shoe_z", "rear_shoe_z"),
    "geom": (
        "front_road",
        "rear_road",
        "chassis_box",
        "front_wheel",
        "rear_wheel",
        "front_shoe",
        "rear_shoe",
    ),
    "site": ("front_contact", "rear_contact"),
    "tendon": ("front_tyre", "rear_tyre"),
    "actuator": ("front_tyre", "rear_tyre", "drive"),
    "pair": ("front_contact", "rear_contact"),
    "hfield": ("front_road", "rear_road"),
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
        "front_contact_pos_m",
        "rear_contact_pos_m",
        "front_contact_force_n",
        "rear_contact_force_n",
    ),
}


@dataclass(frozen=True)
class DriveOptions:
    """Switches of the drive mode; all off reduces it to the rig mode's physics.

    Parameters
    ----------
    wheel_radius : bool
        Each wheel follows the rigid-disc envelope of the road for its wheel_radius_m (else a
        point follower of the road itself).
    horizontal_forces : bool
        Must be False: the longitudinal component of the tyre force acting at the contact
        points is not implemented (see the module docstring); it goes into the speed servo.
    drive_at_ground : bool
        The force that holds the speed acts at the road, cg_height_m below the centre of
        gravity (else at the centre of gravity).
    spacing_m : float
        Height-field sample spacing [m], > 0 (linear interpolation between samples).
    """

    wheel_radius: bool = False
    horizontal_forces: bool = False
    drive_at_ground: bool = False
    spacing_m: float = 0.005

    def __post_init__(self) -> None:
        for name in ("wheel_radius", "horizontal_forces", "drive_at_ground"):
            if not isinstance(getattr(self, name), bool):
                raise TypeError(f"{name} = {getattr(self, name)!r} is not a bool")
        if self.horizontal_forces:
            raise ValueError(
                "horizontal_forces = True is not implemented (the height-field contact gives "
                "spurious longitudinal forces, docs/drive_mode.md); allowed: False"
            )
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


@dataclass(frozen=True)
class HeightProfile:
    """Surface heights on a regular grid along x, as a height field holds them.

    Parameters
    ----------
    x0_m : float
        World x of the first sample [m].
    spacing_m : float
        Sample spacing [m], > 0.
    height_m : (n,) ndarray
        Heights [m], n >= 2.
    """

    x0_m: float
    spacing_m: float
    height_m: np.ndarray

    def __post_init__(self) -> None:
        h = np.asarray(self.height_m, dtype=float)
        if h.ndim != 1 or h.size < 2 or not np.all(np.isfinite(h)):
            raise ValueError("height_m must be a finite (n,) array with n >= 2")
        if not self.spacing_m > 0.0:
            raise ValueError(f"spacing_m = {self.spacing_m!r} is out of range; allowed: > 0 m")

    def at(self, x_m) -> np.ndarray:
        """Height [m] at world x (linear interpolation, as MuJoCo's triangles)."""
        xs = self.x0_m + self.spacing_m * np.arange(len(self.height_m))
        return np.interp(x_m, xs, self.height_m)


def _hfield_layout(p: HeightProfile):
    h = np.asarray(p.height_m, dtype=float)
    lo, hi = float(h.min()), float(h.max())
    elev = hi - lo if hi > lo else 1e-6
    half = 0.5 * p.spacing_m * (h.size - 1)
    return h.size, half, elev, p.x0_m + half, lo


def build_drive_mjcf(
    vehicle: Vehicle,
    options: DriveOptions,
    front: HeightProfile,
    rear: HeightProfile,
    speed_m_s: float,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    integrator: Integrator = DEFAULT_INTEGRATOR,
    gravity_m_s2: float = GRAVITY_M_S2,
) -> str:
    """MJCF XML of the vehicle in drive mode (height-field data are filled by
    :func:`build_drive_model`).

    Parameters
    ----------
    vehicle : Vehicle
    options : DriveOptions
    front, rear : HeightProfile
        Surfaces under the front and rear shoe (road or disc envelope).
    speed_m_s : float
        Speed V [m/s] > 0 (sets only the servo's operating point; ctrl is the target speed).
    timestep_s, integrator, gravity_m_s2 : as :func:`models.mjcf.build_mjcf`.
    """
    if not isinstance(options, DriveOptions):
        raise TypeError(f"options = {options!r} is not a DriveOptions")
    if not (math.isfinite(timestep_s) and timestep_s > 0.0):
        raise ValueError(f"timestep_s = {timestep_s!r} is out of range; allowed: > 0 s")
    if not isinstance(integrator, Integrator):
        raise TypeError(f"integrator = {integrator!r} is not an Integrator")
    if not (math.isfinite(speed_m_s) and speed_m_s > 0.0):
        raise ValueError(f"speed_m_s = {speed_m_s!r} is out of range; allowed: > 0 m/s")
    v = vehicle
    h = v.cg_height_m
    loads = static_axle_loads(v, gravity_m_s2)
    mass_c, x_c, z_c, j_c = _chassis_inertial(v)
    box_len = v.wheelbase_m + v.front.wheel_radius_m + v.rear.wheel_radius_m
    kv = v.m / SERVO_TIME_CONSTANT_S
    rs = SHOE_RADIUS_M
    i_shoe = 0.4 * SHOE_MASS_KG * rs * rs

    def axle_body(side: str, axle, x: float) -> str:
        r = axle.wheel_radius_m
        inertial = ""
        if axle.unsprung_mass_kg > 0.0:
            ixx, iyy, izz = axle_inertia_kg_m2(axle.unsprung_mass_kg, r)
            inertial = (
                f'<inertial pos="0 0 0" mass="{_num(axle.unsprung_mass_kg)}" '
                f'diaginertia="{_num(ixx)} {_num(iyy)} {_num(izz)}"/>'
            )
        return f"""
        <body name="{side}_axle" pos="{_num(x)} 0 {_num(r - h)}">
          {inertial}
          <geom name="{side}_wheel" type="cylinder" size="{_num(r)} {_num(0.25 * r)}"
                zaxis="0 1 0" rgba="0.15 0.15 0.15 1"/>
        </body>"""

    def shoe_body(side: str, x: float) -> str:
        return f"""
      <body name="{side}_shoe" pos="{_num(x)} 0 0">
        <joint name="{side}_shoe_z" type="slide" axis="0 0 1"/>
        <inertial pos="0 0 {_num(rs)}" mass="{_num(SHOE_MASS_KG)}"
                  diaginertia="{_num(i_shoe)} {_num(i_shoe)} {_num(i_shoe)}"/>
        <geom name="{side}_shoe" type="sphere" size="{_num(rs)}" pos="0 0 {_num(rs)}"
              rgba="0.8 0.1 0.1 1"/>
        <site name="{side}_contact" pos="0 0 0" size="0.01"/>
      </body>"""

    shoes = shoe_body("front", v.a) + shoe_body("rear", -v.b)
    # Tyre deflection as in the rig, with the road height replaced by the shoe's z.
    tendons = {
        side: f'<joint joint="bounce" coef="1"/><joint joint="pitch" coef="{_num(arm)}"/>'
        f'<joint joint="{side}_shoe_z" coef="-1"/>'
        for side, arm in (("front", v.a), ("rear", -v.b))
    }
    extra_tendons = []
    assets, roads, pairs = [], [], []
    for side, prof in (("front", front), ("rear", rear)):
        n, half, elev, xc, lo = _hfield_layout(prof)
        assets.append(
            f'<hfield name="{side}_road" nrow="2" ncol="{n}" '
            f'size="{_num(half)} {_num(_HFIELD_WIDTH_M)} {_num(elev)} {_num(_HFIELD_BASE_M)}"/>'
        )
        roads.append(
            f'<geom name="{side}_road" type="hfield" hfield="{side}_road" '
            f'pos="{_num(xc)} 0 {_num(lo - CONTACT_MARGIN_M)}" rgba="0.5 0.5 0.45 1"/>'
        )
        pairs.append(
            f'<pair name="{side}_contact" geom1="{side}_road" geom2="{side}_shoe" condim="1" '
            f'margin="{_num(CONTACT_MARGIN_M)}" solref="{_num(2.0 * timestep_s)} 1" '
            f'solimp="{_CONTACT_SOLIMP}"/>'
        )
    tyre = []
    for side, load, k, c in (
        ("front", loads.front_n, v.k1, v.c1),
        ("rear", loads.rear_n, v.k2, v.c2),
    ):
        tyre.append(
            f'<general name="{side}_tyre" tendon="{side}_tyre" gainprm="1" '
            f'biastype="affine" biasprm="{_num(load)} {_num(-k)} {_num(-c)}" ctrllimited="false" '
            f'forcelimited="true" forcerange="0 {_FORCE_CAP_N!r}"/>'
        )
    if options.drive_at_ground:
        extra_tendons.append(
            f'<fixed name="drive_point"><joint joint="drive" coef="1"/>'
            f'<joint joint="pitch" coef="{_num(h)}"/></fixed>'
        )
        drive = f'<velocity name="drive" tendon="drive_point" kv="{_num(kv)}"/>'
    else:
        drive = f'<velocity name="drive" joint="drive" kv="{_num(kv)}"/>'
    nl = "\n    "
    return f"""<mujoco model="porpoise_{v.name}_drive">
  <!-- Generated by models.mjcf_drive.build_drive_mjcf from {v.source}; do not edit by hand. -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{_num(timestep_s)}" integrator="{integrator.value}"
          gravity="0 0 {_num(-gravity_m_s2)}"/>
  <default>
    <geom contype="0" conaffinity="0" group="1"/>
  </default>
  <asset>
    {nl.join(assets)}
  </asset>
  <worldbody>
    {nl.join(roads)}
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
        axle_body("front", v.front, v.a)
    }{axle_body("rear", v.rear, -v.b)}
      </body>{shoes}
    </body>
  </worldbody>
  <contact>
    {nl.join(pairs)}
  </contact>
  <tendon>
    <fixed name="front_tyre">{tendons["front"]}</fixed>
    <fixed name="rear_tyre">{tendons["rear"]}</fixed>
    {nl.join(extra_tendons)}
  </tendon>
  <actuator>
    {nl.join(tyre)}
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
    <framepos name="front_contact_pos_m" objtype="site" objname="front_contact"/>
    <framepos name="rear_contact_pos_m" objtype="site" objname="rear_contact"/>
    <contact name="front_contact_force_n" geom1="front_road" geom2="front_shoe"
             data="force" reduce="netforce"/>
    <contact name="rear_contact_force_n" geom1="rear_road" geom2="rear_shoe"
             data="force" reduce="netforce"/>
  </sensor>
</mujoco>
"""


def build_drive_model(
    vehicle: Vehicle,
    options: DriveOptions,
    front: HeightProfile,
    rear: HeightProfile,
    speed_m_s: float,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    integrator: Integrator = DEFAULT_INTEGRATOR,
    gravity_m_s2: float = GRAVITY_M_S2,
) -> mujoco.MjModel:
    """Compiled drive-mode model with both height fields filled (same parameters as
    :func:`build_drive_mjcf`)."""
    xml = build_drive_mjcf(
        vehicle, options, front, rear, speed_m_s, timestep_s, integrator, gravity_m_s2
    )
    model = mujoco.MjModel.from_xml_string(xml)
    for side, prof in (("front", front), ("rear", rear)):
        hid = model.hfield(f"{side}_road").id
        n, _, elev, _, lo = _hfield_layout(prof)
        # MuJoCo wants the data normalised to [0, 1] of the field's elevation (not done for data
        # set after compiling); both rows equal, the surface does not vary across the road.
        z = (np.asarray(prof.height_m, dtype=float) - lo) / elev
        adr = model.hfield_adr[hid]
        model.hfield_data[adr : adr + 2 * n] = np.concatenate([z, z]).astype(np.float32)
    return model
