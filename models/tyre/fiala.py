"""Building, loading and configuring the ``porpoise.fiala`` MuJoCo plugin (``fiala.c``).

Why a native plugin. The Fiala tyre's laws are not expressible by MuJoCo's own elements: the
normal force acts only while the tyre is compressed (an affine actuator clamped to >= 0 still
pushes on a fast landing, before the tyre touches), the slip force is a saturating function of
the slip ratio and of the normal force, and the drive torque at the wheels follows the speed
error of another joint. Computed in Python once per step and fed as controls, these forces are
held over the step (RK4 drops to first order in them, and a stiff slip law at 1 m/s is then
unstable) and a Python loop per step costs 10-50 times the native step. The plugin is
evaluated inside every RK4 stage at native speed, keeps the rollouts multi-threaded and
needs no Python per step (measured in docs/fiala_mode.md and benchmarks/bench_ride.py).

The library is compiled once per source and MuJoCo version with the system's C compiler
(``CC``, else ``cc``) against the headers MuJoCo's wheel ships, into
``$PORPOISE_CACHE`` (default ``~/.cache/porpoise``), through a temporary name and an atomic
rename (parallel workers may race to build it).
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import mujoco
import numpy as np

__all__ = [
    "fiala_force_n",
    "max_drawbar_pull_n",
    "rolling_resistance_n",
    "PLUGIN_NAME",
    "SENSOR_COLUMNS",
    "TyrePluginError",
    "load_plugin",
    "plugin_config",
    "plugin_library",
    "plugin_source_sha256",
    "IDEAL_WHEEL_INERTIA_KG_M2",
    "ideal_wheels",
    "tread_damping_n_s_m",
]

PLUGIN_NAME = "porpoise.fiala"
_SOURCE = Path(__file__).with_name("fiala.c")

#: Columns of the plugin's sensor ``<prefix>tyres`` (dimension 11), in order, with units.
SENSOR_COLUMNS = (
    ("front_tyre_force_n", "N"),
    ("rear_tyre_force_n", "N"),
    ("front_tyre_fx_n", "N"),
    ("rear_tyre_fx_n", "N"),
    ("front_slip", "1"),
    ("rear_slip", "1"),
    ("front_wheel_torque_n_m", "N m"),
    ("rear_wheel_torque_n_m", "N m"),
    ("wheel_drive_force_n", "N"),
    ("front_rolling_moment_n_m", "N m"),
    ("rear_rolling_moment_n_m", "N m"),
)

# Spin rate scale of the rolling-resistance moment's sign [rad/s]: tanh(w / w_eps) keeps it
# continuous through zero spin (a rolling wheel at 1 m/s spins at > 1 rad/s).
_W_EPS_RAD_S = 0.05

_loaded: set[Path] = set()


class TyrePluginError(RuntimeError):
    """The Fiala tyre plugin could not be built or loaded (the message says what to install)."""


def _cache_dir() -> Path:
    return Path(os.environ.get("PORPOISE_CACHE", Path.home() / ".cache" / "porpoise"))


@functools.cache
def plugin_source_sha256() -> str:
    """sha256 (first 16 hex digits) of the plugin's C source: part of every full-model case's
    key (:meth:`porpoise.sim.Case.to_attrs`), so rides stored by another version of the tyre
    are run again, not reused (a comment-only change re-runs them too)."""
    return hashlib.sha256(_SOURCE.read_bytes()).hexdigest()[:16]


def plugin_library() -> Path:
    """Path of the compiled plugin for this source and MuJoCo version (built if missing).

    Raises
    ------
    TyrePluginError
        If no C compiler is found or the build fails.
    """
    source = _SOURCE.read_bytes()
    tag = hashlib.sha256(source + mujoco.__version__.encode()).hexdigest()[:12]
    target = _cache_dir() / f"libporpoise_fiala_{tag}.so"
    if target.exists():
        return target
    mj_dir = Path(mujoco.__file__).parent
    libs = sorted(mj_dir.glob("libmujoco.so*"))
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None or not libs:
        raise TyrePluginError(
            "Mode.FIALA needs a C compiler to build its tyre plugin once (none found: set CC "
            "or install gcc, e.g. apt-get install gcc)"
        )
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=target.name + ".", suffix=".tmp", dir=target.parent)
    os.close(fd)
    cmd = [
        cc,
        "-O2",
        "-std=c99",
        "-shared",
        "-fPIC",
        f"-I{mj_dir / 'include'}",
        str(_SOURCE),
        "-o",
        tmp,
        str(libs[0]),
        f"-Wl,-rpath,{mj_dir}",
        "-lm",
    ]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        if proc.returncode != 0:
            raise TyrePluginError(
                f"building the Fiala tyre plugin failed ({' '.join(cmd)}): {proc.stderr.strip()}"
            )
        os.replace(tmp, target)
    finally:
        Path(tmp).unlink(missing_ok=True)
    return target


def load_plugin() -> None:
    """Build (once) and load the plugin into this process (idempotent)."""
    path = plugin_library()
    if path in _loaded:
        return
    mujoco.mj_loadPluginLibrary(str(path))
    _loaded.add(path)


#: Spin inertia of :func:`ideal_wheels` per axle [kg m^2]. The pitch amplitude moves against the
#: drive mode by about 1.1e-4 per kg m^2 (the spins leave J, see docs/fiala_mode.md), so
#: smaller is closer; but with ten times the slip stiffness the wheel on its tread spring is a
#: stiff mode, omega = sqrt((C / sigma) R^2 / I): 3 kg m^2 puts omega dt at 1.5 for 1 ms RK4
#: steps (stable to 2.8), where 1 kg m^2 (2.5) left the slip jittering at 12 m/s.
IDEAL_WHEEL_INERTIA_KG_M2 = 3.0


def ideal_wheels(vehicle):
    """``vehicle`` with the wheels of the drive mode in the Fiala model: light spins
    (:data:`IDEAL_WHEEL_INERTIA_KG_M2`), ten times the file's slip stiffness (rolling nearly
    without slip) and no rolling resistance: what adds only the touch-only tyre law to the
    drive mode's exact geometry."""
    import dataclasses

    def axle(a):
        return dataclasses.replace(
            a,
            wheel_inertia_kg_m2=IDEAL_WHEEL_INERTIA_KG_M2,
            longitudinal_slip_stiffness_n=10.0 * a.longitudinal_slip_stiffness_n,
            rolling_resistance=0.0,
        )

    return dataclasses.replace(vehicle, front=axle(vehicle.front), rear=axle(vehicle.rear))


