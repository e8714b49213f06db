"""The store never loses work (issue 9, items 1, 2, 5, 7): faults injected on tiny campaigns.

- a truncated or corrupt case file is moved aside with a warning naming it and its case runs
  again; a corrupt or missing results.h5 is rebuilt from the case files;
- one writer per folder (an OS lock naming the holder's PID), temporary files cleaned only
  under it; a second campaign in a folder is refused unless replace=True, and then the first
  one's results are moved aside, never deleted;
- a full disk (ENOSPC, simulated at the writer) is one clear error that keeps every case
  already stored, and the rerun completes the campaign with the same numbers;
- results.h5 and the case files are written 0644 (the umask), like every other output.
"""

import errno
import os
import subprocess
import sys
import warnings
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import ROOT

import porpoise.sim.store as store_module
from porpoise.sim import (
    FolderBusyError,
    OtherCampaignError,
    ResultsStore,
    StoreFullError,
    StoreWarning,
    parse_campaign,
    run_campaign,
)

# Three rides of 1-3 s: a tiny campaign (about 1 s serial).
TINY = {
    "name": "tiny",
    "vehicles": ["base"],
    "speeds_m_s": [8.0],
    "output_rate_hz": 100.0,
    "harmonic": {"frequencies_hz": [1.5, 2.0, 3.0], "settle_s": 0.5, "steady_s": 2.7},
}


def _series(path: Path) -> dict:
    with h5py.File(path, "r") as f:
        return {
            k: {n: g[n][()] for n in g if isinstance(g[n], h5py.Dataset)}
            for k, g in f["cases"].items()
        }


