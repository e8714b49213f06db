"""The one code version recorded in every ride file and results store."""

from __future__ import annotations

import functools
from pathlib import Path

__all__ = ["code_version"]


@functools.lru_cache(maxsize=1)
def code_version() -> str:
    """The installed porpoise version, plus the git commit when run from a checkout.

    ``"0.1.0+g0123456789"`` from an editable install in a git checkout, ``"0.1.0"`` from a
    wheel, ``"unknown"`` when porpoise is imported without being installed. Read once per
    process: the code that runs is the code imported (and reading the metadata took 1 ms per
    stored case).
    """
    from importlib.metadata import PackageNotFoundError, version

    try:
        v = version("porpoise-check")
    except PackageNotFoundError:
        v = "unknown"
    head = Path(__file__).resolve().parent.parent / ".git" / "HEAD"
    try:
        ref = head.read_text().strip()
        if ref.startswith("ref: "):
            ref = (head.parent / ref[5:]).read_text().strip()
        v += f"+g{ref[:10]}"
    except OSError:
        pass
    return v
