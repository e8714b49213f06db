"""What happens: time-domain rides of the MuJoCo vehicle and batch campaigns.

- :class:`RideConfig` -> :func:`run_ride` / :func:`run_rides` (batched native rollouts) ->
  :class:`RideResult` (series at the output rate) with :class:`LiftOffStats` (step rate);
  :class:`RideDivergedError` for runs that diverge.
- :func:`write_ride`, :func:`read_ride` -> :class:`RideFile`: one ride in HDF5
  (docs/ride_hdf5.md).
"""

from .ride import (
    DATASET_UNITS,
    LiftOffStats,
    RideConfig,
    RideDivergedError,
    RideResult,
    run_ride,
    run_rides,
)
from .ride_io import RideFile, read_ride, write_ride

__all__ = [
    "DATASET_UNITS",
    "LiftOffStats",
    "RideConfig",
    "RideDivergedError",
    "RideFile",
    "RideResult",
    "read_ride",
    "run_ride",
    "run_rides",
    "write_ride",
]
