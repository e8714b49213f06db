"""Running a campaign's rides into its results store, resumably, with progress and timing.

Post-processing (amplitude fits, band RMS, the report) is done afterwards by
:mod:`porpoise.postproc` from the stored records, so changing post-processing options never
re-runs a ride; a ride runs again only when something that determines it changes (its key).

A frequency sweep is a chain: each case starts from the final state of the case before it
(stored with every case as ``final_state``), so it is submitted when that one is stored. A
killed sweep resumes where it stopped: the next case starts from the stored state.

A run holds its folder's lock throughout (:meth:`ResultsStore.locked`); a folder holding
another campaign's results is refused (:class:`OtherCampaignError`) unless ``replace``
moves them aside. A full disk stops the run with :class:`StoreFullError` after keeping every
case already stored; a lost Dask scheduler with
:class:`~porpoise.sim.executor.SchedulerLostError`, likewise.
"""

from __future__ import annotations

import errno
import functools
import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from .budget import MODE_STEP_FACTOR
from .campaign import Branch, CampaignConfig, Case, CaseKind
from .executor import CaseFailure, run_cases
from .store import ResultsStore, case_image, code_version

__all__ = [
    "CampaignRun",
    "OtherCampaignError",
    "StoreFullError",
    "campaign_keys",
    "onset_results",
    "run_campaign",
    "group_tasks",
    "simulate_case",
    "simulate_group",
    "simulate_task",
]

# Fold finished case files into results.h5 at most this often [s] (and at the end), and at
# most a fifth of the time: results.h5 is rebuilt from every case file (1 s for the paper's
# 588 cases), so a large campaign's main process would otherwise do little else.
_CONSOLIDATE_EVERY_S = 15.0
_CONSOLIDATE_SHARE = 5.0

#: The errors of a write that found no room: no space, quota exhausted, file too large.
DISK_FULL_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG})


class OtherCampaignError(RuntimeError):
    """The output folder holds another campaign's results (a run there needs ``replace``).

    The message names the API's ``replace=True``; :meth:`text` with another spelling of it
    (the script's ``--replace``)."""

    def __init__(self, out_dir: Path, holder: str, campaign: str):
        self.out_dir, self.holder, self.campaign = Path(out_dir), holder, campaign
        super().__init__(self.text("replace=True"))

    def text(self, option: str) -> str:
        """The message with ``option`` as the way to move the other results aside."""
        return (
            f"{self.out_dir} holds the results of campaign {self.holder!r}; a run of campaign "
            f"{self.campaign!r} there would drop them from results.h5; allowed: another output "
            f"folder, or {option} to move the results of campaign {self.holder!r} aside into "
            f"{self.out_dir / 'replaced'}"
        )


class StoreFullError(OSError):
    """The disk of the output folder is full; the message says what is stored."""


def _disk_full(exc: BaseException) -> bool:
    return isinstance(exc, OSError) and exc.errno in DISK_FULL_ERRNOS


def simulate_task(task: tuple) -> dict:
    """:func:`simulate_case` of one ``(case, initial_state)`` pair."""
    return simulate_case(*task)


def simulate_group(task: tuple, campaign: str | None = None) -> list[dict]:
    """Run a group of ``(case, initial_state)`` pairs in one batched rollout (what the
    executor runs: :func:`group_tasks` forms the groups).

    The rides are those of :func:`simulate_case`, bit for bit (many vehicles per MuJoCo
    model, :func:`porpoise.sim.run_rides`). Returns per pair, in order, what the store keeps
    of it, or ``{"error": text}`` for a ride that diverged (the others are kept). Each
    case's ``wall_s`` is its share of the group's wall time (the total divided evenly).

    With ``campaign`` (the campaign's name), each output carries its sealed shard as
    ``image`` (:func:`porpoise.sim.store.case_image`, built here, in the worker) and of its
    series only ``final_state`` (what the main process needs to continue a sweep).
    """
    from .ride import run_rides

    for case, state in task:
        _check_continuation(case, state)
    t0 = time.perf_counter()
    configs = [_ride_config(case) for case, _ in task]
    results = run_rides(
        configs,
        nthread=1,
        initial_states=[state for _, state in task],
        stops=[case.stop_rule() for case, _ in task],
        errors="return",
    )
    wall = (time.perf_counter() - t0) / len(task)
    outs = [
        {"error": f"{type(r).__name__}: {r}"}
        if isinstance(r, Exception)
        else _stored(case, config, r, wall)
        for (case, _), config, r in zip(task, configs, results, strict=True)
    ]
    if campaign is not None:
        for out in outs:
            if "error" not in out:
                out["image"] = case_image(out["attrs"], out["series"], out["units"], campaign)
                out["series"] = {"final_state": out["series"]["final_state"]}
    return outs


