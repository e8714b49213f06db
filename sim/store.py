"""The campaign results store: one HDF5 file per campaign, resumable and crash-safe.

Layout of ``DIR/results.h5`` (plain arrays and attributes; no pickles, readable with h5py
alone; documented in ``docs/results_hdf5.md``)::

    /                      attrs: campaign (JSON), format_version, code_version
    /cases/<key>/          one group per case; <key> = sha256 of what determines the case
        attrs:  label, kind, config (JSON of the case), code_version, and scalar results
        <name>             time series datasets (gzip), each with a "units" attribute
        derived/           post-processing results (written by postproc)
    /summary/              campaign tables (written by postproc), one dataset per column

Crash safety. A finished case is first written to its own small file
``DIR/results.h5.cases/<key>.h5`` through a temporary name and an atomic ``os.replace``, so a
kill at any moment leaves either the whole case or nothing. ``results.h5`` itself is only
ever replaced atomically by a new complete file (:meth:`ResultsStore.consolidate`), which
folds the finished case files in; so it always stays readable, and a rerun finds every case
that finished, in ``results.h5`` or in a case file.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import h5py
import numpy as np

from .version import code_version

__all__ = ["FORMAT_VERSION", "ResultsStore", "code_version"]

FORMAT_VERSION = 1


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _atomic_h5(target: Path, fill) -> None:
    """Write an HDF5 file through a temporary name, fsync it, and rename it onto ``target``."""
    fd, tmp = tempfile.mkstemp(prefix=target.name + ".", suffix=".tmp", dir=target.parent)
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            fill(f)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, target)
        _fsync_dir(target.parent)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_case_group(group: h5py.Group, attrs: dict, series: dict, units: dict) -> None:
    """Fill an HDF5 group with a case: scalar/str/JSON attributes and compressed series."""
    for name, value in attrs.items():
        if isinstance(value, dict | list | tuple):
            group.attrs[name] = json.dumps(value, sort_keys=True)
        elif value is None:
            group.attrs[name] = "none"
        else:
            group.attrs[name] = value
    for name, arr in series.items():
        arr = np.asarray(arr)
        kw = {}
        if arr.size >= 64:
            kw = {"compression": "gzip", "compression_opts": 4, "shuffle": True, "chunks": True}
        ds = group.create_dataset(name, data=arr, **kw)
        if name in units:
            ds.attrs["units"] = units[name]


class ResultsStore:
    """The results of one campaign in ``out_dir/results.h5``.

    Parameters
    ----------
    out_dir : path
        Output directory (created if missing).
    """

    def __init__(self, out_dir: str | Path):
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.out_dir / "results.h5"
        self.case_dir = self.out_dir / "results.h5.cases"
        self.case_dir.mkdir(exist_ok=True)
        for stale in self.case_dir.glob("*.tmp"):  # a write that a kill interrupted
            stale.unlink(missing_ok=True)
        for stale in self.out_dir.glob("results.h5.*.tmp"):
            stale.unlink(missing_ok=True)

    # -- what is there ------------------------------------------------------------------
    def consolidated_keys(self) -> set[str]:
        if not self.path.exists():
            return set()
        with h5py.File(self.path, "r") as f:
            return set(f["cases"].keys()) if "cases" in f else set()

    def pending_keys(self) -> set[str]:
        """Finished cases not yet folded into ``results.h5``."""
        return {p.stem for p in self.case_dir.glob("*.h5")}

    def finished_keys(self) -> set[str]:
        """Every case whose result is safely on disk."""
        return self.consolidated_keys() | self.pending_keys()

    def read_series(self, key: str, name: str) -> np.ndarray:
        """One stored dataset of a finished case (from its case file or ``results.h5``)."""
        shard = self.case_dir / f"{key}.h5"
        if shard.exists():
            with h5py.File(shard, "r") as f:
                return f["case"][name][()]
        with h5py.File(self.path, "r") as f:
            return f["cases"][key][name][()]

    def read_attrs(self, key: str) -> dict:
        """The attributes of a finished case (JSON values as stored, i.e. as text)."""
        shard = self.case_dir / f"{key}.h5"
        if shard.exists():
            with h5py.File(shard, "r") as f:
                return dict(f["case"].attrs)
        with h5py.File(self.path, "r") as f:
            return dict(f["cases"][key].attrs)

    # -- reading ------------------------------------------------------------------------
    def read_cases(self, keys, names=None):
        """Yield ``(attrs, series)`` of each case of ``keys``, in that order, from ``results.h5``.

        Parameters
        ----------
        keys : iterable of str
            Case keys (:attr:`sim.campaign.Case.key`).
        names : sequence of str, optional
            The series to read (default all of the case's datasets).

        Yields
        ------
        attrs : dict
            The case group's attributes as stored (nested values are JSON strings).
        series : dict of str -> ndarray

        Raises
        ------
        KeyError
            If a case is not in ``results.h5`` (not run, or not consolidated yet).
        """
        with h5py.File(self.path, "r") as f:
            cases = f["cases"] if "cases" in f else {}
            for key in keys:
                if key not in cases:
                    raise KeyError(f"case {key} is not in {self.path}; run the campaign first")
                g = cases[key]
                wanted = (
                    [n for n in g if isinstance(g[n], h5py.Dataset)] if names is None else names
                )
                yield dict(g.attrs), {n: g[n][()] for n in wanted}

    # -- writing ------------------------------------------------------------------------
    def write_case(self, key: str, attrs: dict, series: dict, units: dict) -> None:
        """Store one finished case atomically (a kill leaves all of it or none)."""

        def fill(f):
            write_case_group(f.create_group("case"), attrs, series, units)

        _atomic_h5(self.case_dir / f"{key}.h5", fill)

    def consolidate(
        self, campaign_attrs: dict, keep_keys: set[str] | None = None, extra=None
    ) -> None:
        """Replace ``results.h5`` atomically by a file with every finished case.

        Parameters
        ----------
        campaign_attrs : dict
            Campaign description stored as the root attribute ``campaign`` (JSON).
        keep_keys : set of str, optional
            Cases to keep (the current campaign's); others are dropped. None keeps all.
        extra : callable(h5py.File), optional
            Adds more content (derived results, summary tables) to the new file.
        """
        pending = sorted(self.pending_keys())
        old = self.path if self.path.exists() else None

        def fill(f):
            f.attrs["campaign"] = json.dumps(campaign_attrs, sort_keys=True)
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["code_version"] = code_version()
            cases = f.create_group("cases")
            done = set()
            for key in pending:
                if keep_keys is not None and key not in keep_keys:
                    continue
                with h5py.File(self.case_dir / f"{key}.h5", "r") as src:
                    src.copy(src["case"], cases, name=key)
                done.add(key)
            if old is not None:
                with h5py.File(old, "r") as src:
                    for key in src.get("cases", {}):
                        if key in done or (keep_keys is not None and key not in keep_keys):
                            continue
                        src.copy(src["cases"][key], cases, name=key)
                        # Derived results are recomputed by the caller (extra) when needed.
            if extra is not None:
                extra(f)

        _atomic_h5(self.path, fill)
        for key in pending:
            (self.case_dir / f"{key}.h5").unlink(missing_ok=True)

    def remove_case_dir_if_empty(self) -> None:
        try:
            self.case_dir.rmdir()
        except OSError:
            pass

    def copy_to(self, target: str | Path) -> None:
        shutil.copyfile(self.path, target)
