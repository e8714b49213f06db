"""Faults keep the run going (issue 9, items 3 and 6), injected on tiny campaigns.

- a worker killed with SIGKILL (kill -9, the OOM killer) under a case: the case is retried
  once in a fresh worker; if it kills that one too it is reported failed (exit 1, listed)
  while every other case completes;
- kill -9 or SIGTERM of the main process: no forkserver, worker or resource tracker left
  after 10 s (main left them for > 80 s); SIGTERM also keeps every finished case;
- a Dask scheduler closed mid-run: the run ends within the timeout with a clear error, every
  case finished before is stored, and a rerun completes the rest (main hung forever).
"""

import os
import signal
import subprocess
import sys
import threading
import time

import h5py
import psutil
import pytest
from conftest import ROOT
from fault_helpers import arm, descendants, dying_task, kill_all, wait_gone

from porpoise.sim import (
    ResultsStore,
    SchedulerLostError,
    connect_scheduler,
    parse_campaign,
    run_campaign,
)

TINY = {
    "name": "tiny",
    "vehicles": ["base"],
    "speeds_m_s": [8.0],
    "output_rate_hz": 100.0,
    "harmonic": {"frequencies_hz": [1.5, 2.0, 3.0, 3.5], "settle_s": 0.5, "steady_s": 2.7},
}
#: The generous bound of "no orphans": the issue's 10 s.
ORPHAN_BOUND_S = 10.0


def test_dead_worker_case_is_retried_once_then_reported_failed(tmp_path):
    # Main: one dead worker aborted the whole run with BrokenProcessPool.
    cfg = parse_campaign(TINY)
    labels = [c.label for c in cfg.cases()]
    # Case 1 kills its worker every time, case 2 only the first time.
    control = arm(always=[labels[1]], once=[labels[2]], marker_dir=tmp_path)
    try:
        store = ResultsStore(tmp_path / "out")
        run = run_campaign(cfg, store, workers=2, progress=False, fn=dying_task)
    finally:
        control.unlink()
    assert len(list(tmp_path.glob("*"))) == 2  # the once-marker and the store
    assert run.n_run == 3 and [c.label for c, _ in run.failures] == [labels[1]]
    error = run.failures[0][1]
    assert "died (killed by SIGKILL), also when retried in a fresh worker" in error
    with h5py.File(store.path, "r") as f:
        assert len(f["cases"]) == 3


def test_a_worker_found_dead_when_given_a_task_is_replaced_and_nothing_blamed(monkeypatch):
    # The race behind a rare BrokenPipeError that aborted the run: a worker dies (under its
    # task, or idle) after the run last looked and before it is sent its next task. The
    # send fails, the task goes back to the queue, the dead worker is replaced when its
    # death shows, and the task it never received is not counted against it. Made
    # deterministic here: the first worker is killed as soon as it starts.
    import operator
    from collections import deque

    from porpoise.sim import workers

    born = []
    original = workers._Worker.__init__

    def killed_at_birth(self, ctx, fn):
        original(self, ctx, fn)
        born.append(self)
        if len(born) == 1:
            self.process.kill()
            self.process.join()

    monkeypatch.setattr(workers._Worker, "__init__", killed_at_birth)

    class Queue:
        def __init__(self, tasks):
            self.tasks = deque(enumerate(tasks))

        def next(self):
            return self.tasks.popleft() if self.tasks else None

        def add(self, tasks):
            assert not tasks

    done, failed = {}, []
    workers.run_local(
        operator.neg, Queue([1, 2, 3, 4, 5]), lambda i, r: done.__setitem__(i, r) or [],
        2, lambda i, text: failed.append((i, text)),
    )  # fmt: skip
    assert done == {0: -1, 1: -2, 2: -3, 3: -4, 4: -5} and not failed
    assert born[0].broken and len(born) == 3  # the dead one, its replacement, the other


def test_dead_worker_on_the_command_line_is_exit_1_with_the_list(tmp_path):
    # The same through the script: exit 1, "FAILED <label>", the rest stored.
    toml = tmp_path / "tiny.toml"
    toml.write_text(
        'name = "tiny"\nvehicles = ["base"]\nspeeds_m_s = [8.0]\n[harmonic]\n'
        "frequencies_hz = [1.5, 2.0, 3.0]\nsettle_s = 0.5\nsteady_s = 2.7\n"
    )
    victim = parse_campaign(
        TINY | {"harmonic": TINY["harmonic"] | {"frequencies_hz": [1.5, 2.0, 3.0]}}
    ).cases()[0]
    code = (
        "import sys, fault_helpers;"
        "from porpoise.scripts import run_campaign as rc;"
        f"control = fault_helpers.arm(always=[{victim.label!r}]);"
        "rc.run_campaign.__kwdefaults__['fn'] = fault_helpers.dying_task;"
        "status = rc.main(sys.argv[1:]); control.unlink(); sys.exit(status)"
    )
    env = dict(os.environ, PYTHONPATH=str(ROOT / "tests"))
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            code,
            "--config",
            str(toml),
            "--out",
            str(tmp_path / "o"),
            "--workers",
            "2",
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert proc.returncode == 1, proc.stderr
    assert f"FAILED {victim.label}: WorkerDied" in proc.stderr
    assert "1 case(s) failed; the others are stored" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(list((tmp_path / "o" / "results.h5.cases").glob("*.h5"))) == 2


