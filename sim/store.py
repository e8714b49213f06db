"""The campaign results store: one folder per campaign, resumable, crash-safe, one writer.

Layout of ``DIR`` (``docs/results_hdf5.md``)::

    results.h5             every case of the campaign, its derived results and tables
    results.h5.cases/      one checked file per finished case (the truth; kept)
    results.h5.lock        the OS lock of the run writing the folder (its PID inside)

``results.h5`` (plain arrays and attributes; no pickles, readable with h5py alone)::

    /                      attrs: campaign (JSON), format_version, code_version
    /cases/<key>/          one group per case; <key> = sha256 of what determines the case
        attrs:  label, kind, config (JSON of the case), code_version, and scalar results
        <name>             time series datasets (gzip), each with a "units" attribute
        derived/           post-processing results (written by postproc)
    /summary/              campaign tables (written by postproc), one dataset per column

The shards are the truth. A finished case is written to its own file
``DIR/results.h5.cases/<key>.h5`` (:mod:`porpoise.sim.shards`: built in memory, written to a
temporary name, fsynced, renamed; with a checksum). A shard counts only if it opens, holds
its series and matches its checksum; a bad one is moved aside as ``<key>.h5.corrupt`` with a
:class:`StoreWarning` naming it, and its case runs again. ``results.h5`` is rebuilt from the
shards (:meth:`ResultsStore.consolidate`) and replaced atomically, so it always stays
readable; a missing or unreadable one is rebuilt (an unreadable one moved aside first).

One writer per folder: :meth:`ResultsStore.locked` holds an OS lock
(:class:`~porpoise.sim.folder_lock.FolderLock`); a second run fails at once naming the
holder's PID. Temporary files are deleted only under the lock, and nothing else is deleted:
results of another campaign are moved aside (:meth:`ResultsStore.set_aside`), never dropped.
"""

from __future__ import annotations

import functools
import json
import shutil
import time
import warnings
from collections import Counter
from contextlib import contextmanager
from pathlib import Path

import h5py
import numpy as np

from .folder_lock import FolderBusyError, FolderLock
from .shards import digest, h5_image, seal, shard_reason, write_atomic
from .version import code_version

__all__ = [
    "FORMAT_VERSION",
    "FolderBusyError",
    "ResultsStore",
    "StoreWarning",
    "case_image",
    "code_version",
]

#: 2: shards are kept beside results.h5 and carry a checksum (1: shards were folded in and
#: deleted).
FORMAT_VERSION = 2

#: The series a shard written before checksums (format 1) must hold to count.
_LEGACY_SERIES = (
    "t_s",
    "bounce_m",
    "pitch_rad",
    "pitch_rate_rad_s",
    "pitch_acc_rad_s2",
    "road_m",
    "tyre_force_n",
    "in_contact",
    "final_state",
)
#: Outputs of a campaign in its folder, moved together by :meth:`ResultsStore.set_aside`.
_OUTPUTS = (
    "results.h5",
    "results.h5.cases",
    "summary.csv",
    "report.html",
    "figures",
    "linear_study",
)


class StoreWarning(UserWarning):
    """Something in the store was not whole and was moved aside (the message names it)."""


def write_case_group(group: h5py.Group, attrs: dict, series: dict, units: dict) -> None:
    """Fill an HDF5 group with a case: scalar/str/JSON attributes and compressed series.

    What h5py's ``group.attrs[name] = value`` and ``group.create_dataset(name, data=array,
    compression="gzip", compression_opts=1, shuffle=True, chunks=array.shape)`` store (the
    same types, filters, chunks and attributes; a test compares the two), through h5py's
    low-level calls: a full-model case's shard builds in 8.8 ms instead of 11.9 (the high-level
    calls check and convert what a fresh group in a known layout does not need).
    Series of fewer than 64 values are stored contiguous, uncompressed.
    """
    gid = group.id
    for name, value in attrs.items():
        if isinstance(value, dict | list | tuple):
            value = json.dumps(value, sort_keys=True)
        elif value is None:
            value = "none"
        _new_attr(gid, name, value)
    for name, arr in series.items():
        arr = np.ascontiguousarray(arr)
        file_type, memory_type = _h5_types(arr.dtype)
        # gzip level 1 in one chunk per series: a full-model sweep case (19 series of 2770
        # samples) took 15 ms to build against 22 ms at level 4 in h5py's chunks, for 1 %
        # more bytes (float noise compresses little at any level).
        ds = h5py.h5d.create(
            gid, name.encode(), file_type, h5py.h5s.create_simple(arr.shape),
            dcpl=_dataset_plist(arr.shape if arr.size >= 64 else None),
        )  # fmt: skip
        ds.write(h5py.h5s.ALL, h5py.h5s.ALL, arr, mtype=memory_type)
        if name in units:
            _new_attr(ds, "units", units[name])
        ds.close()


