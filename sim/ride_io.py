"""Ride files: one ride in HDF5, plain arrays with units plus JSON metadata (no pickles).

Layout (documented in docs/ride_hdf5.md)::

    /t_s               (n,)    float64   attrs: units = "s"
    /bounce_m          (n,)    float64   attrs: units = "m"
    /pitch_rad         (n,)    float64   attrs: units = "rad"
    /pitch_rate_rad_s  (n,)    float64   attrs: units = "rad/s"
    /pitch_acc_rad_s2  (n,)    float64   attrs: units = "rad/s^2"
    /road_m            (n, 2)  float64   attrs: units = "m", columns = "front,rear"
    /tyre_force_n      (n, 2)  float64   attrs: units = "N", columns = "front,rear"
    /in_contact        (n, 2)  bool      attrs: units = "1", columns = "front,rear"
    drive mode also:   /position_m, /speed_m_s, /drive_force_n, /drive_height_m (n,) and
                       /surface_m, /contact_x_m, /tyre_fx_n (n, 2); units as
                       porpoise.sim.DATASET_UNITS
    file attrs: format = "porpoise-ride", format_version = 1, config (JSON of
    RideConfig.to_attrs()), liftoff (JSON of LiftOffStats.to_attrs()), code_version,
    mujoco_version, plus the scalars speed_m_s, duration_s, output_rate_hz, timestep_s,
    integrator, vehicle_name, road_kind for quick filtering.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import h5py
import mujoco
import numpy as np

from .ride import RideResult
from .version import code_version

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "RideFile", "code_version", "read_ride", "write_ride"]

FORMAT_NAME = "porpoise-ride"
FORMAT_VERSION = 1
_TWO_COLUMNS = (
    "road_m",
    "tyre_force_n",
    "in_contact",
    "surface_m",
    "contact_x_m",
    "tyre_fx_n",
    "tyre_slip",
    "wheel_torque_n_m",
    "wheel_spin_rad_s",
    "rolling_moment_n_m",
)


@dataclass(frozen=True)
class RideFile:
    """What a ride file holds.

    Attributes
    ----------
    datasets : dict of str to ndarray
        Arrays by name, shapes and units as in the module docstring.
    units : dict of str to str
    config : dict
        The ride configuration as written (:meth:`sim.ride.RideConfig.to_attrs`).
    liftoff : dict
        Step-rate lift-off statistics (:meth:`sim.ride.LiftOffStats.to_attrs`).
    code_version, mujoco_version : str
    """

    datasets: dict
    units: dict
    config: dict
    liftoff: dict
    code_version: str
    mujoco_version: str


def write_ride(path, result: RideResult) -> Path:
    """Write ``result`` to the HDF5 file ``path`` (overwritten); returns the path."""
    path = Path(path)
    config = result.config.to_attrs()
    with h5py.File(path, "w") as f:
        f.attrs["format"] = FORMAT_NAME
        f.attrs["format_version"] = FORMAT_VERSION
        f.attrs["config"] = json.dumps(config, sort_keys=True)
        f.attrs["liftoff"] = json.dumps(result.liftoff.to_attrs(), sort_keys=True)
        f.attrs["code_version"] = code_version()
        f.attrs["mujoco_version"] = mujoco.__version__
        for key in ("speed_m_s", "duration_s", "output_rate_hz", "timestep_s", "integrator"):
            f.attrs[key] = config[key]
        f.attrs["vehicle_name"] = config["vehicle"]["name"]
        f.attrs["road_kind"] = str(config["road"].get("kind", type(result.config.road).__name__))
        units = result.units()
        for name, data in result.datasets().items():
            ds = f.create_dataset(name, data=np.asarray(data))
            ds.attrs["units"] = units[name]
            if name in _TWO_COLUMNS:
                ds.attrs["columns"] = "front,rear"
    return path


def read_ride(path) -> RideFile:
    """Read a file written by :func:`write_ride`.

    Raises
    ------
    ValueError
        If the file is not a porpoise ride file of a known format version.
    """
    path = Path(path)
    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != FORMAT_NAME:
            raise ValueError(
                f"{path}: not a {FORMAT_NAME} file (format = {f.attrs.get('format')!r})"
            )
        version = int(f.attrs["format_version"])
        if version != FORMAT_VERSION:
            raise ValueError(
                f"{path}: format_version = {version} is not supported; allowed: {FORMAT_VERSION}"
            )
        datasets = {name: f[name][()] for name in f}
        units = {name: str(f[name].attrs["units"]) for name in f}
        return RideFile(
            datasets=datasets,
            units=units,
            config=json.loads(f.attrs["config"]),
            liftoff=json.loads(f.attrs["liftoff"]),
            code_version=str(f.attrs["code_version"]),
            mujoco_version=str(f.attrs["mujoco_version"]),
        )
