"""Time to evaluate the spectral transmittance T(jw) on a frequency x speed grid.

    python benchmarks/bench_transmittance.py            # 1000 x 1000 grid, best of 20
    python benchmarks/bench_transmittance.py --quick    # 200 x 200 grid, best of 3

Goal: under 0.1 s for 1000 x 1000 on one core. The frequency-only parts (the axle transfer
functions of eqs. 1-2) are computed once per frequency and only the delay factor
exp(-jw (a+b)/V) is evaluated on the whole grid (models/linear.py).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from porpoise.models import load_vehicle
from porpoise.models.linear import transmittance

GOAL_S = 0.1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="200 x 200 grid, 3 repeats")
    parser.add_argument("--n", type=int, default=None, help="grid size n x n (default 1000)")
    parser.add_argument("--repeat", type=int, default=None, help="timed repeats (default 20)")
    args = parser.parse_args(argv)
    n = args.n or (200 if args.quick else 1000)
    repeat = args.repeat or (3 if args.quick else 20)
    vehicle = load_vehicle("base")
    freq_hz = np.linspace(0.2, 10.0, n)[:, None]
    speed_m_s = np.linspace(1.0, 15.0, n)[None, :]
    transmittance(vehicle, freq_hz, speed_m_s)  # warm up (allocator, page faults)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        t = transmittance(vehicle, freq_hz, speed_m_s)
        times.append(time.perf_counter() - t0)
    assert t.shape == (n, n)
    best, median = min(times), float(np.median(times))
    verdict = "" if n != 1000 else (" (goal < 0.1 s: met)" if best < GOAL_S else " (goal missed)")
    print(
        f"transmittance on {n} x {n} frequency x speed grid: best {best * 1e3:.1f} ms, "
        f"median {median * 1e3:.1f} ms over {repeat} runs{verdict}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
