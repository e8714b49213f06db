"""Case files (shards): one finished case per HDF5 file, written whole or not at all, checked.

A shard ``DIR/results.h5.cases/<key>.h5`` holds one group ``case`` (attributes and series,
as in ``results.h5``) and two attributes of that group that make it checkable:

- ``datasets``: JSON list of the series the case holds;
- ``sha256``: SHA-256 of every series (name, dtype, shape, bytes, in name order) and every
  other attribute (name and stored bytes), as read back from the file.

A shard counts as finished only if it opens, holds every listed series, and its checksum
matches (:func:`verify_shard`); anything else (a truncated copy, a file cut short by a full
disk, a flipped byte) is a reason, and the case runs again.

Files are built in memory (HDF5's core driver) and written with plain ``os.write`` to a
temporary name, fsynced and renamed (:func:`write_atomic`): a full disk is then one
``OSError`` (ENOSPC) from the write, never an HDF5 library left with a half-closed file
(on main that ended in a segmentation fault). New files take the process's umask like every
other output (0644 by default), not ``mkstemp``'s 0600.
"""

from __future__ import annotations

import hashlib
import json
import os
import uuid
from pathlib import Path

import h5py
import numpy as np

__all__ = [
    "ShardError",
    "digest",
    "h5_image",
    "seal",
    "shard_reason",
    "verify_shard",
    "write_atomic",
]

#: Attributes of the ``case`` group that are not part of the checksum.
_UNHASHED = ("sha256",)


class ShardError(OSError):
    """A shard that does not hold a whole case (the message says why)."""


def _canon(value) -> bytes:
    if isinstance(value, bytes):
        return value
    if isinstance(value, str):
        return value.encode()
    a = np.asarray(value)
    return a.dtype.str.encode() + str(a.shape).encode() + np.ascontiguousarray(a).tobytes()


def digest(group: h5py.Group, arrays: dict | None = None) -> str:
    """SHA-256 hex of a case group's series and attributes (module docstring).

    ``arrays``: the series as just written (name -> array, each written as a dataset in its
    own dtype, as ``create_dataset(name, data=array)`` does), hashed as they are instead of
    being opened, read back and decompressed (HDF5 stores them losslessly; a test holds the
    two digests equal for every dtype a case has).
    """
    h = hashlib.sha256()
    for name in sorted(group):
        if arrays is not None and name in arrays:
            a = np.ascontiguousarray(arrays[name])
        else:
            obj = group[name]
            if not isinstance(obj, h5py.Dataset):
                continue
            a = np.ascontiguousarray(obj[()])
        for part in (name.encode(), a.dtype.str.encode(), str(a.shape).encode(), a.tobytes()):
            h.update(len(part).to_bytes(8, "little"))
            h.update(part)
    for name in sorted(group.attrs):
        if name in _UNHASHED:
            continue
        for part in (name.encode(), _canon(group.attrs[name])):
            h.update(len(part).to_bytes(8, "little"))
            h.update(part)
    return h.hexdigest()


def seal(group: h5py.Group, arrays: dict | None = None) -> None:
    """Add ``datasets`` and ``sha256`` to a filled case group (attributes read back from the
    file; series from ``arrays`` if given, else read back)."""
    names = sorted(group)
    if arrays is None or not all(n in arrays for n in names):  # else each one was written
        names = [n for n in names if isinstance(group[n], h5py.Dataset)]
    group.attrs["datasets"] = json.dumps(names)
    group.attrs["sha256"] = digest(group, arrays)


def shard_reason(path: Path, required=()) -> str | None:
    """Why the file at ``path`` is not a whole case, or None if it is.

    ``required`` are the series a shard without a checksum (written before checksums) must
    hold, each readable to its end; a shard with a checksum must match it.
    """
    try:
        with h5py.File(path, "r") as f:
            if "case" not in f:
                return "it holds no 'case' group"
            g = f["case"]
            if "sha256" not in g.attrs:
                names = required or ()
                missing = [n for n in names if n not in g]
                if not names or missing:
                    return f"it has no checksum and lacks the series {', '.join(missing)}"
                for n in names:
                    g[n][()]  # reads every chunk: a truncated file fails here
                return None
            missing = [n for n in json.loads(g.attrs["datasets"]) if n not in g]
            if missing:
                return f"it lacks the series {', '.join(missing)}"
            if digest(g) != g.attrs["sha256"]:
                return "its checksum does not match its content"
    except (OSError, KeyError, ValueError, RuntimeError) as exc:
        text = " ".join(str(exc).split())
        return f"it cannot be read ({text[:160]})"
    return None


def verify_shard(path: Path, required=()) -> None:
    """Raise :class:`ShardError` unless ``path`` holds a whole case (:func:`shard_reason`)."""
    reason = shard_reason(path, required)
    if reason is not None:
        raise ShardError(f"{path}: {reason}")


def h5_image(fill, block_size: int = 64 * 1024) -> bytes:
    """The bytes of an HDF5 file built in memory by ``fill(h5py.File)``, its buffer grown
    ``block_size`` bytes at a time (h5py's default 64 KiB; a large file builds faster in
    larger steps)."""
    name = f"porpoise-{uuid.uuid4().hex}.h5"  # the core driver's name; nothing touches disk
    with h5py.File(name, "w", driver="core", backing_store=False, block_size=block_size) as f:
        fill(f)
        f.flush()
        return f.id.get_file_image()


def write_atomic(target: Path, data: bytes) -> None:
    """Write ``data`` to ``target`` through a temporary name in its folder, fsynced, renamed.

    A kill leaves ``target`` as it was (or a ``*.tmp`` that the next run holding the folder's
    lock deletes); a full disk raises ``OSError`` (ENOSPC) and leaves nothing behind.
    """
    tmp = target.with_name(f"{target.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view) :]
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        # os.write names no file: name the one that could not be written.
        raise OSError(exc.errno, exc.strerror, str(target)) from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_dir(target.parent)


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
