"""Process settings of sim/runtime.py: MuJoCo's profiler off around rollouts, freed memory kept."""

import subprocess
import sys
import textwrap

import mujoco
import numpy as np
import pytest

from porpoise.models import Mode, build_model, load_vehicle
from porpoise.roads import HarmonicRoad
from porpoise.sim import RideConfig, run_ride
from porpoise.sim.runtime import _timer_slot, mujoco_profiler_off


@pytest.fixture(scope="module")
def base():
    return load_vehicle("base")


def _step_timer_s(model, data) -> float:
    mujoco.mj_step(model, data)
    return float(data.timer[mujoco.mjtTimer.mjTIMER_STEP].duration)


def test_profiler_is_off_inside_and_restored_after(base):
    assert _timer_slot() is not None  # the library's mjcb_time is reachable on this platform
    model = build_model(base)
    data = mujoco.MjData(model)
    before = _step_timer_s(model, data)
    assert before > 0.0  # the bindings' default timer measures each step
    with mujoco_profiler_off():
        off = mujoco.MjData(model)
        assert _step_timer_s(model, off) == 0.0
        assert off.timer[mujoco.mjtTimer.mjTIMER_STEP].number == 1  # the step ran
    assert _step_timer_s(model, data) > before  # back on for the caller's own timing


def test_rides_leave_the_callers_profiler_on(base):
    run_ride(RideConfig(base, HarmonicRoad(10.0), 5.0, 0.1, mode=Mode.RIG))
    model = build_model(base)
    assert _step_timer_s(model, mujoco.MjData(model)) > 0.0


def test_the_profiler_comes_back_when_rides_overlap_in_threads(base):
    # The callback is one per process: two threads inside at once (thread B entering while A
    # is inside and leaving after it) used to restore "unset", which B had found.
    import threading

    model = build_model(base)
    a_inside, b_inside, a_left = threading.Event(), threading.Event(), threading.Event()

    def a():
        with mujoco_profiler_off():
            a_inside.set()
            b_inside.wait(5)
        a_left.set()

    def b():
        a_inside.wait(5)
        with mujoco_profiler_off():
            b_inside.set()
            a_left.wait(5)
            assert _step_timer_s(model, mujoco.MjData(model)) == 0.0  # still off for B

    threads = [threading.Thread(target=f) for f in (a, b)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert a_left.is_set() and b_inside.is_set()
    assert _step_timer_s(model, mujoco.MjData(model)) > 0.0  # on again for the caller


def test_keep_freed_memory_reuses_freed_pages():
    # Arrays of 1-16 MB allocated and freed five times over: with glibc's defaults the
    # second round still faults in fresh pages (the mmap threshold adapts block by block);
    # with the memory kept, every round after the first reuses the pages of the first.
    probe = textwrap.dedent(
        """
        import resource, sys
        import numpy as np
        from porpoise.sim import keep_freed_memory
        if sys.argv[1] == "keep":
            assert keep_freed_memory()
        rounds = []
        for _ in range(5):
            f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
            for mb in (1, 3, 8, 2, 16, 5):
                a = np.ones(mb * 131072)
                del a
            rounds.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)
        print(*rounds)
        """
    )

    def faults(mode):
        out = subprocess.run(
            [sys.executable, "-c", probe, mode], capture_output=True, text=True, check=True
        )
        return np.array(out.stdout.split(), dtype=int)

    default, kept = faults("default"), faults("keep")
    # 16 MB is 4096 pages; measured: default 3.2 k then 772 faults, kept 1.5-2 k then 0.
    assert default[1] > 200
    assert kept[1:].sum() < 50
