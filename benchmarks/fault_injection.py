"""Fault injection: every failure of issue 9 tried as a user would, on tiny campaigns.

    python benchmarks/fault_injection.py --quick     # a few minutes on 2 cores
    python benchmarks/fault_injection.py             # longer rides, more workers

Each case runs the real commands as subprocesses: bad values and files, a truncated case
file, two campaigns into one folder (one after the other and at once), kill -9 of a worker
(from outside) and of the main process, SIGTERM, a crash of the main process, a Dask
scheduler process killed mid-run, a real full disk (a 100 KiB tmpfs in a private mount
namespace, where ``unshare`` allows one; else the case is skipped and says so), the
post-processing crashes, the budget, divergence and the low-priority items. It checks that a
user error is one line naming the value, exit 2, no traceback, no ride; that a fault loses no
finished result (the rerun completes, with the same numbers as an undisturbed run); and that
no process is left behind. It prints, per category, the cases tried, passed, failed and
skipped, and what it measured; exit status 1 if any case failed.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import time
import traceback
from collections import defaultdict
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
BASE_TOML = (ROOT / "models" / "vehicles" / "base.toml").read_text()
CASES: list = []
MEASURED: dict = {}
SPAWNED: list = []  # background processes of the current case, ended after it


def popen(args, **kw) -> subprocess.Popen:
    """A background process, killed with its descendants when the case ends."""
    proc = subprocess.Popen(args, **kw)
    SPAWNED.append((proc, tree(proc.pid)))
    return proc


def _end_spawned() -> None:
    import psutil

    while SPAWNED:
        proc, _ = SPAWNED.pop()
        kids = tree(proc.pid)
        for p in [psutil.Process(proc.pid), *kids] if proc.poll() is None else kids:
            try:
                p.kill()
            except psutil.NoSuchProcess:
                pass
        if proc.poll() is None:
            proc.wait()


def case(category: str, what: str):
    def register(fn):
        CASES.append((category, what, fn))
        return fn

    return register


class Skip(Exception):
    """The case cannot run here (the reason is printed)."""


# -- running things ---------------------------------------------------------------------------
def run(args, cwd=None, timeout=600, env=None, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        args, cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env, **kw
    )


def script(name: str, *args, cwd=None, timeout=600, env=None):
    return run(
        [sys.executable, str(ROOT / "scripts" / f"{name}.py"), *map(str, args)],
        cwd=cwd,
        timeout=timeout,
        env=env,
    )


def campaign(*args, **kw):
    return script("run_campaign", *args, "--no-progress", **kw)


def user_error(proc, *needles) -> None:
    """Exit 2, one line on stderr naming the needles, no traceback."""
    err = proc.stderr.strip()
    assert proc.returncode == 2, f"exit {proc.returncode}: {err[-300:]}"
    assert "Traceback" not in err, err[-300:]
    lines = [line for line in err.splitlines() if "warning:" not in line]
    assert len(lines) == 1, f"{len(lines)} lines: {err[-300:]}"
    for n in needles:
        assert n in lines[0], f"{n!r} not in {lines[0]!r}"


def clean_fault(proc, status: int, *needles) -> None:
    """Exit ``status``, a one-line error naming the needles, no traceback, no segfault."""
    err = proc.stderr
    assert proc.returncode == status, f"exit {proc.returncode}: {err[-400:]}"
    assert "Traceback" not in err and "Segmentation" not in err, err[-400:]
    for n in needles:
        assert n in err, f"{n!r} not in {err[-300:]!r}"


def toml(path: Path, text: str) -> Path:
    path.write_text(textwrap.dedent(text))
    return path


def series(out: Path) -> dict:
    with h5py.File(out / "results.h5", "r") as f:
        return {
            k: {n: g[n][()] for n in g if isinstance(g[n], h5py.Dataset)}
            for k, g in f["cases"].items()
        }


def same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys(), f"{len(a)} cases against {len(b)}"
    for key in a:
        for name in a[key]:
            assert np.array_equal(a[key][name], b[key][name]), (key, name)


def shards(out: Path) -> list[Path]:
    return sorted((out / "results.h5.cases").glob("*.h5"))


def tree(pid: int) -> list:
    import psutil

    try:
        return psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []


def workers_of(pid: int) -> list:
    """The worker processes below ``pid`` (forked by the forkserver, not by ``pid``); a child
    that ends while we look (the C compiler, ...) is left out."""
    import psutil

    out = []
    for p in tree(pid):
        try:
            if p.ppid() != pid:
                out.append(p)
        except psutil.NoSuchProcess:
            pass
    return out


def gone_after(procs, bound_s: float) -> float:
    """Seconds until every process of ``procs`` is gone (raises past ``bound_s``; kills)."""
    import psutil

    def running(p):
        try:
            return p.is_running() and p.status() != psutil.STATUS_ZOMBIE
        except psutil.NoSuchProcess:
            return False

    t0 = time.monotonic()
    alive = list(procs)
    while alive:
        alive = [p for p in alive if running(p)]
        if alive and time.monotonic() - t0 > bound_s:
            for p in alive:
                try:
                    p.kill()
                except psutil.NoSuchProcess:
                    pass
            raise AssertionError(f"{len(alive)} process(es) alive after {bound_s:g} s")
        time.sleep(0.05)
    return time.monotonic() - t0


def wait_for(predicate, timeout_s: float, what: str):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"{what} not within {timeout_s:g} s")


# -- the campaigns ---------------------------------------------------------------------------
class Env:
    """Folders and the reference run shared by the cases."""

    def __init__(self, work: Path, quick: bool):
        self.work, self.quick = work, quick
        steady = 2.7 if quick else 8.0
        self.tiny = toml(
            work / "tiny.toml",
            f"""\
            name = "tiny"
            vehicles = ["base"]
            speeds_m_s = [8.0]
            [harmonic]
            frequencies_hz = [1.5, 2.0, 3.0]
            settle_s = 0.5
            steady_s = {steady}
            """,
        )
        # Rides of about 1 s (quick) or 3 s of wall time: long enough to be killed in flight.
        self.n_long = 6 if quick else 12
        self.long = toml(
            work / "long.toml",
            f"""\
            name = "long"
            vehicles = ["base"]
            speeds_m_s = [6.0, 12.0]
            [harmonic]
            frequencies_hz = {[1.0 + 0.5 * i for i in range(self.n_long // 2)]}
            settle_s = 2.0
            steady_s = {120.0 if quick else 360.0}
            """,
        )
        self.workers = 2
        self._reference = None
        self._n = 0

    def out(self, name: str = "out") -> Path:
        self._n += 1
        return self.work / f"{name}{self._n}"

    @property
    def reference(self) -> tuple[Path, dict]:
        """The tiny campaign, undisturbed."""
        if self._reference is None:
            out = self.work / "reference"
            proc = campaign("--config", self.tiny, "--out", out, "--workers", 1)
            assert proc.returncode == 0, proc.stderr[-500:]
            self._reference = (out, series(out))
        return self._reference

    def copy_of_reference(self) -> Path:
        out = self.out("copy")
        shutil.copytree(self.reference[0], out)
        return out


def started(env: Env, out: Path, config: Path | None = None, workers: int = 2):
    """A long campaign in the background, once its ``workers`` (>= 2: worker processes)
    run and a case is stored."""
    cmd = [
        sys.executable,
        str(ROOT / "scripts" / "run_campaign.py"),
        "--config",
        str(config or env.long),
        "--out",
        str(out),
        "--workers",
        str(workers),
        "--no-progress",
    ]
    proc = popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def ready():
        kids = tree(proc.pid)
        return len(workers_of(proc.pid)) >= workers and shards(out) and kids

    try:
        wait_for(ready, 180.0, "workers and a stored case")
    except AssertionError:
        proc.kill()
        raise
    return proc


# -- high 1: the shards are the truth ---------------------------------------------------------
@case("store", "a truncated case file is moved aside, named, and its case rerun")
def _(env):
    ref_out, ref = env.reference
    out = env.copy_of_reference()
    (out / "results.h5").unlink()  # the shard was never folded in
    victim = shards(out)[0]
    victim.write_bytes(victim.read_bytes()[: victim.stat().st_size // 2])
    proc = campaign("--config", env.tiny, "--out", out, "--workers", 1)
    assert proc.returncode == 0, proc.stderr[-400:]
    assert f"warning: case file {victim} is not a whole case" in proc.stderr
    assert "1 run, 2 skipped" in proc.stdout
    same(series(out), ref)


@case("store", "a corrupt results.h5 is moved aside and rebuilt, nothing rerun")
def _(env):
    _, ref = env.reference
    out = env.copy_of_reference()
    path = out / "results.h5"
    path.write_bytes(path.read_bytes()[:4096])
    proc = campaign("--config", env.tiny, "--out", out, "--workers", 1)
    assert proc.returncode == 0 and "results.h5 cannot be read" in proc.stderr, proc.stderr
    assert "0 run, 3 skipped" in proc.stdout
    same(series(out), ref)


@case("store", "a missing results.h5 is rebuilt from the case files")
def _(env):
    _, ref = env.reference
    out = env.copy_of_reference()
    (out / "results.h5").unlink()
    proc = campaign("--config", env.tiny, "--out", out, "--workers", 1)
    assert proc.returncode == 0 and "0 run, 3 skipped" in proc.stdout, proc.stderr[-300:]
    same(series(out), ref)


# -- high 2, medium 5: one writer, one campaign per folder ------------------------------------
@case("store", "a second campaign into a folder is refused, the first one's results intact")
def _(env):
    _, ref = env.reference
    out = env.copy_of_reference()
    other = toml(env.work / "other.toml", env.tiny.read_text().replace('"tiny"', '"other"'))
    user_error(
        campaign("--config", other, "--out", out),
        "holds the results of campaign 'tiny'",
        "--replace",
    )
    same(series(out), ref)


@case("store", "--replace moves the first campaign aside whole, nothing deleted")
def _(env):
    _, ref = env.reference
    out = env.copy_of_reference()
    other = toml(env.work / "other2.toml", env.tiny.read_text().replace('"tiny"', '"other"'))
    proc = campaign("--config", other, "--out", out, "--workers", 1, "--replace")
    assert proc.returncode == 0, proc.stderr[-300:]
    (moved,) = (out / "replaced").iterdir()
    same(series(moved), ref)
    assert len(shards(moved)) == 3


@case("store", "two runs at once: the second fails at once naming the first's PID")
def _(env):
    out = env.out("busy")
    first = started(env, out)
    try:
        live_tmp = out / "results.h5.cases" / "x.h5.1.deadbeef.tmp"
        live_tmp.write_bytes(b"a write in progress")
        t0 = time.monotonic()
        second = campaign("--config", env.long, "--out", out)
        MEASURED["second run refused after [s]"] = round(time.monotonic() - t0, 2)
        user_error(second, f"in use by another run (PID {first.pid}")
        assert live_tmp.exists(), "the second run deleted the live run's temporary file"
    finally:
        first.send_signal(signal.SIGTERM)
        first.wait(120)
    proc = campaign("--config", env.long, "--out", out, "--workers", 2)
    assert proc.returncode == 0, proc.stderr[-300:]
    assert not live_tmp.exists()  # cleaned by the next run holding the lock


# -- high 3: a lost Dask scheduler -----------------------------------------------------------
@case("scheduler", "a Dask scheduler killed mid-run: the run ends within the timeout")
def _(env):
    if shutil.which("dask") is None and not (Path(sys.executable).parent / "dask").exists():
        raise Skip("no dask command (pip install -e '.[distributed]')")
    dask = str(Path(sys.executable).parent / "dask")
    sched_file = env.work / "scheduler.json"
    sched = popen(
        [
            dask,
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(sched_file),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    worker = None
    try:
        wait_for(sched_file.exists, 60.0, "the scheduler file")
        address = json.loads(sched_file.read_text())["address"]
        worker = popen(
            [
                dask,
                "worker",
                "--scheduler-file",
                str(sched_file),
                "--nworkers",
                "1",
                "--nthreads",
                "1",
                "--no-dashboard",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        out = env.out("dask")
        timeout_s = 5.0
        cmd = [
            sys.executable,
            str(ROOT / "scripts" / "run_campaign.py"),
            "--config",
            str(env.long),
            "--out",
            str(out),
            "--scheduler",
            address,
            "--scheduler-timeout",
            str(timeout_s),
            "--no-progress",
        ]
        proc = popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        wait_for(lambda: shards(out), 180.0, "a case stored through Dask")
        sched.kill()
        t0 = time.monotonic()
        proc.wait(120)
        ended = time.monotonic() - t0
        stdout, stderr = proc.communicate(timeout=30)
        MEASURED["run ended after the scheduler died [s]"] = round(ended, 2)
        clean_fault(
            subprocess.CompletedProcess(cmd, proc.returncode, stdout, stderr),
            1,
            "lost the Dask scheduler",
        )
        assert ended < timeout_s + 30.0, f"ended after {ended:.1f} s"
        kept = len(shards(out))
        MEASURED["cases kept after the scheduler died"] = kept
        rerun = campaign("--config", env.long, "--out", out, "--workers", 2)
        assert rerun.returncode == 0, rerun.stderr[-300:]
        assert f"{kept} skipped" in rerun.stdout
    finally:
        del worker  # the scheduler and the worker (with its nanny's child) end with the case


# -- high 4: what crashed the report after every ride ----------------------------------------
@case("postproc", "one harmonic frequency: the report is written")
def _(env):
    t = toml(env.work / "one.toml", env.tiny.read_text().replace("[1.5, 2.0, 3.0]", "[2.0]"))
    out = env.out("one")
    proc = campaign("--config", t, "--out", out, "--workers", 1)
    assert proc.returncode == 0 and (out / "report.html").exists(), proc.stderr[-300:]


@case("postproc", "an input at the output Nyquist frequency is refused before any ride")
def _(env):
    t = toml(env.work / "nyq.toml", env.tiny.read_text().replace("[1.5, 2.0, 3.0]", "[50.0]"))
    user_error(campaign("--config", t, "--out", env.out()), "Nyquist", "50 Hz")


@case("postproc", "a 1 s random ride is refused before any ride")
def _(env):
    t = toml(
        env.work / "r1.toml",
        'name = "r"\nvehicles = ["base"]\nspeeds_m_s = [12.0]\n[random]\nduration_s = 1.0\n',
    )
    user_error(campaign("--config", t, "--out", env.out()), "random.duration_s = 1.0")


@case("postproc", "a vehicle name containing '/' is refused before any ride")
def _(env):
    v = env.work / "slash.toml"
    v.write_text(BASE_TOML.replace('name = "base"', 'name = "a/b"'))
    t = toml(env.work / "slash_c.toml", env.tiny.read_text().replace('["base"]', f'["{v}"]'))
    user_error(campaign("--config", t, "--out", env.out()), "vehicle name = 'a/b'")


# -- medium 6: workers ------------------------------------------------------------------------
@case("workers", "kill -9 of a worker from outside: its case is retried, the run completes")
def _(env):
    out = env.out("killw")
    proc = started(env, out)
    worker = workers_of(proc.pid)[0]
    worker.kill()
    proc.wait(600)
    stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 0, stderr[-400:]
    assert len(series(out)) == len(shards(out)) == env.n_long


@case("workers", "a case that kills every worker it runs in: exit 1, listed, the rest stored")
def _(env):
    from porpoise.sim import load_campaign

    victim = load_campaign(env.tiny).cases()[1].label
    code = (
        "import sys, fault_helpers;"
        "from porpoise.scripts import run_campaign as rc;"
        f"control = fault_helpers.arm(always=[{victim!r}]);"
        "rc.run_campaign.__kwdefaults__['fn'] = fault_helpers.dying_task;"
        "status = rc.main(sys.argv[1:]); control.unlink(); sys.exit(status)"
    )
    out = env.out("dies")
    pythonpath = os.pathsep.join([str(ROOT / "tests"), os.environ.get("PYTHONPATH", "")])
    proc = run(
        [
            sys.executable,
            "-c",
            code,
            "--config",
            str(env.tiny),
            "--out",
            str(out),
            "--workers",
            "2",
            "--no-progress",
        ],
        env=dict(os.environ, PYTHONPATH=pythonpath),
    )
    clean_fault(proc, 1, f"FAILED {victim}: WorkerDied", "1 case(s) failed")
    assert len(shards(out)) == 2


@case("workers", "kill -9 of the main process: no process left after 10 s, rerun identical")
def _(env):
    out = env.out("kill9")
    proc = started(env, out)
    procs = tree(proc.pid)
    proc.kill()
    proc.wait(60)
    # Orphans would hold the output pipes: count them before reading those.
    MEASURED["processes gone after kill -9 of main [s]"] = round(gone_after(procs, 10.0), 2)
    proc.communicate(timeout=30)
    rerun = campaign("--config", env.long, "--out", out, "--workers", 2)
    assert rerun.returncode == 0, rerun.stderr[-300:]
    ref = env.out("kill9ref")
    assert campaign("--config", env.long, "--out", ref, "--workers", 2).returncode == 0
    same(series(out), series(ref))


@case("workers", "SIGTERM of the main process: exit 143, one line, finished cases kept")
def _(env):
    out = env.out("term")
    proc = started(env, out)
    procs = tree(proc.pid)
    proc.send_signal(signal.SIGTERM)
    proc.wait(120)
    MEASURED["processes gone after SIGTERM of main [s]"] = round(gone_after(procs, 10.0), 2)
    stdout, stderr = proc.communicate(timeout=30)
    clean_fault(
        subprocess.CompletedProcess([], proc.returncode, stdout, stderr), 143, "stopped by SIGTERM"
    )
    assert len(series(out)) == len(shards(out)) >= 1


@case("workers", "a crash (SIGSEGV) of the main process: no process left after 10 s")
def _(env):
    out = env.out("segv")
    proc = started(env, out)
    procs = tree(proc.pid)
    proc.send_signal(signal.SIGSEGV)
    proc.wait(60)
    MEASURED["processes gone after a crash of main [s]"] = round(gone_after(procs, 10.0), 2)
    proc.communicate(timeout=30)


# -- medium 7: a full disk -------------------------------------------------------------------
@case("disk", "a real full disk (100 KiB tmpfs): one message, no segfault, resumable")
def _(env):
    if shutil.which("unshare") is None:
        raise Skip("no unshare command for a private tmpfs")
    probe = run(["unshare", "--mount", "--map-root-user", "true"])
    private = ["unshare", "--mount"] + ([] if os.geteuid() == 0 else ["--map-root-user"])
    if probe.returncode != 0 and os.geteuid() != 0:
        raise Skip("no private mount namespace here (unshare refused)")
    logs = env.out("disklogs")
    logs.mkdir()
    mnt = env.out("mnt")
    mnt.mkdir()
    py = sys.executable
    script_path = ROOT / "scripts" / "run_campaign.py"
    body = f"""
        set -u
        mount -t tmpfs -o size=100k tmpfs {mnt} || exit 99
        {py} {script_path} --config {env.tiny} --out {mnt}/out --workers 1 --no-progress \
            > {logs}/first.out 2> {logs}/first.err; echo $? > {logs}/first.rc
        ls {mnt}/out/results.h5.cases > {logs}/first.ls 2>&1
        find {mnt} -name '*.tmp' > {logs}/first.tmp
        mount -o remount,size=50m {mnt}
        {py} {script_path} --config {env.tiny} --out {mnt}/out --workers 1 --no-progress \
            > {logs}/second.out 2> {logs}/second.err; echo $? > {logs}/second.rc
        cp {mnt}/out/results.h5 {logs}/results.h5
    """
    done = run([*private, "sh", "-c", textwrap.dedent(body)], timeout=900)
    if done.returncode == 99:
        raise Skip("tmpfs cannot be mounted here")
    first = subprocess.CompletedProcess(
        [],
        int((logs / "first.rc").read_text()),
        (logs / "first.out").read_text(),
        (logs / "first.err").read_text(),
    )
    clean_fault(first, 1, "no space left on the disk", "rerun the same command")
    assert not (logs / "first.tmp").read_text().strip(), "a *.tmp was left behind"
    MEASURED["cases stored on the full disk"] = len((logs / "first.ls").read_text().split())
    assert int((logs / "second.rc").read_text()) == 0, (logs / "second.err").read_text()[-300:]
    res = logs / "res"
    res.mkdir()
    shutil.copy(logs / "results.h5", res / "results.h5")
    same(series(res), env.reference[1])


# -- medium 8, 9: names ------------------------------------------------------------------------
@case("names", "campaign name '../../x' without --out: refused, nothing written")
def _(env):
    cwd = env.out("cwd")
    cwd.mkdir()
    t = toml(cwd / "up.toml", env.tiny.read_text().replace('"tiny"', '"../../x"'))
    user_error(campaign("--config", t, cwd=cwd), "name = '../../x' is not allowed")
    assert [p.name for p in cwd.iterdir()] == ["up.toml"]


@case("names", "an absolute campaign name: refused")
def _(env):
    t = toml(env.work / "abs.toml", env.tiny.read_text().replace('"tiny"', f'"{env.work}/abs"'))
    user_error(campaign("--config", t), "is not allowed; allowed: a file name")


@case("names", "two vehicles of one name: refused")
def _(env):
    v = env.work / "heavy.toml"
    v.write_text(BASE_TOML.replace("11053.0", "12000.0"))
    t = toml(env.work / "dup.toml", env.tiny.read_text().replace('["base"]', f'["base", "{v}"]'))
    user_error(campaign("--config", t, "--out", env.out()), "two vehicles named 'base'")


@case("names", "the same vehicle listed twice: refused")
def _(env):
    t = toml(env.work / "dup2.toml", env.tiny.read_text().replace('["base"]', '["base", "base"]'))
    user_error(campaign("--config", t, "--out", env.out()), "listed twice")


# -- medium 10: the budget ------------------------------------------------------------------
def _budget(env, name: str, body: str, needle: str) -> None:
    t = toml(env.work / f"{name}.toml", f'name = "{name}"\nvehicles = ["base"]\n' + body)
    t0 = time.monotonic()
    proc = campaign("--config", t, "--out", env.out(), timeout=120)
    MEASURED[f"budget refusal of {name} [s]"] = round(time.monotonic() - t0, 2)
    user_error(proc, "over budget", needle, "--force")


@case("budget", "speeds_m_s = [1e-6] (3e6 s per case): refused")
def _(env):
    _budget(env, "slow", "speeds_m_s = [1e-6]\n[harmonic]\nfrequencies_hz = [1.0]\n", "simulates")


@case("budget", "steady_s = 1e9: refused")
def _(env):
    _budget(
        env,
        "steady",
        "speeds_m_s = [5.0]\n[harmonic]\nfrequencies_hz = [1.0]\nsteady_s = 1e9\n",
        "simulates",
    )


@case("budget", "random duration_s = 1e9: refused")
def _(env):
    _budget(env, "long_random", "speeds_m_s = [5.0]\n[random]\nduration_s = 1e9\n", "memory")


@case("budget", "random min_wavelength_m = 1e-7: refused")
def _(env):
    _budget(env, "fine", "speeds_m_s = [5.0]\n[random]\nmin_wavelength_m = 1e-7\n", "memory")


@case("budget", "a 1 000 000-case campaign: refused at once")
def _(env):
    speeds = ", ".join(f"{v:.4f}" for v in np.linspace(1.0, 12.0, 1000))
    freqs = ", ".join(f"{f:.5f}" for f in np.linspace(4.0, 5.0, 1000))
    _budget(
        env,
        "million",
        f"speeds_m_s = [{speeds}]\n[harmonic]\nfrequencies_hz = [{freqs}]\n",
        "1000000 cases",
    )


# -- medium 11: divergence -------------------------------------------------------------------
@case("divergence", "a 1 % grade measured road is not a divergence")
def _(env):
    x = np.arange(0.0, 400.0, 0.1)
    path = env.work / "grade.csv"
    np.savetxt(
        path,
        np.column_stack([x, 0.01 * x]),
        delimiter=",",
        header="distance_m,height_m",
        comments="",
    )
    proc = script("ride", "--road", path, "--speed", 10, "--duration", 30)
    assert proc.returncode == 0, proc.stderr[-300:]


@case("divergence", "a = 0: the vehicle cannot stand, the input is named, not the step")
def _(env):
    v = env.work / "a0.toml"
    v.write_text(BASE_TOML.replace("distance_m = 1.475", "distance_m = 0.0"))
    user_error(
        script("ride", "--vehicle", v, "--duration", 10),
        "argument --road",
        "cannot stand on both axles",
        "not the time step",
    )


@case("divergence", "c = 1e9: too stiff for the step, refused before the ride with its mode")
def _(env):
    v = env.work / "c9.toml"
    v.write_text(BASE_TOML.replace("11400.0", "1e9"))
    user_error(
        script("ride", "--vehicle", v, "--duration", 10),
        "argument --timestep",
        "overdamped mode (the tyre damping)",
        "allowed: --timestep <=",
    )


@case("divergence", "a MuJoCo warning is reported at its step, no MUJOCO_LOG.TXT")
def _(env):
    cwd = env.out("mjlog")
    cwd.mkdir()
    code = textwrap.dedent("""\
        import dataclasses
        from porpoise.models import load_vehicle
        from porpoise.roads import HarmonicRoad
        from porpoise.sim import RideConfig, RideDivergedError, run_ride
        v = load_vehicle("base")
        v = dataclasses.replace(v, front=dataclasses.replace(v.front, tyre_damping_n_s_m=1e12))
        try:
            run_ride(RideConfig(v, HarmonicRoad.from_frequency(1.0, 5.0, 0.015), 5.0, 150.0,
                                200.0, 5e-3))
        except RideDivergedError as e:
            print(e.step, e.check)
        """)
    proc = run([sys.executable, "-c", code], cwd=cwd)
    step = int(proc.stdout.split()[0])
    MEASURED["MuJoCo-warning divergence reported at step"] = step
    assert step < 20_000 and "MuJoCo warning" in proc.stdout, proc.stdout
    assert not (cwd / "MUJOCO_LOG.TXT").exists()


# -- low: one-line errors, files, scheduler options ----------------------------------------
def _bad_files(env) -> dict:
    d = env.work / "files"
    if not d.exists():
        d.mkdir()
        (d / "binary.toml").write_bytes(b"\xff\xfe\x00bad")
        (d / "folder.toml").mkdir()
        (d / "afile").write_text("x")
    return {"binary": d / "binary.toml", "folder": d / "folder.toml", "afile": d / "afile"}


LOW_BAD = [
    ("ride", ["--speed", "nan"], "--speed"),
    ("ride", ["--duration", "0"], "--duration"),
    ("ride", ["--timestep", "-1"], "--timestep"),
    ("ride", ["--output-rate", "7"], "output"),
    ("ride", ["--vehicle", "nosuch"], "--vehicle"),
    ("ride", ["--road", "nosuch.csv"], "--road"),
    ("ride", ["--out", "/nonexistent/x.h5"], "--out"),
    ("ride", ["--vehicle", "{binary}"], "--vehicle"),
    ("ride", ["--vehicle", "{folder}"], "--vehicle"),
    ("linear_study", ["--vehicle", "nosuch"], "--vehicle"),
    ("linear_study", ["--out", "{afile}/x"], "--out"),
    ("sensitivity", ["--vehicle", "nosuch"], "--vehicle"),
    ("sensitivity", ["--out", "{afile}/x"], "--out"),
    ("run_campaign", ["--config", "{folder}"], "--config"),
    ("run_campaign", ["--config", "{binary}"], "--config"),
    ("run_campaign", ["--scheduler", ""], "--scheduler"),
    ("run_campaign", ["--scheduler", "localhost:8786"], "--scheduler"),
    ("run_campaign", ["--scheduler", "tcp://127.0.0.1:0"], "--scheduler"),
    ("run_campaign", ["--scheduler-timeout", "-5"], "--scheduler-timeout"),
    ("run_campaign", ["--scheduler-timeout", "nan"], "--scheduler-timeout"),
    ("run_campaign", ["--scheduler-timeout", "inf"], "--scheduler-timeout"),
    ("run_campaign", ["--workers", "0"], "--workers"),
    ("run_campaign", ["--quick", "--out", "{afile}/x"], "--out"),
]


def _low(name, args, option):
    def check(env):
        files = _bad_files(env)
        argv = [a.format(**files) for a in args]
        t0 = time.monotonic()
        proc = script(name, *argv, cwd=env.work, timeout=120)
        assert time.monotonic() - t0 < 60.0
        user_error(proc, option)

    return check


for _name, _args, _option in LOW_BAD:
    case("cli", f"{_name}.py {' '.join(_args) or repr('')}: one line, exit 2")(
        _low(_name, _args, _option)
    )


@case("warnings", "a 0.05 s step warns (one line) and the campaign runs")
def _(env):
    t = toml(
        env.work / "coarse.toml",
        env.tiny.read_text().replace(
            "speeds_m_s = [8.0]", "speeds_m_s = [8.0]\ntimestep_s = 0.05\noutput_rate_hz = 20.0"
        )
        + "[postproc]\nband_hi_hz = 8.0\n",
    )
    proc = campaign("--config", t, "--out", env.out(), "--workers", 1)
    assert proc.returncode == 0, proc.stderr[-300:]
    assert "warning:" in proc.stderr and "steps per period" in proc.stderr


@case("warnings", "a 400 Hz input at 1 ms warns (ride.py)")
def _(env):
    # 24 % of its amplitude held away over the steps, below the 500 Hz Nyquist frequency of
    # the 1 kHz output (at or above it the input is refused: nothing to fit).
    proc = script("ride", "--frequency", 400, "--output-rate", 1000, "--quick")
    assert proc.returncode == 0 and "24.3 % of its amplitude is lost" in proc.stderr, proc.stderr[
        -300:
    ]


@case("warnings", "k = 1e9 warns that the step resolves the tyre mode coarsely")
def _(env):
    v = env.work / "k9.toml"
    v.write_text(BASE_TOML.replace("1.1e6", "1e9"))
    proc = script("ride", "--vehicle", v, "--quick")
    assert proc.returncode == 0 and "steps per period" in proc.stderr, proc.stderr[-300:]


@case("files", "results.h5 and the case files are 0644 like every other output")
def _(env):
    out, _ = env.reference
    modes = {oct(p.stat().st_mode & 0o777) for p in [out / "results.h5", *shards(out)]}
    others = {oct((out / n).stat().st_mode & 0o777) for n in ("summary.csv", "report.html")}
    assert modes == others, (modes, others)


# -- the harness -------------------------------------------------------------------------------
def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--quick", action="store_true", help="the tiny campaigns (a few minutes)")
    p.add_argument("--only", help="run only the categories named here (comma-separated)")
    args = p.parse_args(argv)
    only = set(args.only.split(",")) if args.only else None
    counts = defaultdict(lambda: defaultdict(int))
    failed = []
    t_all = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="porpoise-faults-") as tmp:
        env = Env(Path(tmp), args.quick)
        for category, what, fn in CASES:
            if only and category not in only:
                continue
            counts[category]["tried"] += 1
            t0 = time.monotonic()
            try:
                fn(env)
            except Skip as why:
                counts[category]["skipped"] += 1
                status = f"skipped ({why})"
            except Exception as exc:  # noqa: BLE001 - every case is reported, the rest go on
                counts[category]["failed"] += 1
                text = " ".join(str(exc).split()) or type(exc).__name__
                where = traceback.extract_tb(exc.__traceback__)[-1]
                failed.append(f"[{category}] {what}: {text[:300]} (line {where.lineno})")
                status = "FAILED"
            else:
                counts[category]["passed"] += 1
                status = "ok"
            finally:
                _end_spawned()
            print(f"{status:8s} {time.monotonic() - t0:6.1f} s  [{category}] {what}", flush=True)
    print(f"\n{'category':12s} {'tried':>5s} {'passed':>6s} {'failed':>6s} {'skipped':>7s}")
    total = defaultdict(int)
    for category, c in counts.items():
        print(f"{category:12s} {c['tried']:5d} {c['passed']:6d} {c['failed']:6d} {c['skipped']:7d}")
        for k, v in c.items():
            total[k] += v
    print(
        f"{'all':12s} {total['tried']:5d} {total['passed']:6d} {total['failed']:6d} "
        f"{total['skipped']:7d}   ({time.monotonic() - t_all:.0f} s)"
    )
    if MEASURED:
        print("\nmeasured:")
        for k, v in MEASURED.items():
            print(f"  {k}: {v}")
    for line in failed:
        print(f"FAILED {line}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