def _start_and_wait_for_workers(tmp_path, n_workers: int = 2):
    """A campaign of 8 rides of 40 s on 2 workers, once both workers run a ride."""
    toml = tmp_path / "long.toml"
    toml.write_text(
        'name = "long"\nvehicles = ["base"]\nspeeds_m_s = [6.0, 12.0]\n[harmonic]\n'
        "frequencies_hz = [1.0, 1.5, 2.0, 2.5]\nsettle_s = 2.0\nsteady_s = 40.0\n"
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
        str(n_workers),
        "--no-progress",
    ]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120.0
    tree = []
    while time.monotonic() < deadline:
        tree = descendants(proc.pid)
        try:
            workers = [p for p in tree if p.ppid() != proc.pid]  # forked by the forkserver
        except psutil.NoSuchProcess:  # a short-lived child just ended: look again
            continue
        if len(workers) >= n_workers and any(out.glob("results.h5.cases/*.h5")):
            break
        time.sleep(0.1)
    else:
        proc.kill()
        pytest.fail("the campaign did not start its workers within 120 s")
    return proc, descendants(proc.pid), out


def _cmdline(p) -> list:
    try:
        return p.cmdline()
    except psutil.NoSuchProcess:
        return []


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_workers_die_with_the_main_process(tmp_path, sig):
    proc, tree, out = _start_and_wait_for_workers(tmp_path)
    names = " ".join(" ".join(_cmdline(p)) for p in tree)
    assert "forkserver" in names and "resource_tracker" in names
    try:
        os.kill(proc.pid, sig)
        stdout, stderr = proc.communicate(timeout=60)
        alive = wait_gone(tree, ORPHAN_BOUND_S)
    finally:
        kill_all(tree)  # leave nothing behind, whatever the verdict
    assert not alive, [" ".join(_cmdline(p))[:80] for p in alive]
    if sig == signal.SIGTERM:
        # Unwound like Ctrl-C: one line, finished cases folded into results.h5.
        assert proc.returncode == 143, stderr
        assert "stopped by SIGTERM" in stderr and "Traceback" not in stderr
        with h5py.File(out / "results.h5", "r") as f:
            assert len(f["cases"]) == len(list((out / "results.h5.cases").glob("*.h5"))) >= 1


# Dask's own start-up and shut-down warnings (sockets left to the garbage collector, a taken
# dashboard port, and its log of the scheduler we close on purpose) are not the project's.
@pytest.mark.filterwarnings(
    "ignore::ResourceWarning",
    "ignore::pytest.PytestUnraisableExceptionWarning",
    "ignore:Port .* is already in use:UserWarning",
)
def test_scheduler_closed_mid_run_ends_the_run_and_keeps_finished_cases(tmp_path):
    distributed = pytest.importorskip("distributed")
    import dask

    cfg = parse_campaign(TINY)
    store = ResultsStore(tmp_path / "dask")
    outcome = {}
    # In-process (inproc://): the client loses its scheduler as over TCP, and the cluster's
    # worker gives up reconnecting after 2 s instead of dask's default 30 s.
    timeouts = {"distributed.comm.timeouts.connect": "2s", "distributed.comm.timeouts.tcp": "2s"}
    with (
        dask.config.set(timeouts),
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=1, processes=False, dashboard_address=":0"
        ) as cluster,
    ):
        client = connect_scheduler(cluster.scheduler_address, timeout_s=5.0)
        write = store.write_case_image  # the shards come built from the workers

        def write_then_close(*args, **kwargs):
            write(*args, **kwargs)
            if len(list(store.case_dir.glob("*.h5"))) == 2:
                cluster.sync(cluster.scheduler.close)

        store.write_case_image = write_then_close

        def run():
            try:
                outcome["run"] = run_campaign(
                    cfg, store, client=client, progress=False, scheduler_timeout_s=3.0
                )
            except BaseException as exc:  # noqa: BLE001 - inspected below
                outcome["error"] = exc

        # In a thread, so that a hang (main's behaviour) fails the test instead of the suite.
        t0 = time.monotonic()
        thread = threading.Thread(target=run, daemon=True)
        thread.start()
        thread.join(120.0)
        elapsed = time.monotonic() - t0
        client.close()
    assert not thread.is_alive(), "the run hung after the scheduler was closed"
    assert isinstance(outcome.get("error"), SchedulerLostError), outcome
    assert "lost the Dask scheduler" in str(outcome["error"])
    assert elapsed < 60.0
    stored = ResultsStore(store.out_dir).pending_keys()
    assert len(stored) == 2
    with h5py.File(store.path, "r") as f:  # folded in before the error
        assert set(f["cases"]) == stored
    again = run_campaign(cfg, ResultsStore(store.out_dir), workers=1, progress=False)
    assert (again.n_run, again.n_skipped) == (2, 2)


