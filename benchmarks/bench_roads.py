"""Speed of the roads: generate a random road, evaluate height and slope as a ride does.

    python benchmarks/bench_roads.py            # 1800 m at 1 cm; 150 s x 1 kHz, 2 wheels
    python benchmarks/bench_roads.py --quick    # 180 m, 15 s (CI smoke test)

Prints the best of ``--repeat`` wall times (one core; numpy's FFT is single-threaded).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from porpoise.roads import RandomRoad

WHEELBASE_M = 2.98  # a + b of the base vehicle (Tab. 1)


def best_time_s(fn, repeat: int) -> float:
    """Smallest wall time [s] of ``repeat`` calls of ``fn()``."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="10x shorter road and ride")
    p.add_argument("--repeat", type=int, default=5, help="timed repetitions (best is printed)")
    p.add_argument("--seed", type=int, default=3)
    args = p.parse_args(argv)
    scale = 0.1 if args.quick else 1.0
    length_m, duration_s, rate_hz, speed_m_s = 1800.0 * scale, 150.0 * scale, 1000.0, 11.0

    def generate():
        road = RandomRoad.paper(args.seed, length_m=length_m)
        road.samples()  # generation is lazy: force it
        return road

    t_gen = best_time_s(generate, args.repeat)
    road = generate()
    t = np.arange(round(duration_s * rate_hz)) / rate_hz + WHEELBASE_M / speed_m_s
    t_eval = best_time_s(lambda: road.wheel_inputs(t, speed_m_s, WHEELBASE_M), args.repeat)
    h = road.samples()[1][:-1]
    print(
        f"random road {length_m:g} m at {road.spacing_m * 100:g} cm ({road.n_samples} samples, "
        f"RMS {np.std(h) * 1e3:.2f} mm): generation {t_gen * 1e3:.1f} ms"
    )
    print(
        f"height + slope at {t.size} times x 2 wheels ({duration_s:g} s at {rate_hz:g} Hz, "
        f"V = {speed_m_s:g} m/s): {t_eval * 1e3:.1f} ms"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
