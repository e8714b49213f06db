"""What happens: time-domain rides of the MuJoCo vehicle and batch campaigns.

- :class:`RideConfig` -> :func:`run_ride` / :func:`run_rides` (batched native rollouts) ->
  :class:`RideResult` (series at the output rate) with :class:`LiftOffStats` (step rate);
  :class:`RideDivergedError` for runs that diverge.
- :func:`write_ride`, :func:`read_ride` -> :class:`RideFile`: one ride in HDF5
  (docs/ride_hdf5.md).
- :func:`load_campaign` -> :class:`CampaignConfig` (TOML, validated) -> :class:`Case` list,
  each keyed by a hash of what determines it; :func:`run_campaign` runs them into a
  crash-safe :class:`ResultsStore` on local workers or a Dask cluster
  (:func:`connect_scheduler`). :class:`PostprocSpec`: the campaign's post-processing
  options; :data:`DEFAULT_OUTPUT_RATE_HZ`: the rides' default output rate;
  :func:`code_version`: the version recorded with every result.
"""

from .campaign import (
    CampaignConfig,
    CampaignConfigError,
    Case,
    CaseKind,
    PostprocSpec,
    load_campaign,
)
from .campaign_run import CampaignRun, run_campaign
from .executor import SchedulerError, connect_scheduler
from .ride import (
    DATASET_UNITS,
    DEFAULT_OUTPUT_RATE_HZ,
    LiftOffStats,
    RideConfig,
    RideDivergedError,
    RideResult,
    run_ride,
    run_rides,
)
from .ride_io import RideFile, read_ride, write_ride
from .store import ResultsStore
from .version import code_version

__all__ = [
    "DATASET_UNITS",
    "CampaignConfig",
    "CampaignConfigError",
    "CampaignRun",
    "Case",
    "CaseKind",
    "ResultsStore",
    "SchedulerError",
    "connect_scheduler",
    "load_campaign",
    "run_campaign",
    "LiftOffStats",
    "RideConfig",
    "RideDivergedError",
    "RideFile",
    "RideResult",
    "read_ride",
    "run_ride",
    "run_rides",
    "write_ride",
    "DEFAULT_OUTPUT_RATE_HZ",
    "PostprocSpec",
    "code_version",
]
