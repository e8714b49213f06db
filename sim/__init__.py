"""What happens: time-domain rides of the MuJoCo vehicle and batch campaigns.

- :class:`RideConfig` -> :func:`run_ride` / :func:`run_rides` (one engine for every
  :class:`~porpoise.models.Mode`, batched native rollouts of many vehicles per model,
  :data:`VEHICLES_PER_MODEL`) -> :class:`RideResult` (series at
  the output rate, :data:`DATASET_UNITS`) with :class:`LiftOffStats` (step rate);
  :class:`RideDivergedError` for runs that diverge.
- :func:`write_ride`, :func:`read_ride` -> :class:`RideFile`: one ride in HDF5
  (docs/ride_hdf5.md); :func:`code_version`, recorded in every file.
- :func:`load_campaign` -> :class:`CampaignConfig` (TOML, validated) -> :class:`Case` list,
  each keyed by a hash of what determines it; :func:`run_campaign` runs them into a
  crash-safe :class:`ResultsStore` on local workers or a Dask cluster
  (:func:`connect_scheduler`).
"""

from .campaign import (
    Branch,
    CampaignConfig,
    CampaignConfigError,
    Case,
    CaseKind,
    HarmonicSpec,
    PostprocSpec,
    RandomSpec,
    Sweep,
    bundled_campaign_names,
    campaign_path,
    default_campaign_path,
    load_campaign,
    parse_campaign,
)
from .campaign_run import (
    CampaignRun,
    campaign_keys,
    onset_results,
    run_campaign,
    simulate_case,
    simulate_task,
)
from .divergence import RideDivergedError
from .executor import SchedulerError, check_scheduler_address, connect_scheduler, default_workers
from .liftoff import LiftOffStats
from .onset import OnsetResult, OnsetSpec, OnsetStatus
from .ride import (
    COMMON_DATASETS,
    DATASET_UNITS,
    DEFAULT_OUTPUT_RATE_HZ,
    VEHICLES_PER_MODEL,
    RideConfig,
    RideResult,
    run_ride,
    run_rides,
)
from .ride_io import RideFile, read_ride, write_ride
from .store import ResultsStore
from .version import code_version

__all__ = [
    "COMMON_DATASETS",
    "Branch",
    "Sweep",
    "DATASET_UNITS",
    "DEFAULT_OUTPUT_RATE_HZ",
    "CampaignConfig",
    "CampaignConfigError",
    "CampaignRun",
    "Case",
    "CaseKind",
    "HarmonicSpec",
    "LiftOffStats",
    "OnsetResult",
    "OnsetSpec",
    "OnsetStatus",
    "PostprocSpec",
    "RandomSpec",
    "ResultsStore",
    "RideConfig",
    "RideDivergedError",
    "RideFile",
    "RideResult",
    "VEHICLES_PER_MODEL",
    "SchedulerError",
    "bundled_campaign_names",
    "campaign_path",
    "check_scheduler_address",
    "code_version",
    "connect_scheduler",
    "default_campaign_path",
    "default_workers",
    "load_campaign",
    "onset_results",
    "parse_campaign",
    "read_ride",
    "run_campaign",
    "run_ride",
    "run_rides",
    "simulate_case",
    "simulate_task",
    "write_ride",
    "campaign_keys",
]