@functools.lru_cache(maxsize=64)
def _h5_types(dtype: np.dtype):
    """(file, memory) HDF5 types of a numpy dtype, as h5py makes them for a new object."""
    return h5py.h5t.py_create(dtype, logical=True), h5py.h5t.py_create(dtype)


@functools.lru_cache(maxsize=64)
def _dataset_plist(chunks: tuple | None):
    """A dataset creation property list: untimed (h5py's default), and with ``chunks`` one
    chunk, byte shuffle and gzip level 1."""
    dcpl = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
    dcpl.set_obj_track_times(False)
    if chunks is not None:
        dcpl.set_chunk(chunks)
        dcpl.set_shuffle()
        dcpl.set_deflate(1)
    return dcpl


def _new_attr(oid, name: str, value) -> None:
    """A new attribute of the object ``oid`` (h5py's conversion of ``value``: str as a
    variable-length UTF-8 string, bool as h5py's enum)."""
    if isinstance(value, str):
        data = np.array(value, dtype=h5py.string_dtype())
        file_type, memory_type = _vlen_str_types()
    else:
        data = np.asarray(value)
        if data.dtype.kind not in "biuf":
            raise TypeError(f"attribute {name} = {value!r}: allowed: str, bool or a number")
        file_type, memory_type = _h5_types(data.dtype)
    space = h5py.h5s.create_simple(data.shape)  # () is a scalar
    attr = h5py.h5a.create(oid, name.encode(), file_type, space)
    attr.write(data, mtype=memory_type)
    attr.close()


@functools.lru_cache(maxsize=1)
def _vlen_str_types():
    dtype = h5py.string_dtype()
    return h5py.h5t.py_create(dtype, logical=True), h5py.h5t.py_create(dtype)


def _shard_image(fill_case, campaign: str | None, arrays=None) -> bytes:
    def fill(f):
        g = f.create_group("case")
        fill_case(g)
        if campaign is not None:
            g.attrs["campaign"] = campaign
        seal(g, arrays)

    return h5_image(fill)


def case_image(attrs: dict, series: dict, units: dict, campaign: str | None = None) -> bytes:
    """The bytes of one case's shard, sealed (what :meth:`ResultsStore.write_case` writes):
    pure, so a worker can build it beside its ride and the main process only writes it
    (:meth:`ResultsStore.write_case_image`; 14 ms per case of the paper campaign that the
    main process no longer spends while the workers wait for a sweep's next cases)."""
    return _shard_image(lambda g: write_case_group(g, attrs, series, units), campaign, series)


def _aside(path: Path, suffix: str) -> Path:
    """A free name ``path + suffix`` (``.1``, ``.2``, ... appended if taken)."""
    target = path.with_name(path.name + suffix)
    n = 1
    while target.exists():
        target = path.with_name(f"{path.name}{suffix}.{n}")
        n += 1
    return target


