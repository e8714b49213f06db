"""Vehicle parameter sets: the rigid body on two tyres of Fig. 1 / Tab. 1 of the paper.

A vehicle lives in a TOML file that engineers edit (SI units, keys exactly so)::

    name = "base"
    description = "Base vehicle, Tab. 1"
    [body]
    mass_kg = 11053.0
    pitch_inertia_kg_m2 = 38412.0      # about the centre of gravity
    cg_height_m = 1.2                  # optional
    [front]
    distance_m = 1.475                 # a: front axle ahead of the centre of gravity
    tyre_stiffness_n_m = 1.1e6         # k1
    tyre_damping_n_s_m = 11400.0       # c1
    wheel_radius_m = 0.8               # optional
    unsprung_mass_kg = 0.0             # optional
    [rear]
    distance_m = 1.505                 # b: rear axle behind the centre of gravity
    tyre_stiffness_n_m = 1.1e6
    tyre_damping_n_s_m = 11400.0

Optional keys and their defaults (used only by the MuJoCo model, never by the linear model):

``body.cg_height_m`` (default 1.2 m)
    Height of the centre of gravity above the road at static equilibrium.
``front/rear.wheel_radius_m`` (default 0.8 m)
    Loaded tyre radius; sets the wheel centre height and, in drive mode, the geometric
    filtering of short wavelengths.
``front/rear.unsprung_mass_kg`` (default 0.0 kg)
    Mass of the axle and wheels at that axle. An unsprung vehicle has no suspension, so the
    axle moves with the body: this mass is *part of* ``body.mass_kg`` and of the inertia about
    the centre of gravity, and the MuJoCo model keeps the totals exactly as in the file.

The tyre of the full multibody model (``Mode.FIALA``, models/tyre/fiala.c), per axle (both
wheels of the axle together, as the other axle keys):

``front/rear.wheel_inertia_kg_m2`` (default 150 kg m^2)
    Spin inertia of the axle's wheels about their axle. Two 17.5R25 earthmover wheels (tyre
    and rim about 300 kg each, radius of gyration about 0.6 R at R = 0.8 m): 2 x 300 x 0.48^2
    = 138 kg m^2. Part of ``body.pitch_inertia_kg_m2`` like the unsprung mass.
``front/rear.longitudinal_slip_stiffness_n`` (default 5e5 N)
    dF_x / d(slip) at zero slip; about 9 times the base vehicle's static axle load of 54 kN,
    the lower end of what truck and earthmover tyres show (8-20 F_z).
``front/rear.longitudinal_relaxation_m`` (default 0.5 m)
    Relaxation length of the longitudinal slip: the distance rolled over which the slip
    force builds up (Pacejka's transient slip; of the order of the radius of large tyres:
    0.3-1 R). It also keeps the slip law smooth at low speed, where slip over speed is stiff.
``front/rear.friction_static``, ``friction_sliding`` (defaults 0.8 and 0.6)
    Tyre-road friction at zero and at full slip (Fiala: mu falls linearly with the slip);
    dry gravel or asphalt; sliding <= static.
``front/rear.rolling_resistance`` (default 0.02)
    Rolling resistance coefficient f: moment f F_z R against the spin (large radial tyres on
    firm ground: 0.015-0.03).

Sign convention of the whole package (stated once, here): z is up, pitch phi is positive
nose-up, the front axle is a distance a ahead of the centre of gravity and the rear axle b
behind it, so the front tyre's top moves by z + a*phi and the rear by z - b*phi.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

__all__ = [
    "GRAVITY_M_S2",
    "Axle",
    "Vehicle",
    "VehicleFileError",
    "bundled_vehicle_names",
    "load_vehicle",
]

GRAVITY_M_S2 = 9.81
_VEHICLE_DIR = Path(__file__).parent / "vehicles"

DEFAULT_CG_HEIGHT_M = 1.2
DEFAULT_WHEEL_RADIUS_M = 0.8
DEFAULT_UNSPRUNG_MASS_KG = 0.0
DEFAULT_WHEEL_INERTIA_KG_M2 = 150.0
DEFAULT_SLIP_STIFFNESS_N = 5e5
DEFAULT_RELAXATION_M = 0.5
DEFAULT_FRICTION_STATIC = 0.8
DEFAULT_FRICTION_SLIDING = 0.6
DEFAULT_ROLLING_RESISTANCE = 0.02


class VehicleFileError(ValueError):
    """A vehicle file or vehicle parameter that is missing, unknown or out of range."""


def _check_range(where: str, key: str, value: float, *, positive: bool) -> None:
    ok = math.isfinite(value) and (value > 0.0 if positive else value >= 0.0)
    if not ok:
        allowed = "a finite number > 0" if positive else "a finite number >= 0"
        raise VehicleFileError(f"{where}: {key} = {value!r} is out of range; allowed: {allowed}")


@dataclass(frozen=True)
class Axle:
    """One axle and its tyre(s), lumped as one vertical spring-damper.

    Parameters
    ----------
    distance_m : float
        Horizontal distance from the centre of gravity to the axle [m], >= 0
        (a for the front axle, b for the rear).
    tyre_stiffness_n_m : float
        Vertical tyre stiffness of the axle, k1 or k2 [N/m], > 0.
    tyre_damping_n_s_m : float
        Vertical tyre damping of the axle, c1 or c2 [N s/m], >= 0.
    wheel_radius_m : float
        Loaded wheel radius [m], > 0.
    unsprung_mass_kg : float
        Mass of axle and wheels [kg], >= 0, counted inside the body mass.
    wheel_inertia_kg_m2 : float
        Spin inertia of the axle's wheels [kg m^2], > 0, counted inside the pitch inertia.
    longitudinal_slip_stiffness_n : float
        Longitudinal force per unit slip at zero slip [N], > 0.
    longitudinal_relaxation_m : float
        Relaxation length of the longitudinal slip [m], > 0.
    friction_static, friction_sliding : float
        Tyre-road friction coefficient at zero and full slip [1], 0 < sliding <= static.
    rolling_resistance : float
        Rolling resistance coefficient [1], >= 0 and < 1.
    """

    distance_m: float
    tyre_stiffness_n_m: float
    tyre_damping_n_s_m: float
    wheel_radius_m: float = DEFAULT_WHEEL_RADIUS_M
    unsprung_mass_kg: float = DEFAULT_UNSPRUNG_MASS_KG
    wheel_inertia_kg_m2: float = DEFAULT_WHEEL_INERTIA_KG_M2
    longitudinal_slip_stiffness_n: float = DEFAULT_SLIP_STIFFNESS_N
    longitudinal_relaxation_m: float = DEFAULT_RELAXATION_M
    friction_static: float = DEFAULT_FRICTION_STATIC
    friction_sliding: float = DEFAULT_FRICTION_SLIDING
    rolling_resistance: float = DEFAULT_ROLLING_RESISTANCE
    where: str = field(default="axle", compare=False, repr=False)

    def __post_init__(self) -> None:
        w = self.where
        _check_range(w, "distance_m", self.distance_m, positive=False)
        _check_range(w, "tyre_stiffness_n_m", self.tyre_stiffness_n_m, positive=True)
        _check_range(w, "tyre_damping_n_s_m", self.tyre_damping_n_s_m, positive=False)
        _check_range(w, "wheel_radius_m", self.wheel_radius_m, positive=True)
        _check_range(w, "unsprung_mass_kg", self.unsprung_mass_kg, positive=False)
        _check_range(w, "wheel_inertia_kg_m2", self.wheel_inertia_kg_m2, positive=True)
        _check_range(
            w, "longitudinal_slip_stiffness_n", self.longitudinal_slip_stiffness_n, positive=True
        )
        _check_range(w, "longitudinal_relaxation_m", self.longitudinal_relaxation_m, positive=True)
        _check_range(w, "friction_static", self.friction_static, positive=True)
        _check_range(w, "friction_sliding", self.friction_sliding, positive=True)
        if self.friction_sliding > self.friction_static:
            raise VehicleFileError(
                f"{w}: friction_sliding = {self.friction_sliding!r} is out of range; allowed: "
                f"<= friction_static = {self.friction_static!r}"
            )
        _check_range(w, "rolling_resistance", self.rolling_resistance, positive=False)
        if not self.rolling_resistance < 1.0:
            raise VehicleFileError(
                f"{w}: rolling_resistance = {self.rolling_resistance!r} is out of range; "
                "allowed: 0 <= rolling_resistance < 1"
            )


@dataclass(frozen=True)
class Vehicle:
    """Rigid body on two tyres (bounce and pitch), Fig. 1 of the paper.

    Parameters
    ----------
    name, description : str
    mass_kg : float
        Total mass m [kg], > 0.
    pitch_inertia_kg_m2 : float
        Pitch moment of inertia J about the centre of gravity [kg m^2], > 0.
    front, rear : Axle
        Front axle at a = ``front.distance_m`` ahead of, rear at b = ``rear.distance_m``
        behind the centre of gravity; a + b > 0.
    cg_height_m : float
        Centre-of-gravity height above the road at static equilibrium [m], > 0.
    """

    name: str
    description: str
    mass_kg: float
    pitch_inertia_kg_m2: float
    front: Axle
    rear: Axle
    cg_height_m: float = DEFAULT_CG_HEIGHT_M
    source: str = field(default="<in memory>", compare=False, repr=False)

    def __post_init__(self) -> None:
        w = self.source
        _check_range(w, "body.mass_kg", self.mass_kg, positive=True)
        _check_range(w, "body.pitch_inertia_kg_m2", self.pitch_inertia_kg_m2, positive=True)
        _check_range(w, "body.cg_height_m", self.cg_height_m, positive=True)
        if not self.front.distance_m + self.rear.distance_m > 0.0:
            raise VehicleFileError(
                f"{w}: front.distance_m + rear.distance_m = "
                f"{self.front.distance_m + self.rear.distance_m!r} is out of range; "
                "allowed: a + b > 0"
            )
        unsprung = self.front.unsprung_mass_kg + self.rear.unsprung_mass_kg
        if unsprung >= self.mass_kg:
            raise VehicleFileError(
                f"{w}: front.unsprung_mass_kg + rear.unsprung_mass_kg = {unsprung!r} is out of "
                f"range; allowed: less than body.mass_kg = {self.mass_kg!r} (it is part of it)"
            )

    # Short names as in the paper (m, J, a, b, k1, k2, c1, c2).
    @property
    def m(self) -> float:
        return self.mass_kg

    @property
    def J(self) -> float:  # noqa: N802 - the paper's symbol
        return self.pitch_inertia_kg_m2

    @property
    def a(self) -> float:
        return self.front.distance_m

    @property
    def b(self) -> float:
        return self.rear.distance_m

    @property
    def k1(self) -> float:
        return self.front.tyre_stiffness_n_m

    @property
    def k2(self) -> float:
        return self.rear.tyre_stiffness_n_m

    @property
    def c1(self) -> float:
        return self.front.tyre_damping_n_s_m

    @property
    def c2(self) -> float:
        return self.rear.tyre_damping_n_s_m

    @property
    def wheelbase_m(self) -> float:
        """Wheelbase a + b [m]."""
        return self.a + self.b

    def with_axles(self, **changes) -> Vehicle:
        """This vehicle with the same change to both axles (:class:`Axle` field -> value),
        validated as any vehicle is: ``with_axles(tyre_damping_n_s_m=0.0)``."""
        return replace(
            self, front=replace(self.front, **changes), rear=replace(self.rear, **changes)
        )

    def to_dict(self) -> dict:
        """The vehicle as the nested dict of its TOML file (for result metadata)."""

        def axle(x: Axle) -> dict:
            return {
                "distance_m": x.distance_m,
                "tyre_stiffness_n_m": x.tyre_stiffness_n_m,
                "tyre_damping_n_s_m": x.tyre_damping_n_s_m,
                "wheel_radius_m": x.wheel_radius_m,
                "unsprung_mass_kg": x.unsprung_mass_kg,
                "wheel_inertia_kg_m2": x.wheel_inertia_kg_m2,
                "longitudinal_slip_stiffness_n": x.longitudinal_slip_stiffness_n,
                "longitudinal_relaxation_m": x.longitudinal_relaxation_m,
                "friction_static": x.friction_static,
                "friction_sliding": x.friction_sliding,
                "rolling_resistance": x.rolling_resistance,
            }

        return {
            "name": self.name,
            "description": self.description,
            "body": {
                "mass_kg": self.mass_kg,
                "pitch_inertia_kg_m2": self.pitch_inertia_kg_m2,
                "cg_height_m": self.cg_height_m,
            },
            "front": axle(self.front),
            "rear": axle(self.rear),
        }

    @classmethod
    def from_dict(cls, data: dict, source: str = "<in memory>") -> Vehicle:
        """Build and validate a vehicle from the nested dict of a vehicle file."""
        return _parse(data, source)


_TOP_KEYS = {"name": str, "description": str, "body": dict, "front": dict, "rear": dict}
_BODY_REQUIRED = ("mass_kg", "pitch_inertia_kg_m2")
_BODY_OPTIONAL = {"cg_height_m": DEFAULT_CG_HEIGHT_M}
_AXLE_REQUIRED = ("distance_m", "tyre_stiffness_n_m", "tyre_damping_n_s_m")
_AXLE_OPTIONAL = {
    "wheel_radius_m": DEFAULT_WHEEL_RADIUS_M,
    "unsprung_mass_kg": DEFAULT_UNSPRUNG_MASS_KG,
    "wheel_inertia_kg_m2": DEFAULT_WHEEL_INERTIA_KG_M2,
    "longitudinal_slip_stiffness_n": DEFAULT_SLIP_STIFFNESS_N,
    "longitudinal_relaxation_m": DEFAULT_RELAXATION_M,
    "friction_static": DEFAULT_FRICTION_STATIC,
    "friction_sliding": DEFAULT_FRICTION_SLIDING,
    "rolling_resistance": DEFAULT_ROLLING_RESISTANCE,
}


def _number(source: str, key: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise VehicleFileError(
            f"{source}: {key} = {value!r} is not a number; allowed: a number in SI units"
        )
    return float(value)


def _table(source: str, section: str, table: dict, required, optional: dict) -> dict:
    known = set(required) | set(optional)
    for key in table:
        if key not in known:
            raise VehicleFileError(
                f"{source}: unknown key {section}.{key}; allowed keys in [{section}]: "
                f"{', '.join(sorted(known))}"
            )
    out = {}
    for key in required:
        if key not in table:
            raise VehicleFileError(f"{source}: missing key {section}.{key} (required)")
        out[key] = _number(source, f"{section}.{key}", table[key])
    for key, default in optional.items():
        out[key] = _number(source, f"{section}.{key}", table[key]) if key in table else default
    return out


def _parse(data: dict, source: str) -> Vehicle:
    for key in data:
        if key not in _TOP_KEYS:
            raise VehicleFileError(
                f"{source}: unknown key {key}; allowed top-level keys: {', '.join(_TOP_KEYS)}"
            )
    for key, typ in _TOP_KEYS.items():
        if key not in data:
            raise VehicleFileError(f"{source}: missing key {key} (required)")
        if not isinstance(data[key], typ):
            kind = "a table" if typ is dict else "a string"
            raise VehicleFileError(f"{source}: {key} = {data[key]!r} is not {kind}")
    body = _table(source, "body", data["body"], _BODY_REQUIRED, _BODY_OPTIONAL)
    axles = {
        side: Axle(
            **_table(source, side, data[side], _AXLE_REQUIRED, _AXLE_OPTIONAL),
            where=f"{source}: {side}",
        )
        for side in ("front", "rear")
    }
    return Vehicle(
        name=data["name"],
        description=data["description"],
        mass_kg=body["mass_kg"],
        pitch_inertia_kg_m2=body["pitch_inertia_kg_m2"],
        cg_height_m=body["cg_height_m"],
        front=axles["front"],
        rear=axles["rear"],
        source=source,
    )


def bundled_vehicle_names() -> list[str]:
    """Names of the vehicles shipped in ``models/vehicles`` (base, v1 ... v5)."""
    return sorted(p.stem for p in _VEHICLE_DIR.glob("*.toml"))


def load_vehicle(name_or_path: str | Path) -> Vehicle:
    """Load a vehicle by bundled name (``"v4"``) or by path (``"my/truck.toml"``).

    Raises
    ------
    VehicleFileError
        If the file does not exist, cannot be read (a folder, no permission), is not UTF-8
        or not valid TOML, or has a missing, unknown, non-numeric or out-of-range key; the
        message names file, key, value and what is allowed.
    """
    text = str(name_or_path)
    if text.endswith(".toml") or "/" in text or "\\" in text:
        path = Path(text)
    else:
        path = _VEHICLE_DIR / f"{text}.toml"
        if not path.exists():
            raise VehicleFileError(
                f"unknown vehicle {text!r}; bundled vehicles: "
                f"{', '.join(bundled_vehicle_names())}, or give a path to a .toml file"
            )
    if not path.exists():
        raise VehicleFileError(f"{path}: vehicle file not found")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise VehicleFileError(f"{path}: cannot read vehicle file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise VehicleFileError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise VehicleFileError(f"{path}: not valid TOML: {exc}") from exc
    return _parse(data, str(path))
