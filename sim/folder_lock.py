"""One writer per output folder: an OS lock on ``DIR/results.h5.lock`` naming its holder.

The lock is ``flock(2)`` on a file in the folder: the kernel drops it when the holder ends,
however it ends (``kill -9`` included), so a stale lock file never blocks a rerun. The file
holds the holder's PID, for the message of the run that is refused. It is never deleted
(deleting a lock file races with a run that is opening it).
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

__all__ = ["FolderBusyError", "FolderLock"]


class FolderBusyError(RuntimeError):
    """Another live run holds the output folder.

    Attributes
    ----------
    pid : int or None
        The holder's process id, as it wrote it (None if unreadable).
    """

    def __init__(self, message: str, pid: int | None):
        super().__init__(message)
        self.pid = pid


class FolderLock:
    """Exclusive, re-entrant (within this object) lock of ``folder``.

    Parameters
    ----------
    folder : path
        An existing folder.
    """

    NAME = "results.h5.lock"

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.path = self.folder / self.NAME
        self._fd: int | None = None
        self._depth = 0

    @property
    def held(self) -> bool:
        return self._fd is not None

    def acquire(self) -> None:
        """Take the lock at once, or raise :class:`FolderBusyError` naming the holder."""
        if self._fd is not None:
            self._depth += 1
            return
        # O_CLOEXEC (Python's default) keeps the lock out of spawned worker processes.
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = _read_pid(fd)
            os.close(fd)
            who = f"PID {pid}" if pid is not None else "a process whose PID it did not record"
            raise FolderBusyError(
                f"{self.folder} is in use by another run ({who}, lock {self.path}); allowed: "
                "wait for it to end, or another output folder",
                pid,
            ) from None
        except BaseException:
            os.close(fd)
            raise
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd, self._depth = fd, 1

    def release(self) -> None:
        if self._fd is None:
            return
        self._depth -= 1
        if self._depth == 0:
            fd, self._fd = self._fd, None
            try:
                os.ftruncate(fd, 0)
                fcntl.flock(fd, fcntl.LOCK_UN)
            finally:
                os.close(fd)

    def __enter__(self) -> FolderLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def _read_pid(fd: int) -> int | None:
    try:
        text = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
        return int(text) if text else None
    except (OSError, ValueError):
        return None
