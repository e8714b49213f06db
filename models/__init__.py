"""What the vehicle is.

Vehicle parameter sets (TOML files, :mod:`models.vehicle`), the linear 2-DOF spectral
transmittance of the paper (:mod:`models.linear`).

- :func:`load_vehicle`, :class:`Vehicle`, :class:`Axle`, :func:`bundled_vehicle_names`
- :mod:`models.linear`: :func:`~models.linear.transmittance` T(jw) = phi/x1 (eq. 5), the
  single-axle transfer functions (eqs. 1-2), bounce response, natural modes, static axle
  loads, coupling coefficient s (eq. 7); re-exported here: :func:`transmittance`,
  :func:`tyre_force_transmittance`, :func:`modes` -> :class:`Modes`,
  :func:`static_axle_loads` -> :class:`AxleLoads`, :func:`coupling_coefficient`,
  :func:`slowest_time_constant_s`.
- :mod:`models.mjcf`: the MuJoCo vehicle, :func:`build_mjcf` (MJCF text) and
  :func:`build_model` (``mujoco.MjModel``): rigid body on unilateral Kelvin-Voigt tyres
  (tendon + affine actuator), exact mass and inertia with unsprung axles;
  :class:`Integrator`, :func:`~models.mjcf.tyre_control`.
- :mod:`models.nonlinear`: independent scipy reference of the same 2-DOF equations with
  tyres that leave the road, :func:`simulate_nonlinear` -> :class:`NonlinearRide`.
"""

from . import linear, mjcf, nonlinear
from .linear import (
    AxleLoads,
    Modes,
    coupling_coefficient,
    modes,
    slowest_time_constant_s,
    static_axle_loads,
    transmittance,
    tyre_force_transmittance,
)
from .mjcf import Integrator, build_mjcf, build_model
from .nonlinear import NonlinearRide, simulate_nonlinear
from .vehicle import (
    GRAVITY_M_S2,
    Axle,
    Vehicle,
    VehicleFileError,
    bundled_vehicle_names,
    load_vehicle,
)

__all__ = [
    "GRAVITY_M_S2",
    "Axle",
    "Integrator",
    "NonlinearRide",
    "Vehicle",
    "VehicleFileError",
    "build_mjcf",
    "build_model",
    "bundled_vehicle_names",
    "linear",
    "load_vehicle",
    "mjcf",
    "nonlinear",
    "simulate_nonlinear",
    "AxleLoads",
    "Modes",
    "coupling_coefficient",
    "modes",
    "slowest_time_constant_s",
    "static_axle_loads",
    "transmittance",
    "tyre_force_transmittance",
]
