"""The MuJoCo vehicle: an MJCF rigid body on two unilateral Kelvin-Voigt tyres.

The chassis is one body with a slide joint ``bounce`` (z, up) and a hinge ``pitch`` (axis
0 -1 0, so positive = nose-up with x forward) at the centre of gravity; ``qpos = 0`` is the
static equilibrium on a flat road. The tyres are *not* MuJoCo contacts (whose softness is
scaled by MuJoCo's own effective-mass estimate, not in N/m): each tyre is a fixed tendon
whose length is the small-angle contact-point displacement of the paper,
``L1 = z + a phi`` (``front_tyre``) and ``L2 = z - b phi`` (``rear_tyre``), driven by a
``general`` actuator with ``gainprm = 1``, affine bias ``[F_static, -k, -c]`` and
``forcerange = [0, large]``::

    F = clamp(ctrl + F_static - k L - c dL/dt, 0, large)

With the per-step control ``ctrl = k x(t) + c dx/dt(t)`` carrying the road height x and rate
at that axle (:func:`tyre_control`), this is exactly the unilateral tyre
``F = max(0, F_static + k (x - L) + c (dx/dt - dL/dt))``: the force is zero while the tyre
would pull (the wheel is off the road), and it lands again by itself.

Unsprung mass: an unsprung vehicle has its axles rigidly on the body, so each axle is a
named body welded to the chassis (no joint) at the axle position and wheel-centre height,
with the file's ``unsprung_mass_kg`` (a solid cylinder of the wheel radius and length equal
to the radius, axis along y). The chassis body's own mass, centre of mass and inertia are
reduced so that the totals are exactly the file's: mass m, centre of gravity at the joint
origin, pitch inertia J about it.

Default timestep and integrator, by measurement (2-core machine, 1 mm harmonic input,
steady-state sine fit against |T(jw)| A of eq. (5), time base of :mod:`sim.ride`; all six
bundled vehicles, 0.3-6 Hz, 2-15 m/s): semi-implicit ``Euler`` errs to first order in dt,
worst amplitude error 0.40 % at ``timestep_s = 1e-3`` (v1/v2 near 3 Hz; 0.28 % for base)
and 0.16 % at 5e-4, phase below 0.35 and 0.17 degrees (largest at the pitch resonance,
where the phase is steepest). ``RK4`` at 1 ms is below 0.01 % but costs 3.5 times as much
per simulated second (145 k against 470-600 k steps/s on one core); ``implicitfast`` errs
as much as Euler with the opposite sign. Euler's error is relative to each axle's own
response, so where the front and rear contributions nearly cancel it is large relative to
|T| (v1 at 10 m/s and 2.0 Hz: +2.2 % at 0.5 ms). Default: ``RK4`` at 1 ms, < 0.01 % and
0.002 degrees everywhere including those points, a 150 s ride in about 0.84 s (179 k
steps/s, 0.97 of a bare ``mj_step`` loop; benchmarks/bench_ride.py). See docs/mjcf_model.md.
"""

from __future__ import annotations

import math
from enum import Enum

import mujoco
import numpy as np

from .linear import static_axle_loads
from .vehicle import GRAVITY_M_S2, Vehicle

__all__ = [
    "DEFAULT_INTEGRATOR",
    "DEFAULT_TIMESTEP_S",
    "ELEMENT_NAMES",
    "Integrator",
    "axle_inertia_kg_m2",
    "build_mjcf",
    "build_model",
    "tyre_control",
]


class Integrator(Enum):
    """MuJoCo integrators offered for rides (value = MJCF ``option/@integrator``)."""

    EULER = "Euler"
    IMPLICITFAST = "implicitfast"
    RK4 = "RK4"


DEFAULT_TIMESTEP_S = 1e-3
DEFAULT_INTEGRATOR = Integrator.RK4

# Upper actuator force limit [N]: far above any tyre load, only there because MuJoCo's
# forcerange needs two finite numbers. Divergence is caught by sim.ride, not by this cap.
_FORCE_CAP_N = 1e12