def tread_damping_n_s_m(axle) -> float:
    """Damping of the tread's longitudinal deflection u = sigma kappa [N s/m]: critical for the
    wheel spinning against the tread spring C / sigma at standstill, with the effective mass
    I / R^2: c_t = 2 sqrt((C / sigma) I / R^2) (the relaxation adds |V_x| / sigma on top)."""
    spring = axle.longitudinal_slip_stiffness_n / axle.longitudinal_relaxation_m
    return 2.0 * (spring * axle.wheel_inertia_kg_m2 / axle.wheel_radius_m**2) ** 0.5


def plugin_config(vehicle, options, loads, userdata_adr: int, prefix: str = "") -> dict:
    """The plugin instance's attributes for one vehicle, as strings.

    Parameters
    ----------
    vehicle : Vehicle
    options : DriveOptions
        ``driven_axles``, ``touch_only``, ``drawbar_pull_n``, ``drawbar_height_m``.
    loads : AxleLoads
        Static axle loads [N] (the tyres' preload).
    userdata_adr : int
        First of the vehicle's two userdata slots: the contact points' normal velocities.
    prefix : str
        Name prefix of the vehicle's elements.
    """
    from ..mjcf_options import SPEED_CONTROL_HZ, DrivenAxles

    w = 2.0 * 3.141592653589793 * SPEED_CONTROL_HZ
    drive = {
        DrivenAxles.CG: 0,
        DrivenAxles.NONE: 0,
        DrivenAxles.FRONT: 1,
        DrivenAxles.REAR: 2,
        DrivenAxles.BOTH: 3,
    }
    total = loads.front_n + loads.rear_n
    shares = {
        DrivenAxles.CG: (0.0, 0.0),
        DrivenAxles.NONE: (0.0, 0.0),
        DrivenAxles.FRONT: (1.0, 0.0),
        DrivenAxles.REAR: (0.0, 1.0),
        DrivenAxles.BOTH: (loads.front_n / total, loads.rear_n / total),
    }[options.driven_axles]
    out = {
        "prefix": prefix,
        "userdata_adr": str(userdata_adr),
        "touch_only": "1" if options.touch_only else "0",
        "drive": str(drive[options.driven_axles]),
        "w_eps": repr(_W_EPS_RAD_S),
        "kp": repr(vehicle.m * 2.0 * w),
        "ki": repr(vehicle.m * w * w),
        "drawbar_n": repr(float(options.drawbar_pull_n)),
        "drawbar_height_m": repr(float(options.drawbar_height_m)),
        "cg_height_m": repr(float(vehicle.cg_height_m)),
        "rear_distance_m": repr(float(vehicle.b)),
    }
    for side, axle, load, share in (
        ("front", vehicle.front, loads.front_n, shares[0]),
        ("rear", vehicle.rear, loads.rear_n, shares[1]),
    ):
        out |= {
            f"k_{side}": repr(axle.tyre_stiffness_n_m),
            f"c_{side}": repr(axle.tyre_damping_n_s_m),
            f"load_{side}": repr(float(load)),
            f"radius_{side}": repr(axle.wheel_radius_m),
            f"slip_{side}": repr(axle.longitudinal_slip_stiffness_n),
            f"mu_s_{side}": repr(axle.friction_static),
            f"mu_k_{side}": repr(axle.friction_sliding),
            f"rr_{side}": repr(axle.rolling_resistance),
            f"share_{side}": repr(float(share)),
            f"relax_{side}": repr(axle.longitudinal_relaxation_m),
            f"tread_c_{side}": repr(tread_damping_n_s_m(axle)),
        }
    return out


