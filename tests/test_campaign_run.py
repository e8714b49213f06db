"""Campaign runs: parallel = serial = Dask bit for bit, resume, re-run on change, kill -9."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from porpoise.sim.campaign import parse_campaign
from porpoise.sim.campaign_run import run_campaign
from porpoise.sim.executor import SchedulerError, connect_scheduler
from porpoise.sim.store import ResultsStore

ROOT = Path(__file__).resolve().parent.parent

TINY = {
    "name": "tiny",
    "vehicles": ["base"],
    "speeds_m_s": [6.0],
    "output_rate_hz": 100.0,
    "timestep_s": 0.001,
    "harmonic": {
        "amplitude_m": 0.015,
        "frequencies_hz": [1.0, 1.8],
        "settle_s": 2.0,
        "steady_s": 4.0,
    },
    "random": {"duration_s": 4.0, "seeds": [3]},
}


SWEEP = TINY | {
    "name": "sweep",
    "speeds_m_s": [6.0, 12.0],
    "harmonic": TINY["harmonic"] | {"frequencies_hz": [1.5, 1.8, 2.1], "sweep": "up-down"},
}
SWEEP.pop("random")


def _series(path):
    out = {}
    with h5py.File(path, "r") as f:
        for key, g in f["cases"].items():
            out[key] = {name: g[name][()] for name in g if isinstance(g[name], h5py.Dataset)}
    return out


def _assert_identical(a, b):
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].keys() == b[key].keys()
        for name in a[key]:
            assert np.array_equal(a[key][name], b[key][name]), (key, name)


def test_parallel_equals_serial_and_resume(tmp_path):
    cfg = parse_campaign(TINY)
    serial = run_campaign(cfg, ResultsStore(tmp_path / "serial"), workers=1, progress=False)
    assert serial.n_run == 3 and not serial.failures
    par = run_campaign(cfg, ResultsStore(tmp_path / "par"), workers=2, progress=False)
    assert par.n_run == 3 and not par.failures
    _assert_identical(
        _series(tmp_path / "serial" / "results.h5"), _series(tmp_path / "par" / "results.h5")
    )
    # Rerunning skips everything; a changed harmonic amplitude reruns the harmonic cases only.
    again = run_campaign(cfg, ResultsStore(tmp_path / "serial"), workers=1, progress=False)
    assert (again.n_run, again.n_skipped) == (0, 3)
    changed = parse_campaign(TINY | {"harmonic": TINY["harmonic"] | {"amplitude_m": 0.01}})
    third = run_campaign(changed, ResultsStore(tmp_path / "serial"), workers=1, progress=False)
    assert (third.n_run, third.n_skipped) == (2, 1)
    with h5py.File(tmp_path / "serial" / "results.h5", "r") as f:
        assert set(f["cases"]) == {c.key for c in changed.cases()}


# Dask's own start-up and shut-down may leave sockets to the garbage collector, and warns if
# the default dashboard port is taken by another process: not the project's warnings.
@pytest.mark.filterwarnings(
    "ignore::ResourceWarning",
    "ignore::pytest.PytestUnraisableExceptionWarning",
    "ignore:Port .* is already in use:UserWarning",
)
def test_dask_cluster_gives_identical_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    cfg = parse_campaign(TINY)
    run_campaign(cfg, ResultsStore(tmp_path / "local"), workers=1, progress=False)
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        scheduler_port=0,
        dashboard_address=":0",
    ) as cluster:
        client = connect_scheduler(cluster.scheduler_address)
        try:
            run = run_campaign(cfg, ResultsStore(tmp_path / "dask"), client=client, progress=False)
            # Sweep chains: each case released when the one before it is stored.
            sweep = parse_campaign(SWEEP)
            swept = run_campaign(
                sweep, ResultsStore(tmp_path / "dask_sweep"), client=client, progress=False
            )
        finally:
            client.close()
    assert run.n_run == 3 and not run.failures
    _assert_identical(
        _series(tmp_path / "local" / "results.h5"), _series(tmp_path / "dask" / "results.h5")
    )
    assert swept.n_run == 12 and not swept.failures
    run_campaign(sweep, ResultsStore(tmp_path / "local_sweep"), workers=1, progress=False)
    _assert_identical(
        _series(tmp_path / "local_sweep" / "results.h5"),
        _series(tmp_path / "dask_sweep" / "results.h5"),
    )


def test_unreachable_scheduler_fails_at_once():
    t0 = time.perf_counter()
    with pytest.raises(SchedulerError, match="cannot reach"):
        connect_scheduler("tcp://127.0.0.1:9", timeout_s=2.0)
    assert time.perf_counter() - t0 < 10.0
    with pytest.raises(SchedulerError, match="tcp://HOST:PORT"):
        connect_scheduler("localhost:8786")


def test_kill_minus_nine_loses_only_cases_in_flight(tmp_path):
    # A campaign of 12 short cases in a subprocess, killed with SIGKILL once some cases are
    # stored: the results file (if any) stays readable, and a rerun runs only the rest.
    toml = tmp_path / "kill.toml"
    toml.write_text(
        'name = "kill"\nvehicles = ["base"]\nspeeds_m_s = [3.0, 6.0, 9.0, 12.0]\n'
        "output_rate_hz = 100.0\ntimestep_s = 0.001\n[harmonic]\namplitude_m = 0.015\n"
        "frequencies_hz = [1.0, 1.5, 2.0]\nsettle_s = 3.0\nsteady_s = 4.0\n"
        "[postproc]\nbundled = false\n"  # the rerun's report: the campaign's vehicle only
    )
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        str(ROOT / "scripts" / "run_campaign.py"),
        "--config",
        str(toml),
        "--out",
        str(out),
        "--workers",
        "1",
        "--no-progress",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    case_dir = out / "results.h5.cases"
    deadline = time.time() + 60
    while time.time() < deadline:
        if case_dir.exists() and len(list(case_dir.glob("*.h5"))) >= 3:
            break
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    store = ResultsStore(out)
    stored = store.finished_keys()
    assert 3 <= len(stored) < 12
    for p in case_dir.glob("*.h5"):
        with h5py.File(p, "r") as f:  # every stored case is whole
            assert f["case"]["pitch_rad"].shape[0] == 700
    rerun = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    with h5py.File(out / "results.h5", "r") as f:
        assert len(f["cases"]) == 12
    assert f"{12 - len(stored)} run, {len(stored)} skipped" in rerun.stdout


def test_drive_case_stores_its_extra_series(tmp_path):
    from porpoise.sim.campaign_run import simulate_case

    cfg = parse_campaign(TINY | {"mode": "drive", "drive": {"horizontal_forces": True}})
    case = cfg.cases()[-1]  # the random ride
    out = simulate_case(case)
    assert out["attrs"]["config"]["drive"]["horizontal_forces"] is True
    assert out["attrs"]["ride"]["mode"] == "DRIVE"
    for name in ("drive_force_n", "speed_m_s", "surface_m", "tyre_fx_n"):
        assert name in out["series"] and name in out["units"]
    assert out["units"]["drive_force_n"] == "N"
    store = ResultsStore(tmp_path / "drive")
    store.write_case(case.key, out["attrs"], out["series"], out["units"])
    store.consolidate(cfg.to_attrs(), keep_keys={case.key})
    with h5py.File(tmp_path / "drive" / "results.h5", "r") as f:
        g = f["cases"][case.key]
        assert g["drive_force_n"].shape == out["series"]["drive_force_n"].shape


def test_groups_are_batched_rollouts_of_one_signature():
    # Harmonic cases of every speed share a group (durations may differ); random roads only
    # with their own duration; each mode apart, at most one batched model, and >= 2 groups
    # per worker where there are enough cases.
    from porpoise.models import Mode
    from porpoise.sim import VEHICLES_PER_MODEL
    from porpoise.sim.campaign_run import group_tasks

    cfg = parse_campaign(
        SWEEP
        | {
            "speeds_m_s": [2.0, 6.0, 12.0],
            "models": ["rig", "fiala"],
            "harmonic": SWEEP["harmonic"] | {"sweep": "none"},
            "random": {"duration_s": 4.0, "seeds": [3, 4]},
        }
    )
    cases = cfg.cases()
    items = [(c, None) for c in cases]
    # 9 harmonic cases per model: ceil(9 / (2 x workers)) per group.
    for parallel, size in ((1, 5), (2, 3)):
        groups = group_tasks(items, parallel)
        assert sorted(c.key for g in groups for c, _ in g) == sorted(c.key for c in cases)
        for g in groups:
            first = g[0][0]
            assert len({(c.mode, c.kind) for c, _ in g}) == 1
            assert len(g) <= VEHICLES_PER_MODEL[first.mode]
            if first.kind.value == "random":
                assert len({c.duration_s for c, _ in g}) == 1
        harmonic = [g for g in groups if g[0][0].kind.value == "harmonic"]
        for mode in (Mode.RIG, Mode.FIALA):
            sizes = [len(g) for g in harmonic if g[0][0].mode is mode]
            assert sum(sizes) == 9 and max(sizes) == size
        if parallel == 1:  # different speeds (so durations) in one group
            assert max(len({c.speed_m_s for c, _ in g}) for g in harmonic) > 1


def test_sweep_chains_stay_batched_to_their_end(tmp_path):
    # A sweep group's next cases run as one group again: re-spreading them at every step
    # left the paper campaign's sweeps one vehicle per model after two steps. Sweep heads
    # form one group per worker (the chains are pipelines), apart from single rides.
    from porpoise.sim.campaign_run import group_tasks, simulate_group

    cfg = parse_campaign(SWEEP | {"speeds_m_s": [4.0, 6.0, 8.0, 12.0]})
    heads = [(c, None) for c in cfg.cases() if c.previous is None]
    assert len(heads) == 8  # 4 speeds x up and down
    assert [len(g) for g in group_tasks(heads, 2)] == [4, 4]
    assert [len(g) for g in group_tasks(heads, 1)] == [8]
    sizes = []

    def recording(task):
        sizes.append(len(task))
        return simulate_group(task)

    run = run_campaign(cfg, ResultsStore(tmp_path / "out"), workers=1, progress=False,
                       fn=recording)  # fmt: skip
    assert run.n_run == 24 and not run.failures
    assert sizes == [8, 8, 8]  # the 3 frequencies of every chain, 8 chains each time


def test_executor_runs_the_highest_priority_first_and_spreads_it_over_workers():
    # The two longest chains run at once on two workers (each worker is handed two tasks:
    # before, both went to the first worker, which ran one after the other); one process
    # runs them in order of priority, ties in the order given.
    from fault_helpers import which_worker

    from porpoise.sim.executor import run_cases

    tasks = [("a", 1.0), ("b", 5.0), ("c", 4.0), ("d", 0.0), ("e", 1.0)]
    where = {}
    run_cases(which_worker, tasks, lambda i, out: where.update({out[0][0]: out[1]}),
              workers=2, priority=lambda t: t[1])  # fmt: skip
    assert sorted(where) == ["a", "b", "c", "d", "e"]
    assert where["b"] != where["c"]
    order = []
    run_cases(lambda t: t, tasks, lambda i, out: order.append(out[0]), priority=lambda t: t[1])
    assert order == ["b", "c", "a", "e", "d"]


def test_grouped_campaign_equals_cases_alone(tmp_path):
    # The batched groups store what each case's own ride gives, bit for bit, sweeps too.
    from porpoise.sim.campaign_run import simulate_case

    cfg = parse_campaign(SWEEP)
    store = ResultsStore(tmp_path / "out")
    run = run_campaign(cfg, store, workers=1, progress=False)
    assert run.n_run == 12 and not run.failures
    stored = _series(store.path)
    finals = {}
    for case in cfg.cases():  # in order: each sweep case after the one it continues
        state = None if case.previous is None else finals[case.previous.key]
        out = simulate_case(case, state)
        finals[case.key] = out["series"]["final_state"]
        for name, value in out["series"].items():
            assert np.array_equal(stored[case.key][name], value), (case.label, name)


def test_progress_bar_ends_at_its_total_without_a_warning(tmp_path, capsys):
    # Durations that are not sums of binary fractions (settle 0.1 s + steady 2.7 s at three
    # speeds, random rides of 2.3 s): summed as floats in another order than they finish,
    # the count ended an ulp above the total and tqdm warned "clamping frac to range [0, 1]"
    # at the end of the paper campaign (an error here: warnings are errors in the suite).
    data = SWEEP | {
        "name": "bar",
        "speeds_m_s": [5.0, 7.0, 11.0],
        "harmonic": SWEEP["harmonic"] | {"settle_s": 0.1, "steady_s": 2.7},
        "random": {"duration_s": 2.3, "seeds": [1, 2]},
    }
    cfg = parse_campaign(data)
    total_s = sum(c.duration_s for c in cfg.cases())
    run_campaign(cfg, ResultsStore(tmp_path / "o"), workers=1, progress=True)
    last = capsys.readouterr().err.replace("\r", "\n").strip().splitlines()[-1]
    assert f"| {total_s:.0f}/{total_s:.0f} sim-s" in last, last