def test_the_forkserver_preloads_the_task_functions_module():
    # The campaign's task is functools.partial(simulate_group, campaign=...): its own
    # __module__ is "functools", and preloading that made each worker import porpoise,
    # numpy and MuJoCo itself before its first ride.
    import functools

    from porpoise.sim import workers
    from porpoise.sim.campaign_run import simulate_group

    task = functools.partial(functools.partial(simulate_group, campaign="paper"))
    assert workers._module_of(task) == "porpoise.sim.campaign_run"
    assert workers._module_of(simulate_group) == "porpoise.sim.campaign_run"


def _tiny_campaign(tmp_path):
    """(output folder, argv of run_campaign.py) of TINY: two short harmonic rides at 8 m/s."""
    toml = tmp_path / "tiny.toml"
    toml.write_text(
        'name = "tiny"\nvehicles = ["base"]\nspeeds_m_s = [8.0]\n[harmonic]\n'
        "frequencies_hz = [1.5, 2.0]\nsettle_s = 0.5\nsteady_s = 2.7\n"
        "[postproc]\nbundled = false\n"
    )
    out = tmp_path / "o"
    return out, ["--config", str(toml), "--out", str(out), "--no-progress"]


@pytest.mark.filterwarnings("default::porpoise.sim.SettingWarning")  # TINY's short settle time
def test_report_bug_after_the_rides_keeps_results_h5(tmp_path, monkeypatch, capsys):
    # A report that raises what no check foresaw (injected): main left the shards alone,
    # without results.h5. Now results.h5 holds every ride, one line says what happened, and
    # the traceback follows; a rerun skips the rides and writes the report.
    import json

    from porpoise.scripts import run_campaign as script

    out, argv = _tiny_campaign(tmp_path)

    def broken(*args, **kwargs):
        raise ZeroDivisionError("injected")

    with monkeypatch.context() as patched:
        patched.setattr(script, "report_campaign", broken)
        with pytest.raises(ZeroDivisionError, match="injected"):
            script.main(argv)
    err = capsys.readouterr().err
    assert "error: the report failed after every ride was stored;" in err
    assert "a rerun skips them" in err
    with h5py.File(out / "results.h5", "r") as f:
        assert len(f["cases"]) == 2 and json.loads(f.attrs["campaign"])["name"] == "tiny"
    assert script.main(argv) == 0
    assert "rides: 0 run, 2 skipped" in capsys.readouterr().out
    assert (out / "report.html").is_file()


@pytest.mark.filterwarnings("default::porpoise.sim.SettingWarning")  # TINY's short settle time
@pytest.mark.parametrize("raised", ["ctrl-c", "sigterm"])
def test_stopped_in_the_report_is_one_line_and_keeps_every_ride(
    tmp_path, monkeypatch, capsys, raised
):
    # Ctrl-C (or SIGTERM) while the report draws (injected in its figures): one line and exit
    # 130 (143), results.h5 written with every ride; Ctrl-C printed 75 lines of traceback.
    import json

    from porpoise.postproc.studies import campaign_report
    from porpoise.scripts import run_campaign as script

    out, argv = _tiny_campaign(tmp_path)

    def stop(*args, **kwargs):
        if raised == "ctrl-c":
            raise KeyboardInterrupt
        os.kill(os.getpid(), signal.SIGTERM)  # the script's handler raises where it lands

    with monkeypatch.context() as patched:
        patched.setattr(campaign_report, "campaign_figures", stop)
        status = script.main(argv)
    err = capsys.readouterr().err
    how, code = ("Ctrl-C", 130) if raised == "ctrl-c" else ("SIGTERM", 143)
    assert status == code
    assert f"stopped by {how}: 2 finished case(s) are stored in" in err, err
    lines = [line for line in err.splitlines() if ": warning: " not in line]  # TINY's settle
    assert "Traceback" not in err and len(lines) == 1, err
    with h5py.File(out / "results.h5", "r") as f:
        assert len(f["cases"]) == 2 and json.loads(f.attrs["campaign"])["name"] == "tiny"
    assert script.main(argv) == 0
    assert "rides: 0 run, 2 skipped" in capsys.readouterr().out
