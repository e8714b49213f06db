"""Running a campaign's rides into its results store, resumably, with progress and timing.

Post-processing (amplitude fits, band RMS, the report) is done afterwards by
:mod:`postproc` from the stored records, so changing post-processing options never re-runs a
ride; a ride runs again only when something that determines it changes (its key).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

from .campaign import CampaignConfig, Case
from .executor import CaseFailure, run_cases
from .store import ResultsStore, code_version

__all__ = ["CampaignRun", "run_campaign", "simulate_case"]

# Fold finished case files into results.h5 at most this often [s] (and at the end).
_CONSOLIDATE_EVERY_S = 15.0


def simulate_case(case: Case) -> dict:
    """Run one case's ride; return what the store keeps of it.

    Returns
    -------
    dict with keys ``attrs`` (dict of scalars and JSON-able values), ``series`` (dict of
    arrays), ``units`` (dict of str), ``wall_s`` (float, wall time of the ride).
    """
    from .ride import RideConfig, run_ride

    t0 = time.perf_counter()
    config = RideConfig(
        vehicle=case.vehicle,
        road=case.road(),
        speed_m_s=case.speed_m_s,
        duration_s=case.duration_s,
        output_rate_hz=case.output_rate_hz,
        timestep_s=case.timestep_s,
        integrator=case.integrator,
        stats_start_s=case.settle_s,
        start_distance_m=case.start_distance_m,
        mode=case.mode,
        drive=case.drive,
    )
    result = run_ride(config)
    wall = time.perf_counter() - t0
    attrs = {
        "label": case.label,
        "kind": case.kind.value,
        "config": case.to_attrs(),
        "ride": config.to_attrs(),
        "code_version": code_version(),
        "wall_s": wall,
        "speed_m_s": case.speed_m_s,
        "input_frequency_hz": case.input_frequency_hz,
        "amplitude_m": case.amplitude_m,
        "settle_s": case.settle_s,
        "seed": case.seed,
        "vehicle": case.vehicle.name,
        "liftoff": result.liftoff.to_attrs(),
    }
    return {"attrs": attrs, "series": result.datasets(), "units": result.units(), "wall_s": wall}


@dataclass
class CampaignRun:
    """What :func:`run_campaign` did.

    Attributes
    ----------
    n_cases, n_skipped, n_run : int
        All cases, those already in the store, those run now.
    failures : list of (Case, str)
    wall_s : float
        Wall time of the whole run [s].
    case_wall_s : list of float
        Wall time of each ride run now [s] (in the worker).
    """

    n_cases: int
    n_skipped: int
    n_run: int = 0
    failures: list = field(default_factory=list)
    wall_s: float = 0.0
    case_wall_s: list = field(default_factory=list)

    @property
    def parallel_speedup(self) -> float:
        """Sum of ride wall times over the run's wall time (1 for a serial run)."""
        return sum(self.case_wall_s) / self.wall_s if self.wall_s > 0 else float("nan")


def run_campaign(
    config: CampaignConfig,
    store: ResultsStore,
    *,
    workers: int = 1,
    client=None,
    progress: bool = True,
    fn=simulate_case,
) -> CampaignRun:
    """Run every case of ``config`` that ``store`` does not hold yet.

    Finished cases are written to the store one by one as they arrive, so killing the run
    loses only the cases in flight; rerunning skips everything already stored.
    """
    cases = config.cases()
    keys = [c.key for c in cases]
    finished = store.finished_keys()
    todo = [c for c, k in zip(cases, keys, strict=True) if k not in finished]
    run = CampaignRun(n_cases=len(cases), n_skipped=len(cases) - len(todo))
    t0 = time.perf_counter()
    bar = None
    if progress and todo:
        from tqdm import tqdm

        bar = tqdm(
            total=sum(c.duration_s for c in todo),
            unit="sim-s",
            file=sys.stderr,
            desc=f"{config.name}: {len(todo)} rides",
            dynamic_ncols=True,
            bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} sim-s [{elapsed}<{remaining}]",
        )
    last_consolidate = [time.perf_counter()]
    keep = set(keys)

    def on_done(i: int, out: dict) -> None:
        case = todo[i]
        store.write_case(case.key, out["attrs"], out["series"], out["units"])
        run.n_run += 1
        run.case_wall_s.append(out["wall_s"])
        if bar is not None:
            bar.update(case.duration_s)
        if time.perf_counter() - last_consolidate[0] > _CONSOLIDATE_EVERY_S:
            store.consolidate(config.to_attrs(), keep_keys=keep)
            last_consolidate[0] = time.perf_counter()

    try:
        failures: list[CaseFailure] = run_cases(fn, todo, on_done, workers=workers, client=client)
    finally:
        if bar is not None:
            bar.close()
        store.consolidate(config.to_attrs(), keep_keys=keep)
    run.failures = [(todo[f.index], f.error) for f in failures]
    run.wall_s = time.perf_counter() - t0
    return run
