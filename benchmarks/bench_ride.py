"""Speed of rides: vehicle-steps per second of one vehicle per model, of many vehicles per model,
and of the peer to beat, a vectorised numpy RK4 of the same rig physics, in one run.

    python benchmarks/bench_ride.py [--quick] [--repeat 3] [--cases 576] [--duration 5]

Prints, for the rig and for the full multibody model (``Mode.FIALA``, both axles driven):

- the ride of issue 3 (150 s at 12 m/s, 1.79 Hz, 15 mm, one vehicle): wall, steps/s, and the
  ratio to a bare ``mj_step`` loop on the same model;
- ``--cases`` harmonic rides (speeds x frequencies of the paper's grid, 15 mm, ``--duration``
  s each) through :func:`porpoise.sim.run_rides` on 2 threads, one vehicle per model and the
  batched default (:data:`porpoise.sim.VEHICLES_PER_MODEL`), with the rollout alone and the
  whole ride (road controls, unpacking, lift-off statistics);
- a scan of vehicles per model (rollout only, one thread), which is how the default was chosen;
- the numpy RK4 of the rig on one core over the same cases and controls, and its largest
  difference from MuJoCo's pitch (the same physics: round-off only).

Targets (issue 13): batched rig rides >= 2.2 M vehicle-steps/s on 2 cores, i.e. at least the
numpy RK4 on one core. Exits 1 if the rig misses it (a loaded machine misses it too: the
figures say by how much).
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import mujoco
import numpy as np
from mujoco import rollout

from porpoise.models import (
    GRAVITY_M_S2,
    DrivenAxles,
    DriveOptions,
    Mode,
    build_model,
    build_model_batch,
    load_vehicle,
    static_axle_loads,
)
from porpoise.roads import HarmonicRoad
from porpoise.sim import VEHICLES_PER_MODEL, RideConfig, run_ride, run_rides
from porpoise.sim.road_input import control_time_s, road_input
from porpoise.sim.runtime import mujoco_profiler_off

TARGET_VEHICLE_STEPS = 2.2e6
TARGET_WALL_S = 1.5  # issue 3: one 150 s rig ride
FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS
MODES = {
    "rig": (Mode.RIG, DriveOptions()),
    "fiala": (Mode.FIALA, DriveOptions(driven_axles=DrivenAxles.BOTH)),
}


def bare_step_rate(model: mujoco.MjModel, n_steps: int) -> float:
    """Steps per second of a plain ``mj_step`` loop [1/s], with MuJoCo's profiler off as in
    the rides (porpoise.sim.runtime; with it on the loop is slower, so the ratio would
    flatter the rides)."""
    data = mujoco.MjData(model)
    with mujoco_profiler_off():
        t0 = time.perf_counter()
        for _ in range(n_steps):
            mujoco.mj_step(model, data)
        return n_steps / (time.perf_counter() - t0)


def cases(n: int, duration_s: float, mode: Mode, drive: DriveOptions) -> list[RideConfig]:
    """``n`` harmonic rides of the base vehicle: speeds 2-15 m/s x frequencies 0.5-3 Hz."""
    v = load_vehicle("base")
    side = max(1, round(n**0.5))
    speeds = np.linspace(2.0, 15.0, side)
    freqs = np.linspace(0.5, 3.0, -(-n // side))
    grid = [(s, f) for s in speeds for f in freqs][:n]
    return [
        RideConfig(v, HarmonicRoad.from_frequency(f, s, 0.015), s, duration_s, mode=mode,
                   drive=drive)
        for s, f in grid
    ]  # fmt: skip


def best_of(repeat: int, fn) -> float:
    walls = []
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t0)
    return min(walls)


def rollout_rate(configs, per_model: int, nthread: int, repeat: int) -> float:
    """Vehicle-steps/s of the native rollout alone (controls precomputed), ``per_model``
    vehicles per model on ``nthread`` threads."""
    inputs = [road_input(c) for c in configs[: per_model * max(1, len(configs) // per_model)]]
    nb = len(inputs)
    c0 = configs[0]
    n = c0.n_steps
    packs = [list(range(i, i + per_model)) for i in range(0, nb, per_model)]
    if per_model == 1:
        models = [inputs[i].model for i in range(nb)]
    else:
        models = [  # as the rides step them: no visual geoms, no joint sensors
            build_model_batch([configs[j].vehicle for j in p], c0.timestep_s, c0.integrator,
                              mode=c0.mode, drive=c0.drive, visual=False, joint_sensors=False)
            for p in packs
        ]  # fmt: skip
    from porpoise.sim.batch import BatchLayout

    m0 = inputs[0].model
    spec = inputs[0].control_spec
    smap, cmap = (
        BatchLayout(m0, models[0], per_model, FULL),
        BatchLayout(m0, models[0], per_model, spec),
    )
    t = control_time_s(c0, 0, n)
    rows = np.array([i.controls(t) for i in inputs])
    ctrl = np.stack([cmap.pack(rows[p]) for p in packs])
    state0 = np.stack([smap.pack(np.array([inputs[j].initial_state() for j in p])) for p in packs])
    datas = [mujoco.MjData(models[0]) for _ in range(nthread)]
    state = np.empty((len(packs), n, smap.batch_width))
    sens = np.empty((len(packs), n, models[0].nsensordata))

    def go():
        with mujoco_profiler_off():  # as in the rides
            rollout.rollout(models, datas, state0, ctrl, control_spec=spec, state=state,
                            sensordata=sens, persistent_pool=nthread > 1)  # fmt: skip

    return nb * n / best_of(repeat, go)


def numpy_rk4(configs):
    """The rig in numpy: 2-DOF bounce z and pitch phi at the CG, unilateral Kelvin-Voigt tyres
    F_i = max(0, F_static,i + u_i - k_i L_i - c_i L_i'), L1 = z + a phi, L2 = z - b phi,
    u_i = k_i x_i + c_i x_i' (the controls MuJoCo gets, held over the step as MuJoCo's RK4
    holds ctrl), m z'' = F1 + F2 - m g, J phi'' = a F1 - b F2; all cases at once. Returns
    the pitch (n_cases, n_steps) after each step and the wall time of the stepping."""
    c0 = configs[0]
    v, dt, n = c0.vehicle, c0.timestep_s, c0.n_steps
    t = control_time_s(c0, 0, n)
    u = np.empty((len(configs), n, 2))
    for i, c in enumerate(configs):
        h, r = c.wheel_inputs(t)
        u[i] = h * np.array([v.k1, v.k2]) + r * np.array([v.c1, v.c2])
    u = np.ascontiguousarray(u.transpose(1, 0, 2))  # (step, case, axle)
    loads = static_axle_loads(v)
    fs = np.array([loads.front_n, loads.rear_n])
    k, c = np.array([v.k1, v.k2]), np.array([v.c1, v.c2])
    arm = np.array([v.a, -v.b])
    # Start at rest on the road at t = 0 (as porpoise.sim.road_input.RigInput).
    h0, _ = zip(*(c_.wheel_inputs(np.zeros(1)) for c_ in configs), strict=True)
    h0 = np.array([x[0] for x in h0])
    x = np.zeros((len(configs), 4))  # z, phi, z', phi'
    x[:, 1] = (h0[:, 0] - h0[:, 1]) / v.wheelbase_m
    x[:, 0] = (v.b * h0[:, 0] + v.a * h0[:, 1]) / v.wheelbase_m
    m, J, g = v.m, v.J, GRAVITY_M_S2
    pitch = np.empty((len(configs), n))

    def rate(s, ui):
        length = s[:, 0:1] + arm * s[:, 1:2]
        speed = s[:, 2:3] + arm * s[:, 3:4]
        f = np.maximum(0.0, fs + ui - k * length - c * speed)
        out = np.empty_like(s)
        out[:, 0:2] = s[:, 2:4]
        out[:, 2] = (f[:, 0] + f[:, 1]) / m - g
        out[:, 3] = (arm[0] * f[:, 0] + arm[1] * f[:, 1]) / J
        return out

    t0 = time.perf_counter()
    for i in range(n):
        ui = u[i]
        k1 = rate(x, ui)
        k2 = rate(x + 0.5 * dt * k1, ui)
        k3 = rate(x + 0.5 * dt * k2, ui)
        k4 = rate(x + dt * k3, ui)
        x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        pitch[:, i] = x[:, 1]
    return pitch, time.perf_counter() - t0


def single_ride(name: str, mode, drive, duration: float, repeat: int) -> bool:
    v = load_vehicle("base")
    config = RideConfig(v, HarmonicRoad.from_frequency(1.79, 12.0, 0.015), 12.0, duration,
                        mode=mode, drive=drive)  # fmt: skip
    run_ride(RideConfig(v, config.road, 12.0, 1.0, mode=mode, drive=drive))  # warm-up
    best = best_of(repeat, lambda: run_ride(config))
    model = build_model(v, config.timestep_s, config.integrator, mode=mode, drive=drive,
                        visual=False, joint_sensors=False)  # fmt: skip
    bare = bare_step_rate(model, min(config.n_steps, 100_000))
    rate = config.n_steps / best
    scaled = best * 150.0 / duration
    print(
        f"{name}: ride {duration:g} s simulated ({config.n_steps} steps, dt = "
        f"{config.timestep_s} s, {config.integrator.name}): {best:.3f} s wall ({scaled:.3f} s "
        f"per 150 s), {rate / 1e3:.0f} k steps/s; bare mj_step loop {bare / 1e3:.0f} k steps/s; "
        f"ratio {rate / bare:.2f}"
    )
    return scaled <= TARGET_WALL_S


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="15 s ride, 48 cases of 1 s")
    p.add_argument("--repeat", type=int, default=3, help="best of N timings")
    p.add_argument("--cases", type=int, default=576)
    p.add_argument("--duration", type=float, default=5.0, help="simulated s per case")
    args = p.parse_args(argv)
    n_cases, duration = (48, 1.0) if args.quick else (args.cases, args.duration)
    threads = min(2, os.cpu_count() or 1)
    ok = True
    print(f"{n_cases} cases of {duration:g} s, {threads} threads, MuJoCo {mujoco.__version__}")
    numpy_rate = None
    for name, (mode, drive) in MODES.items():
        single_ok = single_ride(name, mode, drive, 15.0 if args.quick else 150.0, args.repeat)
        if mode is Mode.RIG:
            ok &= single_ok
        configs = cases(n_cases, duration, mode, drive)
        steps = n_cases * configs[0].n_steps
        run_rides(configs[:2], vehicles_per_model=2)  # warm-up: plugin, compile
        per_model = VEHICLES_PER_MODEL[mode]
        one = steps / best_of(args.repeat, lambda c=configs: run_rides(c, vehicles_per_model=1))
        batched = steps / best_of(args.repeat, lambda c=configs: run_rides(c))
        r_one = rollout_rate(configs, 1, threads, args.repeat)
        r_batch = rollout_rate(configs, per_model, threads, args.repeat)
        print(
            f"{name}: vehicle-steps/s on {threads} threads: one vehicle per model "
            f"{one / 1e6:.3f} M (rollout alone {r_one / 1e6:.3f} M); {per_model} per model "
            f"{batched / 1e6:.3f} M (rollout alone {r_batch / 1e6:.3f} M); "
            f"{batched / one:.1f}x"
        )
        scan = []
        for n in (1, 4, 8, 16, 32, 64):
            if n <= n_cases:
                scan.append(f"{n}: {rollout_rate(configs, n, 1, args.repeat) / 1e6:.3f}")
        print(f"{name}: rollout on 1 thread, M vehicle-steps/s by vehicles per model: "
              + ", ".join(scan))  # fmt: skip
        if mode is Mode.RIG:
            pitch, wall = numpy_rk4(configs)
            numpy_rate = steps / wall
            ref = run_rides(configs)
            # MuJoCo records the state before each step; the numpy loop after it.
            dec = configs[0].decimation
            after = pitch[:, dec - 1 :: dec]
            diff = max(
                float(np.max(np.abs(r.pitch_rad[1:] - after[i, : r.pitch_rad.size - 1])))
                for i, r in enumerate(ref)
            )
            print(
                f"rig: numpy RK4 on 1 core {numpy_rate / 1e6:.3f} M vehicle-steps/s "
                f"(max pitch difference from MuJoCo {diff:.2e} rad); batched MuJoCo on "
                f"{threads} cores / numpy on 1: {batched / numpy_rate:.2f} (target >= "
                f"{TARGET_VEHICLE_STEPS / 1e6:.1f} M vehicle-steps/s: "
                f"{'met' if batched >= TARGET_VEHICLE_STEPS else 'missed'})"
            )
            ok &= batched >= TARGET_VEHICLE_STEPS
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