#: Names of every element of the model, by MuJoCo object type (tested).
ELEMENT_NAMES = {
    "body": ("world", "chassis", "front_axle", "rear_axle"),
    "joint": ("bounce", "pitch"),
    "geom": ("road", "chassis_box", "front_wheel", "rear_wheel"),
    "tendon": ("front_tyre", "rear_tyre"),
    "actuator": ("front_tyre", "rear_tyre"),
    "sensor": (
        "bounce_m",
        "pitch_rad",
        "bounce_rate_m_s",
        "pitch_rate_rad_s",
        "chassis_angacc_rad_s2",
        "front_tyre_force_n",
        "rear_tyre_force_n",
    ),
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


def _chassis_inertial(vehicle: Vehicle):
    """Chassis-only mass [kg], CoM (x, z) [m] and pitch inertia about its CoM [kg m^2]."""
    parts = []
    for axle, x in ((vehicle.front, vehicle.a), (vehicle.rear, -vehicle.b)):
        z = axle.wheel_radius_m - vehicle.cg_height_m
        parts.append(
            (
                axle.unsprung_mass_kg,
                x,
                z,
                axle_inertia_kg_m2(axle.unsprung_mass_kg, axle.wheel_radius_m)[1],
            )
        )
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


def _axle_body(side: str, axle, x_m: float, cg_height_m: float, site: bool = False) -> str:
    """MJCF of an axle welded to the chassis: its unsprung mass at the wheel centre (x_m
    ahead of the CG, wheel_radius_m above the road), a visual wheel, and optionally a
    ``<side>_wheel_centre`` site. Shared by the rig and drive models."""
    r = axle.wheel_radius_m
    inertial = ""
    if axle.unsprung_mass_kg > 0.0:
        ixx, iyy, izz = axle_inertia_kg_m2(axle.unsprung_mass_kg, r)
        inertial = (
            f'<inertial pos="0 0 0" mass="{_num(axle.unsprung_mass_kg)}" '
            f'diaginertia="{_num(ixx)} {_num(iyy)} {_num(izz)}"/>'
        )
    centre = f'\n          <site name="{side}_wheel_centre" size="0.02"/>' if site else ""
    return f"""
        <body name="{side}_axle" pos="{_num(x_m)} 0 {_num(r - cg_height_m)}">
          {inertial}
          <geom name="{side}_wheel" type="cylinder" size="{_num(r)} {_num(0.25 * r)}"
                zaxis="0 1 0" rgba="0.15 0.15 0.15 1"/>{centre}
        </body>"""


def build_mjcf(
    vehicle: Vehicle,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    integrator: Integrator = DEFAULT_INTEGRATOR,
    gravity_m_s2: float = GRAVITY_M_S2,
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

    Returns
    -------
    str
        The model; ``qpos = 0`` is static equilibrium, element names as in
        :data:`ELEMENT_NAMES`.
    """
    if not (math.isfinite(timestep_s) and timestep_s > 0.0):
        raise ValueError(f"timestep_s = {timestep_s!r} is out of range; allowed: > 0 s")
    if not isinstance(integrator, Integrator):
        raise TypeError(
            f"integrator = {integrator!r} is not an Integrator; allowed: "
            f"{', '.join(i.name for i in Integrator)}"
        )
    if not (math.isfinite(gravity_m_s2) and gravity_m_s2 > 0.0):
        raise ValueError(f"gravity_m_s2 = {gravity_m_s2!r} is out of range; allowed: > 0 m/s^2")
    v = vehicle
    loads = static_axle_loads(v, gravity_m_s2)
    mass_c, x_c, z_c, j_c = _chassis_inertial(v)
    h = v.cg_height_m
    box_len = v.wheelbase_m + v.front.wheel_radius_m + v.rear.wheel_radius_m

    axles = _axle_body("front", v.front, v.a, h) + _axle_body("rear", v.rear, -v.b, h)
    tyre = []
    for side, load, k, c in (
        ("front", loads.front_n, v.k1, v.c1),
        ("rear", loads.rear_n, v.k2, v.c2),
    ):
        tyre.append(
            f'    <general name="{side}_tyre" tendon="{side}_tyre" gainprm="1" '
            f'biastype="affine" biasprm="{_num(load)} {_num(-k)} {_num(-c)}" ctrllimited="false" '
            f'forcelimited="true" forcerange="0 {_FORCE_CAP_N!r}"/>'
        )
    tyres = "\n".join(tyre)
    return f"""<mujoco model="porpoise_{v.name}">
  <!-- Generated by models.mjcf.build_mjcf from {v.source}; do not edit by hand. -->
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{_num(timestep_s)}" integrator="{integrator.value}"
          gravity="0 0 {_num(-gravity_m_s2)}">
    <!-- No contacts or constraints: the tyres are actuators (a third faster per step). -->
    <flag contact="disable" constraint="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" group="1"/>
  </default>
  <worldbody>
    <geom name="road" type="plane" size="{_num(2 * box_len)} 2 0.1" pos="0 0 0"
          rgba="0.5 0.5 0.45 1"/>
    <body name="chassis" pos="0 0 {_num(h)}">
      <joint name="bounce" type="slide" axis="0 0 1"/>
      <joint name="pitch" type="hinge" axis="0 -1 0"/>
      <inertial pos="{_num(x_c)} 0 {_num(z_c)}" mass="{_num(mass_c)}"
                diaginertia="{_num(j_c)} {_num(j_c)} {_num(j_c)}"/>
      <geom name="chassis_box" type="box" size="{_num(box_len / 2)} 1 0.3"
            pos="{_num((v.a - v.b) / 2)} 0 0.3" rgba="0.9 0.6 0.1 1"/>{axles}
    </body>
  </worldbody>
  <tendon>
    <fixed name="front_tyre">
      <joint joint="bounce" coef="1"/>
      <joint joint="pitch" coef="{_num(v.a)}"/>
    </fixed>
    <fixed name="rear_tyre">
      <joint joint="bounce" coef="1"/>
      <joint joint="pitch" coef="{_num(-v.b)}"/>
    </fixed>
  </tendon>
  <actuator>
{tyres}
  </actuator>
  <sensor>
    <jointpos name="bounce_m" joint="bounce"/>
    <jointpos name="pitch_rad" joint="pitch"/>
    <jointvel name="bounce_rate_m_s" joint="bounce"/>
    <jointvel name="pitch_rate_rad_s" joint="pitch"/>
    <frameangacc name="chassis_angacc_rad_s2" objtype="body" objname="chassis"/>
    <actuatorfrc name="front_tyre_force_n" actuator="front_tyre"/>
    <actuatorfrc name="rear_tyre_force_n" actuator="rear_tyre"/>
  </sensor>
</mujoco>
"""


def build_model(
    vehicle: Vehicle,
    timestep_s: float = DEFAULT_TIMESTEP_S,
    integrator: Integrator = DEFAULT_INTEGRATOR,
    gravity_m_s2: float = GRAVITY_M_S2,
) -> mujoco.MjModel:
    """Compiled :class:`mujoco.MjModel` of :func:`build_mjcf` (same parameters)."""
    return mujoco.MjModel.from_xml_string(build_mjcf(vehicle, timestep_s, integrator, gravity_m_s2))


def tyre_control(vehicle: Vehicle, height_m, rate_m_s):
    """Actuator controls that put the road under the tyres, ctrl = k x + c dx/dt [N].

    Parameters
    ----------
    vehicle : Vehicle
    height_m, rate_m_s : (n, 2) ndarray
        Road height [m] and rate [m/s] under the front (column 0) and rear (column 1) wheel.

    Returns
    -------
    (n, 2) ndarray
        Controls of the actuators ``front_tyre`` and ``rear_tyre`` (model actuator order).
    """
    k = np.array([vehicle.k1, vehicle.k2])
    c = np.array([vehicle.c1, vehicle.c2])
    return np.asarray(height_m) * k + np.asarray(rate_m_s) * c