def fiala_force_n(axle, slip, normal_n):
    """The plugin's longitudinal force [N] at a steady slip ratio (``fiala_fx`` of fiala.c):
    C kappa up to mu F_z / 2, then mu F_z - (mu F_z)^2 / (4 C |kappa|), with mu falling from
    mu_s to mu_k as |kappa| goes to 1; 0 off the road."""
    kappa = np.asarray(slip, dtype=float)
    fz = np.asarray(normal_n, dtype=float)
    c = axle.longitudinal_slip_stiffness_n
    mu_s, mu_k = axle.friction_static, axle.friction_sliding
    mu = mu_s - (mu_s - mu_k) * np.minimum(np.abs(kappa), 1.0)
    grip = mu * fz
    with np.errstate(divide="ignore", invalid="ignore"):
        sliding = np.sign(kappa) * (grip - grip**2 / (4.0 * np.abs(kappa) * c))
    out = np.where(np.abs(kappa) <= grip / (2.0 * c), c * kappa, sliding)
    return np.where(fz > 0.0, out, 0.0)


def _peak_force_n(axle, normal_n: float) -> float:
    """The largest force of :func:`fiala_force_n` over slip ratios 1e-5..1 [N]."""
    kappa = np.geomspace(1e-5, 1.0, 4001)
    return float(np.max(fiala_force_n(axle, kappa, normal_n)))


def max_drawbar_pull_n(vehicle, driven_axles, drawbar_height_m: float) -> float:
    """The largest drawbar pull [N] the vehicle holds at constant speed on a level road.

    In steady state the pull P equals the tyres' longitudinal forces: a driven axle's is its
    torque over R less its rolling resistance f F_z, with the torque at most mu_s F_static R
    (the drivetrain's limit, ``plugin_config``) and the force at most the peak of the tyre's
    law at its load (:func:`fiala_force_n`); an undriven axle's is -f F_z. The pull moves
    P h_d / (a + b) of load from the front axle to the rear (tests/test_fiala.py). Solved for
    P by bisection. inf for the servo at the centre of gravity; 0 where not even the rolling
    resistance is held. A bound, not a margin: on a level road at 5 m/s rides at 92 % of it
    hold their speed, at 97 % and above they lose it (the start transient's slip passes the
    tyre's peak, where its force falls: tests/test_fiala.py)."""
    from ..linear import static_axle_loads
    from ..mjcf_options import DrivenAxles

    if driven_axles is DrivenAxles.CG:
        return math.inf
    loads = static_axle_loads(vehicle)
    static = (loads.front_n, loads.rear_n)
    driven = (
        driven_axles in (DrivenAxles.FRONT, DrivenAxles.BOTH),
        driven_axles in (DrivenAxles.REAR, DrivenAxles.BOTH),
    )
    axles = (vehicle.front, vehicle.rear)
    shift = drawbar_height_m / vehicle.wheelbase_m

    def surplus(pull: float) -> float:
        fz = (max(static[0] - pull * shift, 0.0), static[1] + pull * shift)
        total = 0.0
        for axle, f_static, f_z, on in zip(axles, static, fz, driven, strict=True):
            roll = axle.rolling_resistance * f_z
            if on:
                total += min(axle.friction_static * f_static - roll, _peak_force_n(axle, f_z))
            else:
                total -= roll
        return total - pull

    lo, hi = 0.0, sum(a.friction_static * f for a, f in zip(axles, static, strict=True))
    if surplus(lo) <= 0.0:
        return 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if surplus(mid) > 0.0 else (lo, mid)
    return lo


def rolling_resistance_n(vehicle) -> float:
    """The steady rolling resistance f F_static summed over both axles [N]."""
    from ..linear import static_axle_loads

    loads = static_axle_loads(vehicle)
    return (
        vehicle.front.rolling_resistance * loads.front_n
        + vehicle.rear.rolling_resistance * loads.rear_n
    )
