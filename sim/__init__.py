"""What happens: time-domain rides of the MuJoCo vehicle and batch campaigns.

- :class:`RideConfig` -> :func:`run_ride` / :func:`run_rides` (one engine for every
  :class:`~porpoise.models.Mode`, batched native rollouts of many vehicles per model,
  :data:`VEHICLES_PER_MODEL`) -> :class:`RideResult` (series at
  the output rate, :data:`DATASET_UNITS`) with :class:`LiftOffStats` (step rate);
  :class:`RideDivergedError` for runs that diverge (its :class:`DivergenceCause`);
  :func:`step_check` (-> :class:`StepCheck`) and :func:`setting_warnings` judge the time step
  against the vehicle before a ride (:class:`SettingWarning`); :class:`SteadyStop` ends a
  harmonic ride at steady state (its :class:`StopRecord` in ``RideResult.stop``).
- :func:`write_ride`, :func:`read_ride` -> :class:`RideFile`: one ride in HDF5
  (docs/ride_hdf5.md); :func:`code_version`, recorded in every file.
- :func:`load_campaign` -> :class:`CampaignConfig` (TOML, validated) -> :class:`Case` list,
  each keyed by a hash of what determines it; :func:`run_campaign` runs them, in groups
  of one batched rollout each (:func:`group_tasks`, :func:`simulate_group`; one case:
  :func:`simulate_case`, :func:`simulate_task`), into a
  crash-safe :class:`ResultsStore` on local workers or a Dask cluster
  (:func:`connect_scheduler`). Its faults, each a clear error that keeps every stored case:
  :class:`FolderBusyError` (another run holds the folder), :class:`OtherCampaignError`,
  :class:`StoreFullError` (a full disk), :class:`SchedulerLostError`; :class:`StoreWarning`
  names a case file moved aside.
- Before the first ride: :func:`check_campaign` (run by every :class:`CampaignConfig`: safe
  names, a studiable set of vehicles (:func:`vehicle_set_problem`, which the linear and
  sensitivity scripts run too), a stable step, inputs below the output Nyquist frequency),
  :func:`campaign_warnings` (questionable settings) and :func:`estimate_budget` ->
  :class:`Budget` against :data:`BUDGET_LIMITS` (:class:`BudgetError`).
- :func:`keep_freed_memory`: an entry point's allocator setting that spares a campaign's
  processes the page faults of memory they freed (sim/runtime.py).
"""

from .budget import LIMITS as BUDGET_LIMITS
from .budget import Budget, BudgetError, count_cases, estimate_budget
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
    DISK_FULL_ERRNOS,
    CampaignRun,
    OtherCampaignError,
    StoreFullError,
    campaign_keys,
    group_tasks,
    onset_results,
    run_campaign,
    simulate_case,
    simulate_group,
    simulate_task,
)
from .divergence import DivergenceCause, RideDivergedError
from .executor import (
    RunStopped,
    SchedulerError,
    SchedulerLostError,
    check_scheduler_address,
    connect_scheduler,
    default_workers,
    request_stop,
    stop_requested,
)
from .folder_lock import FolderBusyError
from .liftoff import LiftOffStats
from .onset import ONSET_BRACKET, OnsetResult, OnsetSpec, OnsetStatus
from .preflight import campaign_warnings, check_campaign, vehicle_set_problem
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
from .runtime import keep_freed_memory
from .steady_stop import SteadyStop, StopRecord
from .stepping import SettingWarning, StepCheck, setting_warnings, step_check
from .store import ResultsStore, StoreWarning
from .version import code_version

__all__ = [
    "COMMON_DATASETS",
    "keep_freed_memory",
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
    "ONSET_BRACKET",
    "OnsetResult",
    "OnsetSpec",
    "OnsetStatus",
    "PostprocSpec",
    "RandomSpec",
    "ResultsStore",
    "RideConfig",
    "RideDivergedError",
    "DivergenceCause",
    "SettingWarning",
    "SteadyStop",
    "StopRecord",
    "StepCheck",
    "setting_warnings",
    "step_check",
    "RideFile",
    "RideResult",
    "VEHICLES_PER_MODEL",
    "SchedulerError",
    "SchedulerLostError",
    "RunStopped",
    "request_stop",
    "stop_requested",
    "FolderBusyError",
    "OtherCampaignError",
    "StoreFullError",
    "StoreWarning",
    "BUDGET_LIMITS",
    "Budget",
    "BudgetError",
    "DISK_FULL_ERRNOS",
    "campaign_warnings",
    "check_campaign",
    "vehicle_set_problem",
    "count_cases",
    "estimate_budget",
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
    "group_tasks",
    "simulate_case",
    "simulate_group",
    "simulate_task",
    "write_ride",
    "campaign_keys",
]