def _same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for key in a:
        for name in a[key]:
            assert np.array_equal(a[key][name], b[key][name]), (key, name)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The tiny campaign run once, undisturbed: (config, series of results.h5)."""
    cfg = parse_campaign(TINY)
    out = tmp_path_factory.mktemp("reference")
    run = run_campaign(cfg, ResultsStore(out), progress=False)
    assert run.n_run == 3 and not run.failures
    return cfg, _series(out / "results.h5")


def _fresh(tmp_path, reference) -> ResultsStore:
    cfg, _ = reference
    store = ResultsStore(tmp_path / "out")
    run_campaign(cfg, store, progress=False)
    return store


def test_truncated_case_file_is_moved_aside_and_its_case_runs_again(tmp_path, reference):
    # Main counted a truncated shard as finished, then every rerun crashed in consolidate
    # with "truncated file" naming no file. Here: a shard cut to half (a kill during a
    # copy, a full disk) and another with a flipped byte in its data, both written after the
    # last consolidation (no copy in results.h5).
    cfg, expected = reference
    store = _fresh(tmp_path, reference)
    shards = sorted(store.case_dir.glob("*.h5"))
    assert len(shards) == 3  # the shards are kept: they are the truth
    store.path.unlink()
    cut, flipped = shards[0], shards[1]
    data = cut.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    raw = bytearray(flipped.read_bytes())
    raw[-200] ^= 0xFF  # in the last dataset's chunks, not in the superblock
    flipped.write_bytes(bytes(raw))
    with pytest.warns(StoreWarning) as record:
        again = run_campaign(cfg, ResultsStore(store.out_dir), progress=False)
    messages = " ".join(str(w.message) for w in record)
    assert f"case file {cut} is not a whole case" in messages
    assert f"case file {flipped} is not a whole case" in messages
    assert messages.count("its case runs again") == 2
    assert (cut.parent / f"{cut.name}.corrupt").exists()
    assert (flipped.parent / f"{flipped.name}.corrupt").exists()
    assert (again.n_run, again.n_skipped) == (2, 1) and not again.failures
    _same(_series(store.path), expected)  # bit for bit the undisturbed run


def test_corrupt_case_file_with_a_copy_in_results_is_restored(tmp_path, reference):
    cfg, expected = reference
    store = _fresh(tmp_path, reference)
    cut = sorted(store.case_dir.glob("*.h5"))[0]
    cut.write_bytes(cut.read_bytes()[:1000])
    with pytest.warns(StoreWarning, match="restored from its checked copy in results.h5"):
        again = run_campaign(cfg, ResultsStore(store.out_dir), progress=False)
    assert again.n_run == 0 and ResultsStore(store.out_dir).pending_keys() == set(expected)
    _same(_series(store.path), expected)


def test_corrupt_or_missing_results_file_is_rebuilt_from_the_case_files(tmp_path, reference):
    cfg, expected = reference
    store = _fresh(tmp_path, reference)
    data = store.path.read_bytes()
    store.path.write_bytes(data[: len(data) // 3])
    with pytest.warns(StoreWarning, match="results.h5 cannot be read; moved aside"):
        again = run_campaign(cfg, ResultsStore(store.out_dir), progress=False)
    assert again.n_run == 0 and (store.out_dir / "results.h5.corrupt").exists()
    _same(_series(store.path), expected)
    # Missing: rebuilt too, nothing rerun (main deleted the case files once folded in, so a
    # lost results.h5 lost every case).
    store.path.unlink()
    again = run_campaign(cfg, ResultsStore(store.out_dir), progress=False)
    assert again.n_run == 0
    _same(_series(store.path), expected)


def test_results_are_written_0644_like_every_other_output(tmp_path, reference):
    store = _fresh(tmp_path, reference)
    umask = os.umask(0)
    os.umask(umask)
    for p in [store.path, *store.case_dir.glob("*.h5")]:
        assert p.stat().st_mode & 0o777 == 0o666 & ~umask, p


def test_second_campaign_in_a_folder_is_refused_unless_replace(tmp_path, reference, capsys):
    # Main: the second campaign ran and consolidate(keep_keys=...) dropped the first one's
    # cases (60 became 2); both crashed with a KeyError when run at once.
    cfg, expected = reference
    store = _fresh(tmp_path, reference)
    other = parse_campaign(TINY | {"name": "other", "speeds_m_s": [9.0]})
    with pytest.raises(OtherCampaignError, match="holds the results of campaign 'tiny'") as err:
        run_campaign(other, ResultsStore(store.out_dir), progress=False)
    # The API's hint is its keyword, the script's its flag (it read "--replace (replace=True)").
    assert "or replace=True to move" in str(err.value) and "--replace" not in str(err.value)
    from porpoise.scripts import run_campaign as script

    toml = tmp_path / "other.toml"
    toml.write_text(
        'name = "other"\nvehicles = ["base"]\nspeeds_m_s = [9.0]\n[harmonic]\n'
        "frequencies_hz = [1.5, 2.0, 3.0]\nsteady_s = 2.7\n"
    )
    with pytest.raises(SystemExit) as stop:
        script.main(["--config", str(toml), "--out", str(store.out_dir), "--no-progress"])
    line = capsys.readouterr().err
    assert stop.value.code == 2 and len(line.splitlines()) == 1, line
    assert (
        "argument --out: " in line
        and "or --replace to move the results of campaign 'tiny' aside" in line
    )
    assert "replace=True" not in line
    _same(_series(store.path), expected)  # untouched
    run = run_campaign(other, ResultsStore(store.out_dir), progress=False, replace=True)
    assert run.n_run == 3 and run.replaced.parent == store.out_dir / "replaced"
    # Nothing deleted: the first campaign's results and case files moved aside whole.
    _same(_series(run.replaced / "results.h5"), expected)
    assert len(list((run.replaced / "results.h5.cases").glob("*.h5"))) == 3
    assert set(_series(store.path)) == {c.key for c in other.cases()}


def test_one_writer_per_folder_names_the_holder_and_keeps_its_files(tmp_path, reference):
    cfg, _ = reference
    store = ResultsStore(tmp_path / "held")
    live_tmp = store.case_dir / "abc.h5.123.deadbeef.tmp"  # a write of the live run
    with store.locked():
        live_tmp.write_bytes(b"being written")
        with pytest.raises(FolderBusyError, match=f"PID {os.getpid()}"):
            ResultsStore(store.out_dir).locked().__enter__()
        # The command line: one line naming the holder, exit 2, before any ride.
        proc = subprocess.run(
            [
                sys.executable,
                str(ROOT / "scripts" / "run_campaign.py"),
                "--quick",
                "--out",
                str(store.out_dir),
                "--no-progress",
            ],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert proc.returncode == 2, proc.stderr
        assert f"is in use by another run (PID {os.getpid()}" in proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1
        assert live_tmp.exists()  # main deleted every *.tmp of a live run at start
        assert not list(store.case_dir.glob("*.h5"))
    # Released: the next run takes the folder and cleans the dead write's file.
    run_campaign(cfg, ResultsStore(store.out_dir), progress=False)
    assert not live_tmp.exists()


def test_full_disk_is_one_clear_error_and_the_rerun_completes(tmp_path, reference, monkeypatch):
    # ENOSPC simulated in HDF5 itself: every file created after the first two fails as a
    # full disk does. Main: tracebacks, a stale *.tmp, and on a real full disk a
    # segmentation fault (benchmarks/fault_injection.py fills a real tmpfs).
    cfg, expected = reference
    real = h5py.File
    created = []

    def full_after_two(name, mode="r", *args, **kwargs):
        if mode in ("w", "w-", "x"):
            if len(created) >= 2:
                raise OSError(errno.ENOSPC, "Unable to create file (No space left on device)")
            created.append(name)
        return real(name, mode, *args, **kwargs)

    monkeypatch.setattr(h5py, "File", full_after_two)
    store = ResultsStore(tmp_path / "full")
    with pytest.raises(StoreFullError) as err:
        run_campaign(cfg, store, progress=False)
    text = str(err.value)
    assert "no space left on the disk" in text and "2 of this run's 3 case(s) are stored" in text
    assert "rerun the same command" in text
    assert len(list(store.case_dir.glob("*.h5"))) == 2 and not list(store.out_dir.rglob("*.tmp"))
    monkeypatch.setattr(h5py, "File", real)
    again = run_campaign(cfg, ResultsStore(store.out_dir), progress=False)
    assert (again.n_run, again.n_skipped) == (1, 2)
    _same(_series(store.path), expected)


def test_full_disk_at_the_writer_names_the_file(tmp_path, reference, monkeypatch):
    # The other place a full disk shows: the plain write of a finished file's bytes.
    cfg, _ = reference
    real = store_module.write_atomic

    def full(target, data):
        if target.name != "results.h5":
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(target))
        real(target, data)

    monkeypatch.setattr(store_module, "write_atomic", full)
    with pytest.raises(StoreFullError, match=r"No space left on device writing .*\.h5\)"):
        run_campaign(cfg, ResultsStore(tmp_path / "full"), progress=False)


def test_results_of_the_old_format_are_adopted(tmp_path, reference):
    # A folder written by main (format 1): cases only in results.h5, shards deleted. The
    # first run holding the lock gives each its shard; nothing runs again.
    cfg, expected = reference
    store = _fresh(tmp_path, reference)
    for p in store.case_dir.glob("*.h5"):
        p.unlink()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = run_campaign(cfg, ResultsStore(store.out_dir), progress=False)
    assert again.n_run == 0 and len(list(store.case_dir.glob("*.h5"))) == 3
    _same(_series(store.path), expected)


def test_a_case_image_is_sealed_as_its_file_reads_back(tmp_path):
    # case_image hashes the series as written (not re-opened and decompressed) and lists
    # them without opening each: its checksum and "datasets" must be what verification
    # computes from the file, for every dtype a case holds (float, bool, int), and a flipped
    # value must still show.
    import io
    import json

    from porpoise.sim.shards import digest, shard_reason
    from porpoise.sim.store import case_image

    rng = np.random.default_rng(3)
    series = {
        "t_s": np.arange(300) * 0.01,
        "pitch_rad": rng.normal(size=300),
        "in_contact": rng.random((300, 2)) > 0.1,
        "counts": np.arange(80, dtype=np.int64),
        "final_state": rng.normal(size=14),
    }
    attrs = {"kind": "harmonic", "speed_m_s": 8.0, "n": 3, "steady": True, "stop": {"rule": None}}
    image = case_image(attrs, series, {"t_s": "s", "pitch_rad": "rad"}, "tiny")
    path = tmp_path / "case.h5"
    path.write_bytes(image)
    assert shard_reason(path) is None
    with h5py.File(io.BytesIO(image), "r") as f:
        g = f["case"]
        assert json.loads(g.attrs["datasets"]) == sorted(series)
        assert g.attrs["sha256"] == digest(g) == digest(g, series)
        flipped = dict(series, in_contact=~series["in_contact"])
        assert digest(g, flipped) != g.attrs["sha256"]


def test_case_files_hold_what_h5pys_high_level_calls_store(tmp_path):
    # write_case_group goes through h5py's low-level calls for speed; what it stores must be
    # what group.attrs[...] = value and create_dataset(...) store: the same values, types
    # (a str attribute a variable-length UTF-8 string, bool h5py's enum), filters and chunks.
    import io
    import json

    from porpoise.sim.store import write_case_group

    rng = np.random.default_rng(5)
    series = {
        "t_s": np.arange(500) * 0.01,
        "road_m": rng.normal(size=(500, 2)),
        "in_contact": rng.random((500, 2)) > 0.2,
        "final_state": rng.normal(size=14),
        "n": np.arange(70, dtype=np.int64),
    }
    attrs = {"kind": "harmonic", "speed_m_s": 8.0, "seed": 3, "steady": True}
    attrs |= {"f": np.float64(1.5), "none": None, "liftoff": {"a": [1, 2]}, "label": "V=8 é"}
    units = {"t_s": "s", "road_m": "m"}

    def reference(g):
        for name, value in attrs.items():
            if isinstance(value, dict):
                value = json.dumps(value, sort_keys=True)
            g.attrs[name] = "none" if value is None else value
        for name, arr in series.items():
            kw = {}
            if arr.size >= 64:
                kw = dict(compression="gzip", compression_opts=1, shuffle=True, chunks=arr.shape)
            ds = g.create_dataset(name, data=arr, **kw)
            if name in units:
                ds.attrs["units"] = units[name]

    def described(fill):
        buf = io.BytesIO()
        with h5py.File(buf, "w") as f:
            fill(f.create_group("case"))
        out = {}
        with h5py.File(io.BytesIO(buf.getvalue()), "r") as f:
            g = f["case"]
            for obj in [g] + [g[n] for n in g]:
                for k in obj.attrs:
                    t = obj.attrs.get_id(k).get_type()
                    v = obj.attrs[k]
                    cset = t.get_cset() if isinstance(t, h5py.h5t.TypeStringID) else None
                    out[obj.name, k] = (repr(v), type(v), type(t), t.get_size(), cset)
            for n in g:
                d = g[n]
                out[n] = (d[()].tobytes(), d.dtype, d.shape, d.chunks, d.compression,
                          d.compression_opts, d.shuffle, type(d.id.get_type()),
                          d.id.get_storage_size())  # fmt: skip
        return out

    ours = described(lambda g: write_case_group(g, attrs, series, units))
    assert ours == described(reference)
    assert ours["/case", "label"][4] == h5py.h5t.CSET_UTF8
    with pytest.raises(TypeError, match="attribute bad"):
        with h5py.File(tmp_path / "x.h5", "w") as f:
            write_case_group(f.create_group("case"), {"bad": object()}, {}, {})
