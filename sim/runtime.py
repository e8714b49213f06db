"""Process settings that make rides and reports cheaper, each measured on the 2-core machine.

- :func:`mujoco_profiler_off`: the Python bindings of MuJoCo 4.0 install a timer callback
  (``mjcb_time``) by default, so every ``mj_step`` reads the clock for each of its profiler
  sections (``mjData.timer``): ``clock_gettime`` was 3 % of a campaign worker's samples.
  With it off a Fiala vehicle-step took 4.09-4.16 us instead of 4.27-4.32 us, a rig
  vehicle-step 1.08-1.10 us instead of 1.14-1.17 us (12 and 32 vehicles per model, six rollouts
  each, two processes each). The rides never read ``mjData.timer``; the callback is put back
  after each rollout, so a caller's own timing in the same process is untouched.
- :func:`keep_freed_memory`: glibc gives large freed blocks back to the kernel (``munmap``,
  heap trimming), and on a virtual machine whose host reclaims freed guest pages the next
  first touch of that memory costs up to about 10 ms per MB (docs/campaign_runs.md). Kept in
  the process, freed memory is reused without a page fault: minor faults per step of 12
  full-model sweep rides fell from 4-7 k to 0-1 k after the first steps, the report of the
  stored paper campaign from 944 k to 521 k faults and 29.7 s to 26.9 s. Only entry points call
  it (``scripts/run_campaign.py``, the campaign's worker processes): it changes the allocator
  of the whole process.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import glob
import os
import threading
from contextlib import contextmanager

import mujoco

__all__ = ["keep_freed_memory", "mujoco_profiler_off"]

#: glibc's mallopt parameters (malloc.h).
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3
#: Blocks below this come from the heap, which is never trimmed; glibc's largest allowed
#: threshold on 64-bit (above it a block is mapped on its own, as the chunk arrays of a very
#: large batch are).
_MMAP_THRESHOLD_BYTES = 32 * 1024 * 1024
_NEVER_TRIM_BYTES = 2**31 - 1


@functools.cache
def _timer_slot() -> ctypes.c_void_p | None:
    """MuJoCo's global ``mjcb_time`` in the loaded library, or None where it cannot be found."""
    here = os.path.dirname(mujoco.__file__)
    for path in sorted(glob.glob(os.path.join(here, "libmujoco.so*"))):
        try:
            return ctypes.c_void_p.in_dll(ctypes.CDLL(path), "mjcb_time")
        except (OSError, ValueError):
            continue
    return None


# Threads inside mujoco_profiler_off, and the callback the first of them found: the
# callback is process-wide, so it is unset by the first thread in and restored by the last
# one out (each restoring what it found left it unset when rides ran in two threads at once).
_PROFILER_LOCK = threading.Lock()
_profiler_off = {"inside": 0, "saved": None}


@contextmanager
def mujoco_profiler_off():
    """Inside, MuJoCo's profiler timer callback is unset (``mjData.timer`` stays 0); the
    previous callback is restored when the last thread inside leaves (the callback is one
    per process). Nothing happens where the library's symbol cannot be reached (another
    platform's library name)."""
    slot = _timer_slot()
    if slot is None:
        yield
        return
    with _PROFILER_LOCK:
        if _profiler_off["inside"] == 0:
            _profiler_off["saved"] = slot.value
            slot.value = None
        _profiler_off["inside"] += 1
    try:
        yield
    finally:
        with _PROFILER_LOCK:
            _profiler_off["inside"] -= 1
            if _profiler_off["inside"] == 0:
                slot.value = _profiler_off["saved"]


def keep_freed_memory() -> bool:
    """Keep freed memory in this process (glibc: no heap trimming, blocks up to 32 MiB from
    the heap instead of their own mappings). Returns False, changing nothing, where the C
    library has no ``mallopt`` (not glibc)."""
    name = ctypes.util.find_library("c")
    try:
        mallopt = ctypes.CDLL(name).mallopt
    except (OSError, AttributeError, TypeError):
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    mallopt.restype = ctypes.c_int
    ok = mallopt(_M_MMAP_THRESHOLD, _MMAP_THRESHOLD_BYTES) == 1
    return mallopt(_M_TRIM_THRESHOLD, _NEVER_TRIM_BYTES) == 1 and ok
