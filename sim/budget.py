"""What a campaign will cost, estimated before its first ride, against stated limits.

Estimated from the campaign's tables alone, per (vehicle, speed) group, without expanding
the cases (expanding a million cases takes minutes: the campaign file is the thing to fix):

- simulated time [s] of each case and in total;
- memory [bytes] of one case in its worker: a fixed part (the rollout's chunk buffers and
  the model) plus the recorded series per output sample, the random road per sample of its
  grid, and the drive mode's contact grid per 5 mm of path;
- wall time [s] per case (steps times the measured cost of a step, plus the road's
  generation) and in total on ``parallel`` workers;
- disk [bytes] of the stored series (shards plus ``results.h5``).

Limits (:data:`LIMITS`, docs/results_hdf5.md), each refused unless forced:

- one case simulates at most 3 600 s (an hour of driving, 24 times the paper's longest ride
  of 150 s; ``speeds_m_s = [1e-6]`` asks for 3e6 s);
- one case needs at most 2 GiB (a worker per core must fit on an ordinary machine; the
  issue's ``duration_s = 1e9`` asked for 4.4 TiB);
- one case takes at most 1 h of wall time, and the whole campaign at most 12 h (a night;
  the paper's campaign takes about three minutes on 2 cores);
- all workers together with the main process's copy of ``results.h5`` need at most half the
  machine's physical memory.

The coefficients are measurements on the development machine (2 cores, MuJoCo 4.0.1), each
rounded up by about 1.5-3.5x: they are for refusing the absurd, not for scheduling.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

from porpoise.models import Integrator, Mode
from porpoise.roads import ride_length_m

from .campaign import CampaignConfig, _settle_s

__all__ = ["LIMITS", "MODE_STEP_FACTOR", "Budget", "BudgetError", "count_cases", "estimate_budget"]

GIB = 1024**3

#: The stated limits (module docstring).
LIMITS = {
    "case_simulated_s": 3600.0,
    "case_memory_bytes": 2 * GIB,
    "case_wall_s": 3600.0,
    "total_wall_s": 12 * 3600.0,
    "total_memory_share": 0.5,
}

# Measured: a ride's peak Python-side memory is 3.3 MB + 155 B per output sample (harmonic,
# 20-200 s); a random road adds 35-77 B per grid sample; a drive ride with the wheel radius
# 148 B per 5 mm contact-grid point. Rounded up.
_FIXED_BYTES = 16e6
_BYTES_PER_OUTPUT_SAMPLE = 320.0
_BYTES_PER_ROAD_SAMPLE = 128.0
_BYTES_PER_CONTACT_POINT = 256.0
_CONTACT_SPACING_M = 0.005
# Stored: about 15 float64 columns per output sample, uncompressed (gzip saves ~half), twice
# (the shard and results.h5).
_STORED_BYTES_PER_SAMPLE = 2 * 15 * 8.0
# Measured wall time per step [s]: RK4 rig 6-8.5 us (2 cores, loaded), semi-implicit Euler
# 2.3 us, implicitfast 3.9 us; the drive mode about twice the rig. Plus model compilation and
# the store's write per case, and 0.11 us per random road sample (20 ms for 180 000).
_STEP_S = {Integrator.RK4: 9e-6, Integrator.EULER: 3e-6, Integrator.IMPLICITFAST: 5e-6}
# Cost of a step of the drive and the full (Fiala) mode against the rig's, one vehicle per
# model: the drive mode 1.4-2.25x, the Fiala mode 2.5-2.95x (benchmarks/bench_drive.py);
# with the rig's 9 us (about 3x its measured step) the products stay above every measured
# step.
MODE_STEP_FACTOR = {Mode.RIG: 1.0, Mode.DRIVE: 2.0, Mode.FIALA: 3.0}
_CASE_OVERHEAD_S = 0.1
# The rides batched many vehicles per model (porpoise.sim.run_rides, as campaigns run them):
# wall time per vehicle-step on one core, RK4 at 1 ms, everything around the rollout
# included: the paper campaign's workers measured 1.52 us (rig sweeps) and 6.05 us (Fiala
# sweeps, 12 vehicles per model), the drive mode 1.4-2.25 times the rig
# (benchmarks/bench_drive.py); rounded up, other integrators scaled as _STEP_S. An estimate
# for choosing how to run (in the main process or on workers), not a limit.
_BATCHED_STEP_S = {Mode.RIG: 1.6e-6, Mode.DRIVE: 3.6e-6, Mode.FIALA: 6.1e-6}
_ROAD_SAMPLE_S = 2e-7


class BudgetError(ValueError):
    """A campaign over a stated limit (the message names the limit and ``--force``)."""


@dataclass(frozen=True)
class _Group:
    """Cases of one (vehicle, speed, kind, step) that share a duration."""

    count: int
    duration_s: float
    road_samples: int
    mode: Mode
    label: str
    speed_m_s: float


@dataclass(frozen=True)
class Budget:
    """The estimate of a campaign (units in the names).

    Attributes
    ----------
    n_cases : int
        Cases (onset searches counted at their most rides).
    simulated_s, wall_s : float
        In total; ``wall_s`` on ``parallel`` workers.
    case_simulated_s, case_memory_bytes, case_wall_s : float
        Of the largest case by each measure.
    case_labels : dict of str -> str
        Which case is largest by each measure.
    memory_bytes : float
        ``parallel`` of the largest cases at once plus the main process's results.h5.
    stored_bytes : float
        On disk at the end.
    parallel : int
    physical_memory_bytes : float
    batched_wall_s : float
        The rides' wall time in one process, batched as campaigns run them (a realistic
        estimate, unlike the limits' rounded-up ``wall_s``): what decides whether worker
        processes, which take seconds to start, are worth starting.
    """

    n_cases: int
    simulated_s: float
    wall_s: float
    case_simulated_s: float
    case_memory_bytes: float
    case_wall_s: float
    case_labels: dict
    memory_bytes: float
    stored_bytes: float
    parallel: int
    physical_memory_bytes: float
    batched_wall_s: float = 0.0

    def violations(self) -> list[str]:
        """Each limit the campaign is over, as one sentence."""
        out = []
        lim = LIMITS
        checks = (
            ("case_simulated_s", "simulates", self.case_simulated_s, _s),
            ("case_memory_bytes", "needs a memory of", self.case_memory_bytes, _b),
            ("case_wall_s", "takes a wall time of", self.case_wall_s, _s),
        )
        for name, verb, value, fmt in checks:
            if value > lim[name]:
                out.append(
                    f"one case ({self.case_labels[name]}) {verb} about {fmt(value)}, over the "
                    f"limit of {fmt(lim[name])} per case"
                )
        if self.wall_s > lim["total_wall_s"]:
            out.append(
                f"the campaign ({self.n_cases} cases) takes a wall time of about "
                f"{_s(self.wall_s)} on {self.parallel} worker(s), over the limit of "
                f"{_s(lim['total_wall_s'])}"
            )
        mem_limit = lim["total_memory_share"] * self.physical_memory_bytes
        if self.memory_bytes > mem_limit:
            out.append(
                f"{self.parallel} worker(s) at once and results.h5 need a memory of about "
                f"{_b(self.memory_bytes)}, over half of this machine's "
                f"{_b(self.physical_memory_bytes)}"
            )
        return out

    def check(self, source: str = "campaign", force: bool = False) -> None:
        """Raise :class:`BudgetError` naming every exceeded limit, unless ``force``."""
        bad = self.violations()
        if bad and not force:
            raise BudgetError(
                f"{source}: over budget: {'; '.join(bad)}; allowed: a smaller campaign, or "
                "--force to run it anyway"
            )

    def line(self) -> str:
        """One line for the console."""
        return (
            f"budget: {self.n_cases} cases, {_s(self.simulated_s)} simulated, about "
            f"{_s(self.wall_s)} on {self.parallel} worker(s); largest case "
            f"{_s(self.case_simulated_s)} simulated, {_b(self.case_memory_bytes)}, "
            f"{_s(self.case_wall_s)}; {_b(self.stored_bytes)} on disk"
        )


def _s(x: float) -> str:
    if x >= 3600.0:
        return f"{x / 3600.0:.3g} h"
    return f"{x:.3g} s"


def _b(x: float) -> str:
    for unit, size in (("TiB", 1024**4), ("GiB", GIB), ("MiB", 1024**2)):
        if x >= size:
            return f"{x / size:.3g} {unit}"
    return f"{x / 1024:.3g} KiB"


def _road_samples(config: CampaignConfig, vehicle, speed_m_s: float) -> int:
    """Grid samples of the random road of a case at ``speed_m_s`` (Case.road's rules)."""
    r = config.random
    lam_min = r.min_wavelength_m or speed_m_s / (0.4 * config.output_rate_hz)
    spacing = 0.01
    while spacing > lam_min / 5.0:
        spacing /= 2.0
    length = ride_length_m(speed_m_s, r.duration_s, vehicle.wheelbase_m, spacing)
    return round(length / spacing)


def _onset_rides(config: CampaignConfig) -> int:
    """The most rides one onset search takes: both bracket ends, each moved by factors of 2
    up to the campaign's limits, then ``steps`` halvings."""
    o = config.onset
    return 2 + math.ceil(math.log2(o.amplitude_max_m / o.amplitude_min_m)) + o.steps


def _groups(config: CampaignConfig) -> list[_Group]:
    steps = [(s.mode, s.name) for s in config.steps()]  # ablation ladder, models or mode
    out = []
    for vehicle in config.vehicles:
        for v in config.speeds_m_s:
            tag = f"{vehicle.name} V={v:g} m/s"
            for mode, step in steps:
                h = config.harmonic
                if h is not None:
                    settle = h.settle_s if h.settle_s > 0.0 else _settle_s(vehicle, v)
                    inputs = h.wavelengths_m or h.frequencies_hz
                    n_single = len(h.single_inputs(inputs))
                    for start in h.starts:
                        ramp = h.ramp_s if start.value == "ramp" else 0.0
                        dur = settle + ramp + h.steady_s
                        label = f"{tag} harmonic {start.value} {step}".rstrip()
                        out.append(_Group(n_single, dur, 0, mode, label, v))
                    for branch in h.sweep.branches:
                        ramp = h.ramp_s if h.starts[0].value == "ramp" else 0.0
                        label = f"{tag} sweep {branch.value} {step}".rstrip()
                        out.append(_Group(1, settle + ramp + h.steady_s, 0, mode, label, v))
                        rest = _Group(len(inputs) - 1, settle + h.steady_s, 0, mode, label, v)
                        out.append(rest)
                r = config.random
                if r is not None:
                    n = _road_samples(config, vehicle, v)
                    label = f"{tag} random {step}".rstrip()
                    out.append(_Group(len(r.seeds), r.duration_s, n, mode, label, v))
            o = config.onset
            if o is not None:
                settle = o.settle_s if o.settle_s > 0.0 else _settle_s(vehicle, v)
                for start in o.starts:
                    ramp = o.ramp_s if start.value == "ramp" else 0.0
                    out.append(
                        _Group(
                            len(o.frequencies_hz) * _onset_rides(config),
                            settle + ramp + o.steady_s,
                            0,
                            config.mode,
                            f"{tag} onset",
                            v,
                        )
                    )
    return [g for g in out if g.count > 0]


def count_cases(config: CampaignConfig) -> int:
    """Cases of ``config`` without expanding them (== len(config.cases()) without onset)."""
    return sum(g.count for g in _groups(config) if not g.label.endswith("onset"))


def _physical_memory_bytes() -> float:
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return math.inf


def estimate_budget(config: CampaignConfig, parallel: int = 1, local: bool = True) -> Budget:
    """:class:`Budget` of ``config`` on ``parallel`` workers (module docstring); ``local``
    False (a Dask cluster) leaves the workers' memory out of this machine's."""
    dt, rate = config.timestep_s, config.output_rate_hz
    step_s = _STEP_S[config.integrator]
    total_sim = total_wall = stored = batched = 0.0
    batched_step_s = {m: s * step_s / _STEP_S[Integrator.RK4] for m, s in _BATCHED_STEP_S.items()}
    n = 0
    worst = {
        "case_simulated_s": (0.0, ""),
        "case_memory_bytes": (0.0, ""),
        "case_wall_s": (0.0, ""),
    }
    for g in _groups(config):
        samples = g.duration_s * rate
        mem = _FIXED_BYTES + _BYTES_PER_OUTPUT_SAMPLE * samples
        mem += _BYTES_PER_ROAD_SAMPLE * g.road_samples
        wall = _CASE_OVERHEAD_S + _ROAD_SAMPLE_S * g.road_samples
        wall += g.duration_s / dt * step_s * MODE_STEP_FACTOR[g.mode]
        if g.mode is not Mode.RIG:
            mem += _BYTES_PER_CONTACT_POINT * g.speed_m_s * g.duration_s / _CONTACT_SPACING_M
        for name, value in (
            ("case_simulated_s", g.duration_s),
            ("case_memory_bytes", mem),
            ("case_wall_s", wall),
        ):
            if value > worst[name][0]:
                worst[name] = (value, g.label)
        n += g.count
        total_sim += g.count * g.duration_s
        total_wall += g.count * wall
        batched += g.count * (
            g.duration_s / dt * batched_step_s[g.mode] + _ROAD_SAMPLE_S * g.road_samples
        )
        stored += g.count * samples * _STORED_BYTES_PER_SAMPLE
    return Budget(
        n_cases=n,
        simulated_s=total_sim,
        wall_s=total_wall / max(1, parallel),
        case_simulated_s=worst["case_simulated_s"][0],
        case_memory_bytes=worst["case_memory_bytes"][0],
        case_wall_s=worst["case_wall_s"][0],
        case_labels={k: v[1] for k, v in worst.items()},
        memory_bytes=(max(1, parallel) * worst["case_memory_bytes"][0] if local else 0.0)
        + stored / 2.0,
        stored_bytes=stored,
        parallel=max(1, parallel),
        physical_memory_bytes=_physical_memory_bytes(),
        batched_wall_s=batched,
    )
