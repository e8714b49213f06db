"""What the vehicle is.

Vehicle parameter sets (TOML files, :mod:`models.vehicle`), the linear 2-DOF spectral
transmittance of the paper (:mod:`models.linear`).

- :func:`load_vehicle`, :class:`Vehicle`, :class:`Axle`, :func:`bundled_vehicle_names`
- :mod:`models.linear`: :func:`~models.linear.transmittance` T(jw) = phi/x1 (eq. 5), the
  single-axle transfer functions (eqs. 1-2), bounce response, natural modes, static axle
  loads, coupling coefficient s (eq. 7).
"""

from . import linear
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
    "Vehicle",
    "VehicleFileError",
    "bundled_vehicle_names",
    "linear",
    "load_vehicle",
]