def _group_cap(mode) -> int:
    """Cases per group at most: one batched model of
    :data:`porpoise.sim.ride.VEHICLES_PER_MODEL` vehicles (a worker steps one model per core;
    more per group would not step faster)."""
    from .ride import VEHICLES_PER_MODEL

    return VEHICLES_PER_MODEL[mode]


def group_tasks(items, parallel: int, spread: bool = True) -> list[tuple]:
    """Tasks of the executor from ``(case, initial_state)`` pairs: groups of cases that one
    :func:`porpoise.sim.run_rides` call can step together (the same output rate, step,
    integrator, mode and drive options; random roads also the same duration, since a finite
    profile cannot be ridden further), at most one batched model each.

    With ``spread``, the groups are as many as keep every worker busy: sweep cases (the
    heads of chains that run case after case) one group per worker, since each group is a
    pipeline that stays its size to the end of the sweep, and other cases at least two
    groups per worker where there are enough, so that no worker waits at the end. Without
    it (the next cases of one finished group's sweeps, released together) the cases stay
    together: splitting them again at every step would leave a sweep one vehicle per model
    after two steps (measured: the rig's sweeps stepped at 0.18 M vehicle-steps/s per worker
    in the paper campaign, against 0.42 M in their groups of 6).
    Within a signature the cases are taken in order of duration (a group steps as long as
    its longest ride). The groups are deterministic; the rides do not depend on them.
    """
    by_signature: dict = {}
    for case, state in items:
        signature = (
            case.output_rate_hz,
            case.timestep_s,
            case.integrator,
            case.mode,
            case.drive,
            None if case.kind is CaseKind.HARMONIC else case.duration_s,
            case.branch is not Branch.SINGLE,  # chains apart: they must not wait on singles
        )  # the last entry: the cases head or continue sweep chains
        by_signature.setdefault(signature, []).append((case, state))
    out = []
    for (*_, chained), members in by_signature.items():
        members.sort(key=lambda item: item[0].duration_s)
        cap = _group_cap(members[0][0].mode)
        if spread:
            per_worker = 1 if chained else 2
            size = min(cap, -(-len(members) // (per_worker * max(1, parallel))))
        else:
            size = cap
        out += [tuple(members[k : k + size]) for k in range(0, len(members), size)]
    return out


def _check_continuation(case: Case, initial_state) -> None:
    if (case.previous is None) != (initial_state is None):
        raise ValueError(
            f"{case.label}: initial_state is required exactly for a case that continues a "
            "sweep (case.previous set)"
        )


def _ride_config(case: Case):
    from .ride import RideConfig

    return RideConfig(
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


def simulate_case(case: Case, initial_state=None) -> dict:
    """Run one case's ride; return what the store keeps of it.

    Parameters
    ----------
    case : Case
    initial_state : ndarray, optional
        For a sweep case, the ``final_state`` of the case before it (required then).

    Returns
    -------
    dict with keys ``attrs`` (dict of scalars and JSON-able values), ``series`` (dict of
    arrays, including ``final_state``), ``units`` (dict of str), ``wall_s`` (float, wall
    time of the ride).
    """
    from .ride import run_rides

    _check_continuation(case, initial_state)
    t0 = time.perf_counter()
    config = _ride_config(case)
    result = run_rides(
        [config], nthread=1, initial_states=[initial_state], stops=[case.stop_rule()]
    )[0]
    return _stored(case, config, result, time.perf_counter() - t0)


def _stored(case: Case, config, result, wall: float) -> dict:
    """What the store keeps of a case's ride (:func:`simulate_case`)."""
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
        "start": case.start.value,
        "branch": case.branch.value,
        "final_state_layout": state_layout(config),
        "stop": result.stop.to_attrs(),
    }
    series = result.datasets() | {"final_state": result.final_state}
    units = result.units() | {"final_state": "mixed (final_state_layout)"}
    return {"attrs": attrs, "series": series, "units": units, "wall_s": wall}


def _ms(duration_s: float) -> int:
    """A simulated duration [s] in whole milliseconds (the progress bar's count)."""
    return round(1000.0 * duration_s)


def _work(group: tuple) -> float:
    """Rough cost of a group: its longest ride's simulated seconds (what its rollout steps)
    times its vehicles times the cost of its mode's step against the rig's."""
    case = group[0][0]
    return max(c.duration_s for c, _ in group) * len(group) * MODE_STEP_FACTOR[case.mode]


def _lifted(liftoff: dict) -> bool:
    """A tyre was off the ground in the steady window (:data:`porpoise.sim.onset.LIFTED_SHARE`)."""
    from .onset import LIFTED_SHARE

    return max(liftoff["share_off_ground"]) > LIFTED_SHARE


def _stored_lifted(store: ResultsStore, case: Case, finished: set) -> bool | None:
    """Whether a stored ride lifted off (None if it is not stored)."""
    if case.key not in finished:
        return None
    return _lifted(json.loads(store.read_attrs(case.key)["liftoff"]))


def onset_results(config: CampaignConfig, store: ResultsStore) -> list:
    """The finished onset searches of the campaign, replayed from the stored rides:
    :class:`~porpoise.sim.onset.OnsetResult` per search (unfinished ones are left out)."""
    finished = store.finished_keys()
    out = []
    for search in config.onset_searches():
        if search.advance(lambda c: _stored_lifted(store, c, finished)) is None:
            out.append(search.result())
    return out


def campaign_keys(config: CampaignConfig, store: ResultsStore) -> set[str]:
    """Keys of every case of the campaign that the store should keep: the expanded cases
    and the stored rides of its onset searches (which depend on earlier outcomes)."""
    return {c.key for c in config.cases()} | _onset_keys(config, store, store.finished_keys())


def _onset_keys(config: CampaignConfig, store: ResultsStore, finished: set) -> set[str]:
    """Keys of every stored ride of the campaign's onset searches (kept in results.h5)."""
    keys = set()
    for search in config.onset_searches():
        search.advance(lambda c: _stored_lifted(store, c, finished))
        keys |= {c.key for c in search.cases()}
    return keys


def state_layout(config) -> list[str]:
    """What each entry of a ride's ``final_state`` is, with its unit (MuJoCo's
    mjSTATE_FULLPHYSICS: time, qpos, qvel, act, mocap pos and quat, ...)."""
    from .road_input import ride_model

    return list(_model_state_layout(ride_model(config)))


@functools.lru_cache(maxsize=64)
def _model_state_layout(m) -> tuple[str, ...]:
    """:func:`state_layout` of a compiled model (cached: the models are shared, and building
    a road input to find them cost 3 ms per stored full-model case)."""
    import mujoco

    unit = {
        int(mujoco.mjtJoint.mjJNT_SLIDE): ("m", "m/s"),
        int(mujoco.mjtJoint.mjJNT_HINGE): ("rad", "rad/s"),
    }
    names = ["time [s]"]
    names += [f"qpos {m.joint(j).name} [{unit[int(m.jnt_type[j])][0]}]" for j in range(m.njnt)]
    names += [f"qvel {m.joint(j).name} [{unit[int(m.jnt_type[j])][1]}]" for j in range(m.njnt)]
    # The only activation is the drive servo's target position (porpoise.models.mjcf).
    names += [f"act {m.actuator(a).name} [m]" for a in range(m.nu) if m.actuator_actadr[a] >= 0]
    for b in range(m.nbody):
        if m.body_mocapid[b] >= 0:
            names += [f"mocap_pos {m.body(b).name} {x} [m]" for x in "xyz"]
    for b in range(m.nbody):
        if m.body_mocapid[b] >= 0:
            names += [f"mocap_quat {m.body(b).name} {x} [1]" for x in "wxyz"]
    n = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    names += [f"other {i} [-]" for i in range(len(names), n)]
    return tuple(names[:n])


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
    replaced : Path or None
        Where another campaign's results were moved (``replace=True``), else None.
    """

    n_cases: int
    n_skipped: int
    n_run: int = 0
    failures: list = field(default_factory=list)
    wall_s: float = 0.0
    case_wall_s: list = field(default_factory=list)
    replaced: Path | None = None

    @property
    def parallel_speedup(self) -> float:
        """Sum of ride wall times over the run's wall time (1 for a serial run)."""
        return sum(self.case_wall_s) / self.wall_s if self.wall_s > 0 else float("nan")


def _claim(store: ResultsStore, config: CampaignConfig, replace: bool) -> Path | None:
    """Refuse (or with ``replace``, move aside) another campaign's results in the folder."""
    holder = store.holder_campaign()
    if holder is None or holder == config.name:
        return None
    if not replace:
        raise OtherCampaignError(store.out_dir, holder, config.name)
    return store.set_aside()


def run_campaign(
    config: CampaignConfig,
    store: ResultsStore,
    *,
    workers: int = 1,
    client=None,
    progress: bool = True,
    fn=None,
    replace: bool = False,
    scheduler_timeout_s: float = 10.0,
    consolidate: bool = True,
) -> CampaignRun:
    """Run every case of ``config`` that ``store`` does not hold yet.

    The cases run in groups (:func:`group_tasks`), each group one batched rollout in a
    worker; finished cases are written to the store one by one as their group arrives, so
    killing the run loses only the groups in flight; rerunning skips everything already
    stored. A sweep case runs when the case before it is stored, from its final state (the
    next cases of a group's sweeps are released together, as a group); if that one failed,
    it is reported as failed too (not run). A group whose worker raised or died twice is run
    again case by case, so that only the case at fault fails.

    ``fn`` runs one group (a tuple of ``(case, initial_state)``) and returns one output per
    case; default :func:`simulate_group` with the campaign's name, so each case's shard is
    built in the worker that rode it (a ``fn`` whose outputs carry no ``image`` has its
    shards built here). ``consolidate=False`` leaves ``results.h5`` of a run that
    completes to the caller (the report writes it once, with its derived results; the
    shards are the truth until then); an interrupted run always writes it.

    Raises
    ------
    FolderBusyError
        At once, if another run holds the folder.
    OtherCampaignError
        If the folder holds another campaign's results and ``replace`` is False.
    StoreFullError
        If the disk fills up (every case stored before is kept).
    SchedulerLostError
        If the Dask scheduler goes away for ``scheduler_timeout_s`` [s].
    """
    with store.locked():
        replaced = _claim(store, config, replace)
        run = _run(config, store, workers, client, progress, fn, scheduler_timeout_s, consolidate)
        run.replaced = replaced
        return run


def _run(
    config, store, workers, client, progress, fn, scheduler_timeout_s, consolidate
) -> CampaignRun:
    cases = config.cases()
    keys = [c.key for c in cases]
    finished = store.finished_keys()
    todo = [c for c, k in zip(cases, keys, strict=True) if k not in finished]
    todo_keys = {c.key for c in todo}
    successor = {c.previous.key: c for c in todo if c.previous is not None}
    ready = []
    for c in todo:
        if c.previous is None:
            ready.append((c, None))
        elif c.previous.key not in todo_keys:  # stored: resume the chain from its state
            ready.append((c, store.read_series(c.previous.key, "final_state")))
    # Onset searches: each asks for its next ride once the one before is stored.
    searching = {}
    n_onset_stored = 0
    for search in config.onset_searches():
        case = search.advance(lambda c: _stored_lifted(store, c, finished))
        n_onset_stored += len(search.outcomes)
        if case is not None:
            searching[case.key] = search
            ready.append((case, None))
            todo.append(case)
    run = CampaignRun(
        n_cases=len(cases) + n_onset_stored + len(searching),
        n_skipped=len(cases) - len(todo) + len(searching) + n_onset_stored,
    )
    t0 = time.perf_counter()
    bar = None
    if progress and todo:
        from tqdm import tqdm

        # Counted in whole simulated milliseconds (shown in seconds): a float sum of the
        # durations in another order can end an ulp above its total, which tqdm warns about.
        bar = tqdm(
            total=sum(_ms(c.duration_s) for c in todo),
            unit="sim-s",
            unit_scale=1e-3,
            file=sys.stderr,
            desc=f"{config.name}: {len(todo)} rides",
            dynamic_ncols=True,
            bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} sim-s [{elapsed}<{remaining}]",
        )
    last_consolidate = [time.perf_counter(), 0.0]  # when, and how long it took [s]
    keep = set(keys) | _onset_keys(config, store, finished)
    parallel = sum(client.nthreads().values()) if client is not None else workers
    # The longest remaining work first: a group's step times the cases left in its longest
    # sweep chain (1 for other cases), so the chains' critical path starts at once and never
    # waits behind independent groups or shorter chains, which fill the time between.
    rest: dict[str, int] = {}  # cases left in a case's chain, itself included
    for c in reversed(todo):  # a case comes before its successor
        nxt = successor.get(c.key)
        rest[c.key] = 1 + (rest.get(nxt.key, 1) if nxt is not None else 0)

    def priority(group: tuple) -> float:
        return _work(group) * max(rest.get(c.key, 1) for c, _ in group)

    if fn is None:  # the shards are built where the rides run
        fn = functools.partial(simulate_group, campaign=config.name)
    first = group_tasks(ready, parallel)
    tasks = list(first)  # grows as groups are released, in the executor's numbering
    done: set[str] = set()
    ride_failures: list = []

    def on_done(i: int, outs: list) -> list:
        released = []
        for (case, _), out in zip(tasks[i], outs, strict=True):
            if "error" in out:
                ride_failures.append((case, out["error"]))
                continue
            released += stored(case, out)
        groups = group_tasks(released, parallel, spread=False)
        tasks.extend(groups)
        return groups

    def on_fail(i: int, error: str) -> list | None:
        if len(tasks[i]) == 1:
            return None  # reported
        singles = [(item,) for item in tasks[i]]  # find the case at fault
        tasks.extend(singles)
        return singles

    def stored(case: Case, out: dict) -> list:
        """Store one case; the pairs it releases (the next ride of its sweep or search)."""
        if "image" in out:  # built in the worker
            store.write_case_image(case.key, out["image"])
        else:
            store.write_case(case.key, out["attrs"], out["series"], out["units"], config.name)
        keep.add(case.key)
        done.add(case.key)
        run.n_run += 1
        run.case_wall_s.append(out["wall_s"])
        if bar is not None:
            bar.update(_ms(case.duration_s))
        since = time.perf_counter() - last_consolidate[0]
        if consolidate and since > max(
            _CONSOLIDATE_EVERY_S, _CONSOLIDATE_SHARE * last_consolidate[1]
        ):
            t0 = time.perf_counter()
            store.consolidate(config.to_attrs(), keep_keys=keep)
            last_consolidate[:] = [time.perf_counter(), time.perf_counter() - t0]
        search = searching.pop(case.key, None)
        if search is not None:
            search.record(case.amplitude_m, _lifted(out["attrs"]["liftoff"]))
            nxt = search.advance(lambda c: None)
            if nxt is None:
                return []
            searching[nxt.key] = search
            run.n_cases += 1
            if bar is not None:
                bar.total += _ms(nxt.duration_s)
            return [(nxt, None)]
        nxt = successor.get(case.key)
        if nxt is None:
            return []
        return [(nxt, out["series"]["final_state"])]

    full = None
    failures: list[CaseFailure] = []
    completed = False
    try:
        failures = run_cases(
            fn,
            first,
            on_done,
            workers=workers,
            client=client,
            scheduler_timeout_s=scheduler_timeout_s,
            on_fail=on_fail,
            priority=priority,
        )
        completed = True
    except OSError as exc:
        if not _disk_full(exc):
            raise
        full = exc
    finally:
        if bar is not None:
            bar.close()
        try:
            if consolidate or not completed:  # an interrupted run leaves a current results.h5
                store.consolidate(config.to_attrs(), keep_keys=keep)
        except OSError as exc:
            if not _disk_full(exc):
                raise
            full = full or exc
    if full is not None:
        n_todo = run.n_cases - run.n_skipped
        raise StoreFullError(
            full.errno,
            f"no space left on the disk of {store.out_dir} ({full.strerror}"
            + (f" writing {full.filename}" if full.filename else "")
            + f"): {run.n_run} of this run's {n_todo} case(s) are stored, "
            f"{len(store.finished_keys() & keep)} of the campaign in all; free space there "
            "and rerun the same command: stored cases are skipped",
        ) from full
    run.failures = [(tasks[f.index][0][0], f.error) for f in failures] + ride_failures
    todo = [c for c in todo if c.step != "onset"]  # an onset search stops at its failed ride
    failed = {c.key for c, _ in run.failures}
    for c in todo:  # sweep cases behind a failed one never ran
        if c.key not in done and c.key not in failed:
            run.failures.append((c, "not run: the sweep case before it failed"))
    run.wall_s = time.perf_counter() - t0
    return run
