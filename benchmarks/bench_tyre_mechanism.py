"""How the Fiala mode's touch-only tyre law reaches MuJoCo: a native plugin or a per-step
Python callback, measured side by side (docs/fiala_mode.md).

Both ride the lift-off case of the paper's base vehicle (12 m/s, 1.79 Hz, 15 mm) with the
drive mode's exact geometry and wheels that roll without slip, so the tyre law is the only
difference from the drive mode:

- plugin: ``Mode.FIALA`` with ideal wheels (models/tyre/fiala.c), in native rollouts; the law
  is evaluated in every RK4 stage;
- callback: the drive mode's affine tyre actuator, gated in Python once per step (the ctrl
  that cancels the force while the tyre is off the road at the step's start), stepping with
  ``mj_step`` in a Python loop; the gate is held over the step.

Prints, per mechanism and time step, the pitch amplitude and the front tyre's time off the
road against a reference at 0.05 ms, and the steps per second (best of ``--repeat``).
``--quick`` rides 6 s.
"""

from __future__ import annotations

import argparse
import math
import time

import mujoco
import numpy as np

from porpoise.models import DriveOptions, Mode, load_vehicle
from porpoise.models.tyre import ideal_wheels
from porpoise.postproc import fit_steady_sine
from porpoise.roads import HarmonicRoad
from porpoise.sim import RideConfig, run_ride
from porpoise.sim.road_input import DriveInput, control_time_s

SPEED, FREQ, AMP = 12.0, 1.79, 0.015


def plugin(v, duration_s, dt):
    road = HarmonicRoad.from_frequency(FREQ, SPEED, AMP)
    cfg = RideConfig(v, road, SPEED, duration_s, 100.0, timestep_s=dt, mode=Mode.FIALA)
    t0 = time.perf_counter()
    r = run_ride(cfg)
    return (
        r.t_s,
        r.pitch_rad,
        r.liftoff.share_off_ground[0],
        cfg.n_steps / (time.perf_counter() - t0),
    )


def callback(v, duration_s, dt):
    road = HarmonicRoad.from_frequency(FREQ, SPEED, AMP)
    opts = DriveOptions(wheel_radius=True, horizontal_forces=True)
    cfg = RideConfig(v, road, SPEED, duration_s, 100.0, timestep_s=dt, mode=Mode.DRIVE, drive=opts)
    inp = DriveInput(cfg)
    m, d = inp.model, mujoco.MjData(inp.model)
    mujoco.mj_setState(m, d, inp.initial_state(), mujoco.mjtState.mjSTATE_FULLPHYSICS)
    rows = inp.controls(control_time_s(cfg, 0, cfg.n_steps))
    tyres = [m.actuator(f"{s}_tyre").id for s in ("front", "rear")]
    bias = np.array([m.actuator_biasprm[a, :3] for a in tyres])  # [b0, -k, -c]
    dec = cfg.decimation
    pitch, off = [], 0
    t0 = time.perf_counter()  # the controls above are precomputed, as the plugin's
    for i in range(cfg.n_steps):
        row = rows[i]
        d.ctrl[:] = row[: m.nu]
        d.mocap_pos[:] = row[m.nu : m.nu + 6].reshape(2, 3)
        d.mocap_quat[:] = row[m.nu + 6 :].reshape(2, 4)
        mujoco.mj_forward(m, d)
        for j, a in enumerate(tyres):
            length, rate = d.actuator_length[a], d.actuator_velocity[a]
            gate_open = bias[j, 0] + bias[j, 1] * length > 0.0  # compressed at the step start
            if not gate_open:
                # The ctrl that cancels the affine force, held over the step.
                d.ctrl[a] = -(bias[j, 0] + bias[j, 1] * length + bias[j, 2] * rate)
            if j == 0:
                off += (not gate_open) or d.actuator_force[a] <= 0.0
        mujoco.mj_step(m, d)
        if i % dec == 0:
            pitch.append(d.qpos[m.joint("pitch").qposadr[0]])
    rate = cfg.n_steps / (time.perf_counter() - t0)
    t = np.arange(len(pitch)) * dec * dt
    return t, np.array(pitch), off / cfg.n_steps, rate


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="6 s rides, two steps")
    p.add_argument("--repeat", type=int, default=1, help="best of N for the steps per second")
    args = p.parse_args(argv)
    duration = 6.0 if args.quick else 30.0
    settle = 3.0 if args.quick else 10.9
    steps = (1e-3, 5e-4) if args.quick else (1e-3, 5e-4, 2.5e-4)
    v = ideal_wheels(load_vehicle("base"))
    t, pitch, off_ref, _ = plugin(v, duration, 5e-5)
    amp_ref = fit_steady_sine(t, pitch, FREQ, settle, convergence_rtol=math.inf).amplitude
    print(f"reference (plugin, 0.05 ms): {1e3 * amp_ref:.4f} mrad, front off {100 * off_ref:.3f} %")
    print("mechanism   dt [ms]   pitch error   off error [points]   steps/s")
    for name, run in (("plugin", plugin), ("callback", callback)):
        for dt in steps:
            runs = [run(v, duration, dt) for _ in range(max(1, args.repeat))]
            t, pitch, off, _ = runs[0]
            rate = max(r[3] for r in runs)
            amp = fit_steady_sine(t, pitch, FREQ, settle, convergence_rtol=math.inf).amplitude
            print(
                f"{name:9s} {1e3 * dt:8.3f}   {amp / amp_ref - 1:+10.2e}   "
                f"{100 * (off - off_ref):+12.3f}         {rate:9.0f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