class ResultsStore:
    """The results of one campaign in ``out_dir``.

    Reading needs no lock. Writing (:meth:`write_case`, :meth:`consolidate`,
    :meth:`set_aside`) takes the folder's lock for its duration, or runs inside
    :meth:`locked`.

    Parameters
    ----------
    out_dir : path
        Output directory (created if missing).
    verified : dict, optional
        :meth:`verified_shards` of another store of the same folder (a reader in another
        process): those shards are not hashed again while their files' stat is unchanged.
    """

    def __init__(self, out_dir: str | Path, verified: dict | None = None):
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.out_dir / "results.h5"
        self.case_dir = self.out_dir / "results.h5.cases"
        self.case_dir.mkdir(exist_ok=True)
        self._lock = FolderLock(self.out_dir)
        # shard name -> (stat signature, reason, sealed)
        self._checked: dict[str, tuple] = dict(verified or {})

    # -- the lock -----------------------------------------------------------------------
    @contextmanager
    def locked(self):
        """Hold the folder's lock inside (re-entrant). On taking it: delete temporary files
        of killed writes, move aside unreadable shards and an unreadable ``results.h5``
        (warning for each), and give every case found only in ``results.h5`` its shard.

        Raises
        ------
        FolderBusyError
            At once, if another run holds the folder.
        """
        first = not self._lock.held
        self._lock.acquire()
        try:
            if first:
                self._recover()
            yield self
        finally:
            self._lock.release()

    def _recover(self) -> None:
        for stale in [*self.case_dir.glob("*.tmp"), *self.out_dir.glob("results.h5.*.tmp")]:
            stale.unlink(missing_ok=True)  # a write that a kill interrupted
        bad = {}
        for p in sorted(self.case_dir.glob("*.h5")):
            reason = self._reason(p)
            if reason is not None:
                target = _aside(p, ".corrupt")
                p.rename(target)
                bad[p.stem] = (p, target, reason)
        if self.path.exists() and not self._readable():
            target = _aside(self.path, ".corrupt")
            self.path.rename(target)
            warnings.warn(
                f"{self.path} cannot be read; moved aside to {target.name}; it is rebuilt "
                "from the case files",
                StoreWarning,
                stacklevel=4,
            )
        restored = self._adopt()
        for key, (p, target, reason) in bad.items():
            then = (
                "restored from its checked copy in results.h5"
                if key in restored
                else "its case runs again"
            )
            warnings.warn(
                f"case file {p} is not a whole case ({reason}); moved aside to {target.name}; "
                f"{then}",
                StoreWarning,
                stacklevel=4,
            )

    def _readable(self) -> bool:
        try:
            with h5py.File(self.path, "r") as f:
                list(f.get("cases", {}))
                json.loads(f.attrs.get("campaign", "{}"))
            return True
        except (OSError, KeyError, ValueError, RuntimeError):
            return False

    def _adopt(self) -> set[str]:
        """Shards for cases found only in ``results.h5`` (format 1 folded the shards in and
        deleted them; or a shard was moved aside), each copy checked against the checksum it
        carries (if any); checksums for shards written without one. Returns the keys given a
        shard from results.h5."""
        have = self._valid_shards()
        restored = set()
        if self.path.exists():
            with h5py.File(self.path, "r") as f:
                campaign = json.loads(f.attrs.get("campaign", "{}")).get("name")
                for key in sorted(set(f.get("cases", {})) - set(have)):
                    g = f["cases"][key]
                    try:
                        whole = "sha256" not in g.attrs or digest(g) == g.attrs["sha256"]
                    except (OSError, RuntimeError, KeyError):
                        whole = False
                    if whole:
                        self._write_shard(key, lambda d, g=g: _copy_case(g, d), campaign)
                        restored.add(key)
        for key, p in self._valid_shards().items():
            if self._checked[p.name][2]:  # sealed
                continue
            with h5py.File(p, "r") as f:
                campaign = f["case"].attrs.get("campaign")
                src = f["case"]
                self._write_shard(key, lambda d, g=src: _copy_case(g, d), campaign)
        return restored

    # -- what is there ------------------------------------------------------------------
    def _reason(self, p: Path) -> str | None:
        """Why shard ``p`` does not count (None if it does), cached per file version."""
        try:
            st = p.stat()
        except FileNotFoundError:
            return "it vanished"
        sig = (st.st_ino, st.st_size, st.st_mtime_ns)
        cached = self._checked.get(p.name)
        if cached is not None and cached[0] == sig:
            return cached[1]
        reason = shard_reason(p, _LEGACY_SERIES)
        sealed = False
        if reason is None:
            with h5py.File(p, "r") as f:
                sealed = "sha256" in f["case"].attrs
        self._checked[p.name] = (sig, reason, sealed)
        return reason

    def verified_shards(self) -> dict:
        """What this store has verified of its shards, per file version (for ``verified=``)."""
        return dict(self._checked)

    def _valid_shards(self) -> dict[str, Path]:
        return {p.stem: p for p in sorted(self.case_dir.glob("*.h5")) if self._reason(p) is None}

    def consolidated_keys(self) -> set[str]:
        """Cases in a readable ``results.h5``."""
        if not self.path.exists():
            return set()
        try:
            with h5py.File(self.path, "r") as f:
                return set(f["cases"].keys()) if "cases" in f else set()
        except (OSError, RuntimeError):
            return set()

    def pending_keys(self) -> set[str]:
        """Cases whose shard counts (:mod:`porpoise.sim.shards`)."""
        return set(self._valid_shards())

    def finished_keys(self) -> set[str]:
        """Every case whose result is safely on disk."""
        return self.consolidated_keys() | self.pending_keys()

    def holder_campaign(self) -> str | None:
        """Name of the campaign whose results the folder holds (None if it holds none)."""
        if self.path.exists() and self._readable():
            with h5py.File(self.path, "r") as f:
                name = json.loads(f.attrs.get("campaign", "{}")).get("name")
                if name is not None and len(f.get("cases", {})):
                    return name
        names = Counter()
        for p in self._valid_shards().values():
            with h5py.File(p, "r") as f:
                names[f["case"].attrs.get("campaign", None)] += 1
        names.pop(None, None)
        return names.most_common(1)[0][0] if names else None

    def _source(self, key: str):
        """(file, group path) holding case ``key``: its shard if it counts, else results.h5."""
        shard = self.case_dir / f"{key}.h5"
        if shard.exists() and self._reason(shard) is None:
            return shard, "case"
        return self.path, f"cases/{key}"

    def read_series(self, key: str, name: str) -> np.ndarray:
        """One stored dataset of a finished case (from its shard or ``results.h5``)."""
        path, group = self._source(key)
        with h5py.File(path, "r") as f:
            return f[group][name][()]

    def read_attrs(self, key: str) -> dict:
        """The attributes of a finished case (JSON values as stored, i.e. as text)."""
        path, group = self._source(key)
        with h5py.File(path, "r") as f:
            return dict(f[group].attrs)

    # -- reading ------------------------------------------------------------------------
    def read_cases(self, keys, names=None, attrs=None):
        """Yield ``(attrs, series)`` of each case of ``keys``, in that order.

        From each case's shard if it counts, else from ``results.h5``.

        Parameters
        ----------
        keys : iterable of str
            Case keys (:attr:`sim.campaign.Case.key`).
        names : sequence of str, optional
            The series to read (default all of the case's datasets).
        attrs : sequence of str, optional
            The attributes to read (default all; reading the 20 of a case was a quarter of
            the time the report spent reading a case).

        Yields
        ------
        attrs : dict
            The case group's attributes as stored (nested values are JSON strings).
        series : dict of str -> ndarray

        Raises
        ------
        KeyError
            If a case is not stored (not run yet).
        """
        for key in keys:
            path, group = self._source(key)
            try:
                f = h5py.File(path, "r")
            except FileNotFoundError:
                raise KeyError(
                    f"case {key} is not in {self.out_dir}; run the campaign first"
                ) from None
            with f:
                if group not in f:
                    raise KeyError(f"case {key} is not in {self.out_dir}; run the campaign first")
                g = f[group]
                wanted = (
                    [n for n in g if isinstance(g[n], h5py.Dataset)] if names is None else names
                )
                stored = dict(g.attrs) if attrs is None else {a: g.attrs[a] for a in attrs}
                yield stored, {n: g[n][()] for n in wanted}

    # -- writing ------------------------------------------------------------------------
    def _write_shard(self, key: str, fill_case, campaign: str | None, arrays=None) -> None:
        self._write_image(key, _shard_image(fill_case, campaign, arrays))

    def _write_image(self, key: str, image: bytes) -> None:
        path = self.case_dir / f"{key}.h5"
        write_atomic(path, image)
        # Whole by construction (built and sealed in memory, written and renamed): counted
        # without reading it back, so a report in this process does not hash every shard.
        st = path.stat()
        self._checked[path.name] = ((st.st_ino, st.st_size, st.st_mtime_ns), None, True)

    def write_case(
        self, key: str, attrs: dict, series: dict, units: dict, campaign: str | None = None
    ) -> None:
        """Store one finished case atomically (a kill leaves all of it or none).

        ``campaign`` is the name of the campaign it belongs to (:meth:`holder_campaign`).
        """
        with self.locked():
            self._write_image(key, case_image(attrs, series, units, campaign))

    def write_case_image(self, key: str, image: bytes) -> None:
        """Store one finished case from its shard's bytes (:func:`case_image`, built where the
        ride ran: a worker), atomically like :meth:`write_case`."""
        with self.locked():
            self._write_image(key, image)

    def consolidate(
        self, campaign_attrs: dict, keep_keys: set[str] | None = None, extra=None
    ) -> None:
        """Replace ``results.h5`` atomically by a file with every finished case.

        Built from the shards (and, for a case with no shard, from the old ``results.h5``);
        nothing is deleted: a case not kept stays in its shard.

        Parameters
        ----------
        campaign_attrs : dict
            Campaign description stored as the root attribute ``campaign`` (JSON).
        keep_keys : set of str, optional
            Cases to put in (the current campaign's); None puts in every finished case.
        extra : callable(h5py.File), optional
            Adds more content (derived results, summary tables) to the new file.
        """
        with self.locked():
            shards = self._valid_shards()
            old = self.path if self.path.exists() and self._readable() else None

            def fill(f):
                f.attrs["campaign"] = json.dumps(campaign_attrs, sort_keys=True)
                f.attrs["format_version"] = FORMAT_VERSION
                f.attrs["code_version"] = code_version()
                cases = f.create_group("cases")
                for key, p in shards.items():
                    if keep_keys is None or key in keep_keys:
                        with h5py.File(p, "r") as src:
                            src.copy(src["case"], cases, name=key)
                if old is not None:
                    with h5py.File(old, "r") as src:
                        for key in src.get("cases", {}):
                            if key in cases or (keep_keys is not None and key not in keep_keys):
                                continue
                            _copy_case(src["cases"][key], cases.create_group(key))
                if extra is not None:
                    extra(f)

            # Grown 64 MiB at a time: the paper campaign's 660 MB built in 6.1-6.6 s instead
            # of 7.0-7.2 s (fewer reallocations of the growing buffer).
            write_atomic(self.path, h5_image(fill, block_size=64 * 1024 * 1024))

    def set_aside(self) -> Path | None:
        """Move every output of the campaign in the folder into ``DIR/replaced/<name>-<UTC
        time>/`` (nothing is deleted); return that folder (None if there was nothing)."""
        with self.locked():
            present = [self.out_dir / n for n in _OUTPUTS if (self.out_dir / n).exists()]
            if not present:
                return None
            name = self.holder_campaign() or "unknown"
            stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
            target = _aside(self.out_dir / "replaced" / f"{name}-{stamp}", "")
            target.mkdir(parents=True)
            for p in present:
                shutil.move(str(p), str(target / p.name))
            self.case_dir.mkdir(exist_ok=True)
            self._checked.clear()
            return target

    def remove_case_dir_if_empty(self) -> None:
        try:
            self.case_dir.rmdir()
        except OSError:
            pass

    def copy_to(self, target: str | Path) -> None:
        shutil.copyfile(self.path, target)


def _copy_case(src: h5py.Group, dst: h5py.Group) -> None:
    """The case's own attributes and series (not its derived results, recomputed later)."""
    for name, value in src.attrs.items():
        if name not in ("sha256", "datasets"):
            dst.attrs[name] = value
    for name in src:
        if isinstance(src[name], h5py.Dataset):
            src.copy(src[name], dst, name=name)
