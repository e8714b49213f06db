"""Campaign configuration: a TOML file that expands into cases, each keyed by what determines it.

A campaign file (``campaigns/paper.toml`` is the embedded default)::

    name = "paper"
    description = "..."
    vehicles = ["base"]                 # bundled names or paths to vehicle .toml files
                                        #   (relative to this file's folder)
    speeds_m_s = [1.0, 2.0, 3.0]
    output_rate_hz = 100.0              # rate of the stored time series
    timestep_s = 0.001                  # MuJoCo step
    integrator = "RK4"                  # or "Euler", "implicitfast" (porpoise.models.Integrator)
    mode = "rig"                        # optional: or "drive" (docs/drive_mode.md), or
                                        #   "fiala" (docs/fiala_mode.md)
    # models = ["rig", "fiala"]         # or several, instead of mode: the same roads on each

    [drive]                             # optional, with a travelling mode among them
    wheel_radius = false                # drive: rigid-disc contact (geometric filtering)
    horizontal_forces = false           # drive: exact geometry, force along the road normal
    drive_at_ground = false             # drive: speed servo at the road, not at the CG
    driven_axles = "cg"                 # fiala: "front", "rear", "both" (torque at the
                                        #   wheels) or "cg" (servo); not "none" (coasting:
                                        #   scripts/ride.py, on a flat road only)
    touch_only = true                   # fiala: the Fiala normal force (false: the rig's law)
    drawbar_pull_n = 0.0                # fiala: a drawbar pull [N] ...
    drawbar_height_m = 0.5              #   ... at this height above the road [m]

    [harmonic]                          # optional: harmonic roads
    amplitude_m = 0.015
    frequencies_hz = [0.5, 1.0, 1.5]    # or wavelengths_m = [...], not both
    settle_s = 0.0                      # 0 = automatic from the vehicle's slowest decay
    steady_s = 10.0                     # record kept after the transient, for the sine fit
    start = "abrupt"                    # or "ramp" (faded in over ramp_s), or both in a list
    ramp_s = 20.0                       # ramp duration [s], with start = "ramp"
    sweep = "none"                      # or "up", "down", "up-down": frequency sweeps, each
                                        #   case starting from the previous one's final state
    singles = true                      # independent rides per frequency as well (default:
                                        #   true without sweep, false with); or a list of Hz
    stop = "steady"                     # an independent ride ends once its steady response
                                        #   is measured (sim.steady_stop), at most at
                                        #   settle_s + steady_s; or "duration": always there
    stop_rtol = 1e-4                    # consecutive windows' fundamentals agreeing to this

    [random]                            # optional: random roads
    gd_omega0_m3 = 1.55e-4              # or gd_n0_m3 = ..., or iso_class = "D"
    waviness = 2.0
    duration_s = 150.0
    seeds = [1]
    min_wavelength_m = 0.0              # optional band limits; 0 = automatic per speed:
    max_wavelength_m = 0.0              #   V / (0.4 output_rate_hz) .. V / 0.3 Hz
    amplitudes = "gaussian"             # or "random_phase" (see roads.random_road)
    same_profile = false                # true: one spatial profile per seed at every speed
                                        #   (common random numbers), band fixed in space:
                                        #   V_max / (0.4 output_rate_hz) .. V_max / 0.3 Hz
    profile = ""                        # or a measured road: a CSV of distance, height [m]
                                        #   (roads.MeasuredRoad), relative to this file;
                                        #   the spectrum keys then give the ensemble value

    [postproc]                          # optional
    band_lo_hz = 0.5
    band_hi_hz = 20.0
    confidence = 0.90
    welch_segment_s = 20.0
    bundled = true                      # also the bundled vehicles: Figs. 4-5 (versions 1-5
                                        #   against base) and their sensitivity; false: the
                                        #   campaign's vehicles only (faster)

Every key is checked before any case runs: an unknown key, a wrong type, an impossible value
or an unknown vehicle fails at once with a message naming the file, the key and the value.
"""

from __future__ import annotations

import enum
import functools
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field, replace
from functools import cached_property, partial
from pathlib import Path

from porpoise.models import (
    DrivenAxles,
    DriveOptions,
    Integrator,
    Mode,
    Vehicle,
    VehicleFileError,
    bundled_vehicle_names,
    ideal_wheels,
    load_vehicle,
    plugin_source_sha256,
    slowest_time_constant_s,
)
from porpoise.roads import (
    HarmonicRoad,
    IsoClass,
    RoadSpectrum,
    Start,
    started_road,
    sweep_continuation,
)

from .onset import OnsetSearch, OnsetSpec

__all__ = [
    "CASE_MODEL_VERSION",
    "Branch",
    "Sweep",
    "Case",
    "CaseKind",
    "CampaignConfig",
    "CampaignConfigError",
    "HarmonicSpec",
    "PostprocSpec",
    "RandomSpec",
    "bundled_campaign_names",
    "campaign_path",
    "default_campaign_path",
    "load_campaign",
]

# Bump when a change of the simulation code changes the numbers of an existing case: it is
# part of every case key, so stored results of the old code are run again.
CASE_MODEL_VERSION = 2  # 2: step-rate maximum tyre force in the lift-off statistics
# The same for the travelling modes' MJCF alone (part of drive and Fiala case keys only, so
# that rig keys stay): 2: the chassis carries the slide along x (no 1e-3 kg carriage body;
# 1e-7 of the results, but up to 26 % in the full model's non-periodic rides at 1 m/s).
TRAVEL_MODEL_VERSION = 2


class CampaignConfigError(ValueError):
    """A campaign file with a missing, unknown or impossible entry."""


class CaseKind(enum.Enum):
    HARMONIC = "harmonic"
    RANDOM = "random"


class Sweep(enum.Enum):
    """Frequency sweeps of a harmonic campaign, at each speed (value = the campaign key)."""

    NONE = "none"
    UP = "up"
    DOWN = "down"
    UP_DOWN = "up-down"

    @property
    def branches(self) -> tuple[Branch, ...]:
        """The sweep branches this choice runs."""
        return {
            Sweep.NONE: (),
            Sweep.UP: (Branch.UP,),
            Sweep.DOWN: (Branch.DOWN,),
            Sweep.UP_DOWN: (Branch.UP, Branch.DOWN),
        }[self]


class Branch(enum.Enum):
    """How a harmonic case started: on its own, or continuing an up or a down sweep."""

    SINGLE = "single"
    UP = "up"
    DOWN = "down"


def bundled_campaign_dir() -> Path:
    """Folder of the bundled campaign files (package data ``porpoise.campaigns``)."""
    from importlib.resources import files

    return Path(str(files("porpoise.campaigns")))


def bundled_campaign_names() -> list[str]:
    """Names of the bundled campaigns (``paper``, ``quick``, ...), sorted."""
    return sorted(p.stem for p in bundled_campaign_dir().glob("*.toml"))


def default_campaign_path() -> Path:
    """The bundled paper campaign, ``campaigns/paper.toml``."""
    return bundled_campaign_dir() / "paper.toml"


def campaign_path(ref: str | Path | None) -> Path:
    """The file a campaign reference names: an existing path, or a bundled campaign's name.

    A bare name without folder or suffix (``"ablation"``) is a bundled campaign; anything
    else is a path. None is the paper campaign.

    Raises
    ------
    CampaignConfigError
        If the path does not exist or the name is not bundled.
    """
    if ref is None:
        return default_campaign_path()
    p = Path(ref)
    if p.exists():
        return p
    names = bundled_campaign_names()
    if p.name == str(ref) and not p.suffix and str(ref) in names:
        return bundled_campaign_dir() / f"{ref}.toml"
    raise CampaignConfigError(
        f"{ref}: campaign file not found; allowed: a path to a campaign .toml or a bundled "
        f"campaign's name ({', '.join(names)})"
    )


def _err(src: str, key: str, value, allowed: str) -> CampaignConfigError:
    return CampaignConfigError(f"{src}: {key} = {value!r} is not allowed; allowed: {allowed}")


def _num(src: str, key: str, value, *, lo: float = -math.inf, lo_open=False, allowed="") -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _err(src, key, value, allowed or "a finite number")
    value = float(value)
    if value < lo or (lo_open and value == lo):
        raise _err(src, key, value, allowed or (f"> {lo}" if lo_open else f">= {lo}"))
    return value


def _num_list(src: str, key: str, value, *, allowed: str) -> tuple[float, ...]:
    if not isinstance(value, list) or not value:
        raise _err(src, key, value, f"a non-empty list of numbers, each {allowed}")
    out = tuple(
        _num(src, f"{key}[{i}]", x, lo=0.0, lo_open=True, allowed=allowed)
        for i, x in enumerate(value)
    )
    if len(set(out)) != len(out):
        raise _err(src, key, value, "a list without repeated values")
    return out


def _check_keys(src: str, section: str, table: dict, allowed: set[str]) -> None:
    for key in table:
        if key not in allowed:
            where = f"{section}.{key}" if section else key
            raise CampaignConfigError(
                f"{src}: unknown key {where}; allowed: {', '.join(sorted(allowed))}"
            )


@dataclass(frozen=True)
class HarmonicSpec:
    """Harmonic-road cases: one per (vehicle, speed, frequency or wavelength).

    ``settle_s`` = 0 picks the transient length from the vehicle and speed: the rear wheel's
    delay (a + b)/V plus 7 time constants of the slowest-decaying mode (e^-7 < 0.1 %).

    ``starts`` are how the independent rides enter the road (each frequency once per start;
    a sweep's first ride enters with the first of them);
    ``sweep`` adds, per speed, chains of rides over the frequencies in ascending (up) and/or
    descending (down) order, each starting from the previous ride's final state on a
    phase-continuous road (:func:`porpoise.roads.sweep_continuation`). ``singles`` are the
    frequencies [Hz] (or, with wavelengths, all of them) also run as independent rides.
    ``stop = "steady"`` ends an independent ride once consecutive windows after its settle
    time agree to ``stop_rtol`` (:class:`porpoise.sim.steady_stop.SteadyStop`), at most at
    settle + steady_s; sweep cases always run their duration (the next starts from their
    final state).
    """

    amplitude_m: float = 0.015
    frequencies_hz: tuple[float, ...] = ()
    wavelengths_m: tuple[float, ...] = ()
    settle_s: float = 0.0
    steady_s: float = 10.0
    starts: tuple[Start, ...] = (Start.ABRUPT,)
    ramp_s: float = 20.0
    sweep: Sweep = Sweep.NONE
    singles: tuple[float, ...] | None = None
    stop: str = "steady"
    stop_rtol: float = 1e-4

    def __post_init__(self) -> None:
        if bool(self.frequencies_hz) == bool(self.wavelengths_m):
            raise CampaignConfigError(
                "harmonic: give exactly one of frequencies_hz and wavelengths_m"
            )

    def single_inputs(self, inputs: tuple[float, ...]) -> tuple[float, ...]:
        """Of the frequencies or wavelengths ``inputs``, those run as independent rides."""
        if self.singles is None:
            return inputs if self.sweep is Sweep.NONE else ()
        return tuple(x for x in inputs if x in self.singles)


@dataclass(frozen=True)
class RandomSpec:
    """Random-road cases: one per (vehicle, speed, seed), or per (vehicle, speed) on a
    measured profile.

    By default each speed drives its own road: a realisation of ``spectrum`` whose
    wavelength band V / (0.4 output_rate_hz) .. V / 0.3 Hz is what that speed turns into
    0.3 Hz .. 0.4 output rate, so two speeds see unrelated profiles (at 6 and 12 m/s the
    band is 0.15-20 m and 0.3-40 m). ``same_profile`` drives one spatial profile per seed at
    every speed (common random numbers: speeds differ by the speed alone): its band is fixed
    in space, ``min_wavelength_m`` or V_max / (0.4 output_rate_hz) (no content the stored
    series could alias at the top speed) to ``max_wavelength_m`` or V_max / 0.3 Hz, and its
    length that of the fastest ride. A slower speed V then has road content only up to
    0.4 output_rate_hz V / V_max: bands above hold none (the report says so; 1000 Hz output
    covers 0.5-20 Hz at 1-12 m/s). ``profile`` (absolute path) drives a measured road,
    the same at every speed; ``spectrum`` is then only the reference of the ensemble value.
    """

    spectrum: RoadSpectrum = field(default_factory=RoadSpectrum.paper)
    duration_s: float = 150.0
    seeds: tuple[int, ...] = (1,)
    min_wavelength_m: float = 0.0
    max_wavelength_m: float = 0.0
    amplitudes: str = "gaussian"
    same_profile: bool = False
    profile: str = ""


@dataclass(frozen=True)
class PostprocSpec:
    """Post-processing options: third-octave range, confidence level, Welch segment length."""

    band_lo_hz: float = 0.5
    band_hi_hz: float = 20.0
    confidence: float = 0.90
    welch_segment_s: float = 20.0
    bundled: bool = True

    def __post_init__(self) -> None:
        if not 0.0 < self.band_lo_hz < self.band_hi_hz:
            raise CampaignConfigError(
                f"postproc: band_lo_hz = {self.band_lo_hz!r}, band_hi_hz = {self.band_hi_hz!r}; "
                "allowed: 0 < band_lo_hz < band_hi_hz"
            )
        if not 0.0 < self.confidence < 1.0:
            raise CampaignConfigError(
                f"postproc: confidence = {self.confidence!r}; allowed: 0 < confidence < 1"
            )


@dataclass(frozen=True)
class Case:
    """One ride of a campaign.

    Attributes
    ----------
    kind : CaseKind
    vehicle : Vehicle
    speed_m_s : float
    duration_s : float
        Simulated time [s] (settle + steady for harmonic cases).
    output_rate_hz, timestep_s : float
    amplitude_m, wavelength_m : float
        Harmonic road (0 for random cases).
    settle_s : float
        Transient to discard before the sine fit [s] (harmonic cases).
    spectrum : RoadSpectrum or None, seed : int
        Random road; ``min_wavelength_m``/``max_wavelength_m`` its band limits (0 = default).
    profile_length_m : float
        Length of the one profile every speed drives (``same_profile``; 0 = per speed).
    profile_path, profile_sha256 : str
        A measured road instead (``profile``): its CSV and the SHA-256 of its bytes.
    integrator : Integrator
    mode : Mode
    drive : DriveOptions
        Drive-mode switches (enter the key only for drive cases, so rig keys are unchanged).
    start : Start, ramp_s : float
        How the ride (or, in a sweep, its chain) enters the road; ramp duration [s].
    branch : Branch
        ``SINGLE`` (an independent ride) or the sweep this case continues.
    stop_rtol : float
        > 0: the ride ends once its steady response is measured to this tolerance
        (:meth:`stop_rule`), at most at duration_s; 0: it runs its duration.
    previous : Case or None
        In a sweep, the case whose final state and road this one continues (None for an
        independent ride and for the first case of a chain).
    """

    kind: CaseKind
    vehicle: Vehicle
    speed_m_s: float
    duration_s: float
    output_rate_hz: float
    timestep_s: float
    integrator: Integrator = Integrator.RK4
    amplitude_m: float = 0.0
    wavelength_m: float = 0.0
    settle_s: float = 0.0
    spectrum: RoadSpectrum | None = None
    seed: int = 0
    min_wavelength_m: float = 0.0
    max_wavelength_m: float = 0.0
    amplitudes: str = "gaussian"
    profile_length_m: float = 0.0
    profile_path: str = ""
    profile_sha256: str = ""
    mode: Mode = Mode.RIG
    drive: DriveOptions = field(default_factory=DriveOptions)
    step: str = ""
    start: Start = Start.ABRUPT
    ramp_s: float = 0.0
    branch: Branch = Branch.SINGLE
    stop_rtol: float = 0.0
    previous: Case | None = field(default=None, repr=False)

    def stop_rule(self):
        """The :class:`~porpoise.sim.steady_stop.SteadyStop` of the case, or None."""
        if self.stop_rtol <= 0.0:
            return None
        from .steady_stop import SteadyStop

        return SteadyStop(self.input_frequency_hz, self.settle_s, self.stop_rtol)

    @property
    def input_frequency_hz(self) -> float:
        """Input frequency V / lambda [Hz] of a harmonic case (0 for random cases)."""
        return self.speed_m_s / self.wavelength_m if self.kind is CaseKind.HARMONIC else 0.0

    def to_attrs(self) -> dict:
        """Everything that determines the case's result, as plain JSON-able values."""
        out = {
            "kind": self.kind.value,
            "vehicle": self.vehicle.to_dict(),
            "speed_m_s": self.speed_m_s,
            "duration_s": self.duration_s,
            "output_rate_hz": self.output_rate_hz,
            "timestep_s": self.timestep_s,
            "integrator": self.integrator.name,
            "model_version": CASE_MODEL_VERSION,
        }
        if self.kind is CaseKind.HARMONIC:
            out |= {
                "amplitude_m": self.amplitude_m,
                "wavelength_m": self.wavelength_m,
                "settle_s": self.settle_s,
                "start": self.start.value,
                "branch": self.branch.value,
            }
            if self.start is Start.RAMP:
                out["ramp_s"] = self.ramp_s
            if self.previous is not None:
                out["previous"] = self.previous.key
            if self.stop_rtol > 0.0:  # only where used: fixed-length keys stay as they were
                out["stop_rtol"] = self.stop_rtol
        else:
            out |= {
                "gd_n0_m3": self.spectrum.gd_n0_m3,
                "waviness": self.spectrum.waviness,
                "seed": self.seed,
                "min_wavelength_m": self.min_wavelength_m,
                "max_wavelength_m": self.max_wavelength_m,
                "amplitudes": self.amplitudes,
            }
            # Only where used, so the keys of other campaigns' cases stay as they were.
            if self.profile_length_m:
                out["profile_length_m"] = self.profile_length_m
            if self.profile_sha256:
                out["profile_sha256"] = self.profile_sha256
        if self.mode is not Mode.RIG:
            out |= {
                "mode": self.mode.value,
                "drive": self.drive.to_attrs(),
                "travel_model_version": TRAVEL_MODEL_VERSION,
            }
        if self.mode is Mode.FIALA:
            out["tyre_plugin_sha256"] = plugin_source_sha256()
        if self.step:
            out["ablation_step"] = self.step
        return out

    @cached_property
    def key(self) -> str:
        """sha256 (first 16 hex digits) of :meth:`to_attrs` in canonical JSON (a sweep's case
        includes its predecessor's key, so it changes whenever anything before it does)."""
        text = json.dumps(self.to_attrs(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def label(self) -> str:
        """Short human-readable name of the case."""
        v = f"{self.vehicle.name} V={self.speed_m_s:g} m/s"
        if self.mode is not Mode.RIG:
            v = f"{v} {self.mode.value}"
        if self.step:
            v = f"{v} [{self.step}]"
        if self.kind is CaseKind.HARMONIC:
            how = self.start.value if self.branch is Branch.SINGLE else f"sweep {self.branch.value}"
            return f"{v} harmonic f={self.input_frequency_hz:.4g} Hz A={self.amplitude_m:g} m {how}"
        if self.profile_path:
            return f"{v} measured {Path(self.profile_path).name}"
        return f"{v} random seed={self.seed}"

    def road(self):
        """The road this case drives on.

        A random road starts (a + b) behind the front wheel's start, so the rear wheel is on
        it from t = 0 (:attr:`start_distance_m`). Unless the campaign sets band limits, it
        holds wavelengths from V / (0.4 output rate) (no content the stored series could
        alias: 40 Hz at 100 Hz) to V / 0.3 Hz (below the 0.5 Hz band's lower edge, 0.45 Hz).
        """
        if self.kind is CaseKind.HARMONIC:
            if self.previous is not None:  # the sweep goes on where the previous case ended
                return sweep_continuation(
                    self.previous.road(),
                    self.wavelength_m,
                    at_m=self.start_distance_m,
                    keep_m=self.vehicle.wheelbase_m + 1.0,
                )
            road = HarmonicRoad(wavelength_m=self.wavelength_m, amplitude_m=self.amplitude_m)
            return started_road(road, self.start, self.ramp_s, self.speed_m_s)
        from porpoise.roads import RandomRoad, ride_length_m

        if self.profile_path:
            return _measured_road(self.profile_path)
        lam_min = self.min_wavelength_m or self.speed_m_s / (0.4 * self.output_rate_hz)
        # At least 5 samples per shortest wavelength (the road model's interpolation).
        spacing = 0.01
        while spacing > lam_min / 5.0:
            spacing /= 2.0
        if self.profile_length_m:
            length = math.ceil(self.profile_length_m / spacing) * spacing
        else:
            length = ride_length_m(self.speed_m_s, self.duration_s, self.start_distance_m, spacing)
        lam_max = self.max_wavelength_m or min(self.speed_m_s / 0.3, length)
        return RandomRoad(
            spectrum=self.spectrum,
            seed=self.seed,
            length_m=length,
            spacing_m=spacing,
            min_wavelength_m=lam_min,
            max_wavelength_m=lam_max,
            amplitudes=self.amplitudes,
        )

    @property
    def start_distance_m(self) -> float:
        """Front wheel's distance along the road at t = 0 [m]: a + b on random roads; in a
        sweep, where the previous case ended."""
        if self.previous is not None:
            p = self.previous
            return p.start_distance_m + p.speed_m_s * p.duration_s
        return self.vehicle.wheelbase_m if self.kind is CaseKind.RANDOM else 0.0


@functools.lru_cache(maxsize=4)
def _measured_road(path: str):
    """The measured road of a campaign, read once per process (reading is pure Python)."""
    from porpoise.roads import MeasuredRoad

    return MeasuredRoad(path)


def _without_unsprung(vehicle: Vehicle) -> Vehicle:
    return vehicle.with_axles(unsprung_mass_kg=0.0)


def _same(vehicle: Vehicle) -> Vehicle:
    return vehicle


@dataclass(frozen=True)
class Step:
    """One model a campaign runs its roads on: a step of the ablation ladder, or one of the
    campaign's ``models``.

    Attributes
    ----------
    name : str
        The step's name (in case keys and labels; "" for a campaign of one model).
    mode : Mode
    drive : DriveOptions
    vehicle : callable(Vehicle) -> Vehicle
        What the step changes in the file's vehicle (e.g. without the unsprung masses).
    """

    name: str
    mode: Mode
    drive: DriveOptions
    vehicle: object = _same

    @property
    def vehicle_note(self) -> str:
        """What the step changes in the vehicle, in words ("" for nothing)."""
        return _VEHICLE_NOTES.get(self.vehicle, "")


_VEHICLE_NOTES = {
    _without_unsprung: "no unsprung masses",
    ideal_wheels: "the drive mode's wheels: light spins, 10x slip stiffness, no rolling resistance",
}

#: The assumption ladder of the ablation, each step relaxing one more of the paper's
#: simplifications: (mode, DriveOptions, vehicle transform); the Fiala steps take their
#: driven axles and drawbar from the [ablation] table. ``drive_at_ground`` is not a step: a
#: stiff servo at the road pins the ground point and in effect adds m h^2 to the pitch
#: inertia (docs/drive_mode.md), which no real drive does.
ABLATION_STEPS = {
    "rig": (Mode.RIG, DriveOptions(), _without_unsprung),
    "unsprung_mass": (Mode.RIG, DriveOptions(), _same),
    "wheel_radius": (Mode.DRIVE, DriveOptions(wheel_radius=True), _same),
    "horizontal_forces": (
        Mode.DRIVE,
        DriveOptions(wheel_radius=True, horizontal_forces=True),
        _same,
    ),
    "touch_only": (Mode.FIALA, DriveOptions(), ideal_wheels),
    "rolling_wheels": (Mode.FIALA, DriveOptions(), _same),
    "drive_torque": (Mode.FIALA, None, _same),  # [ablation] driven_axles
    "drawbar_pull": (Mode.FIALA, None, _same),  # and drawbar_pull_n, drawbar_height_m
}


def _onset_case(amplitude_m, *, vehicle, speed_m_s, freq_hz, start, settle_s, steady_s, common):
    """The ride of an onset search at one amplitude (:meth:`CampaignConfig.onset_searches`)."""
    return Case(
        CaseKind.HARMONIC,
        vehicle,
        speed_m_s,
        settle_s + steady_s,
        amplitude_m=amplitude_m,
        wavelength_m=speed_m_s / freq_hz,
        settle_s=settle_s,
        start=start,
        step="onset",
        **common,
    )


def _settle_s(vehicle: Vehicle, speed_m_s: float) -> float:
    """Transient to drop: the rear input starts (a + b)/V late, then 7 slowest time constants.

    e^-7 leaves < 0.1 % of the initial transient; rounded up to 0.1 s so that durations are
    whole numbers of steps and output samples.
    """
    t = vehicle.wheelbase_m / speed_m_s + 7.0 * slowest_time_constant_s(vehicle)
    return math.ceil(10.0 * t) / 10.0


@dataclass(frozen=True)
class CampaignConfig:
    """A whole campaign, validated; :meth:`cases` expands it."""

    name: str
    description: str
    vehicles: tuple[Vehicle, ...]
    speeds_m_s: tuple[float, ...]
    output_rate_hz: float = 100.0
    timestep_s: float = 0.001
    integrator: Integrator = Integrator.RK4
    mode: Mode = Mode.RIG
    drive: DriveOptions = field(default_factory=DriveOptions)
    harmonic: HarmonicSpec | None = None
    random: RandomSpec | None = None
    postproc: PostprocSpec = field(default_factory=PostprocSpec)
    ablation: tuple[str, ...] = ()
    ablation_drive: DriveOptions = field(default_factory=DriveOptions)
    models: tuple[Mode, ...] = ()
    onset: OnsetSpec | None = None
    source: str = "<in memory>"

    def __post_init__(self) -> None:
        from .preflight import check_campaign  # names, distinct vehicles, step, Nyquist

        check_campaign(self)

    def steps(self) -> list[Step]:
        """The models the campaign runs its roads on, in order: the ablation ladder, the
        ``models`` list, or the one ``mode``."""
        if self.ablation:
            out = []
            for name in self.ablation:
                mode, drive, vehicle = ABLATION_STEPS[name]
                if drive is None:  # the torque steps: the [ablation] table's drive
                    drive = self.ablation_drive
                    if name == "drive_torque":
                        drive = replace(drive, drawbar_pull_n=0.0)
                out.append(Step(name, mode, drive, vehicle))
            return out
        if len(self.models) > 1:
            return [Step(m.value, m, self.model_drive(m)) for m in self.models]
        return [Step("", self.mode, self.drive)]

    def model_drive(self, mode: Mode) -> DriveOptions:
        """The [drive] table's switches that act in ``mode`` (the rest at their defaults)."""
        d, default = self.drive, DriveOptions()
        if mode is Mode.RIG:
            return default
        if mode is Mode.DRIVE:
            return replace(
                default,
                wheel_radius=d.wheel_radius,
                horizontal_forces=d.horizontal_forces,
                drive_at_ground=d.drive_at_ground,
                spacing_m=d.spacing_m,
            )
        return replace(d, wheel_radius=False, horizontal_forces=False, drive_at_ground=False)

    def cases(self) -> list[Case]:
        """All cases, harmonic first, in a stable order (per step, if several)."""
        return [c for cases in self.step_cases().values() for c in cases]

    def onset_searches(self) -> list[OnsetSearch]:
        """The lift-off onset searches of the ``[onset]`` table (none without it), one per
        (vehicle, speed, frequency, start), each at the start of its bisection."""
        o = self.onset
        if o is None:
            return []
        common = {
            "output_rate_hz": self.output_rate_hz,
            "timestep_s": self.timestep_s,
            "integrator": self.integrator,
            "mode": self.mode,
            "drive": self.drive,
        }
        out = []
        for vehicle in self.vehicles:
            for v in self.speeds_m_s:
                settle = o.settle_s if o.settle_s > 0.0 else _settle_s(vehicle, v)
                for f in o.frequencies_hz:
                    for start in o.starts:
                        ramp = o.ramp_s if start is Start.RAMP else 0.0

                        make_case = partial(
                            _onset_case,
                            vehicle=vehicle,
                            speed_m_s=v,
                            freq_hz=f,
                            start=start,
                            settle_s=settle + ramp,
                            steady_s=o.steady_s,
                            common=common | {"ramp_s": ramp},
                        )
                        out.append(OnsetSearch(vehicle, v, f, start, o, make_case))
        return out

    def step_cases(self) -> dict[str, list[Case]]:
        """The cases of each step, in order ({"": all} for a campaign of one model)."""
        return {step.name: self._cases(step) for step in self.steps()}

    def _cases(self, step: Step):
        out: list[Case] = []
        common = {
            "output_rate_hz": self.output_rate_hz,
            "timestep_s": self.timestep_s,
            "integrator": self.integrator,
            "mode": step.mode,
            "drive": step.drive,
            "step": step.name,
        }
        for vehicle in self.vehicles:
            vehicle = step.vehicle(vehicle)
            if self.harmonic is not None:
                for v in self.speeds_m_s:
                    out += self._harmonic_cases(vehicle, v, common)
            r = self.random
            if r is not None:
                road = self._random_road_fields()
                for v in self.speeds_m_s:
                    for seed in (0,) if r.profile else r.seeds:
                        out.append(
                            Case(
                                CaseKind.RANDOM,
                                vehicle,
                                v,
                                r.duration_s,
                                spectrum=r.spectrum,
                                seed=seed,
                                amplitudes=r.amplitudes,
                                **road,
                                **common,
                            )
                        )
        return out

    def _random_road_fields(self) -> dict:
        """The Case fields of the random roads: band limits as given (0 = per speed), or
        fixed in space for ``same_profile``, or the measured ``profile``."""
        r = self.random
        if r.profile:
            return {"profile_path": r.profile, "profile_sha256": _measured_road(r.profile).sha256}
        if not r.same_profile:
            return {"min_wavelength_m": r.min_wavelength_m, "max_wavelength_m": r.max_wavelength_m}
        v_max = max(self.speeds_m_s)
        lam_min = r.min_wavelength_m or v_max / (0.4 * self.output_rate_hz)
        length = max(v.wheelbase_m for v in self.vehicles) + v_max * r.duration_s + 1.0
        return {
            "min_wavelength_m": lam_min,
            "max_wavelength_m": r.max_wavelength_m or min(v_max / 0.3, length),
            "profile_length_m": length,
        }

    def _harmonic_cases(self, vehicle: Vehicle, speed_m_s: float, common: dict) -> list[Case]:
        """At one speed: the independent rides, then the up and down sweep chains."""
        h = self.harmonic
        settle = h.settle_s if h.settle_s > 0.0 else _settle_s(vehicle, speed_m_s)
        lambdas = h.wavelengths_m or tuple(speed_m_s / f for f in h.frequencies_hz)
        singles = h.single_inputs(h.wavelengths_m or h.frequencies_hz)
        common = common | {"amplitude_m": h.amplitude_m}

        def how(start: Start) -> tuple[float, dict]:
            # A ramped start needs its ramp on top of the transient before anything is fitted.
            if start is Start.RAMP:
                return settle + h.ramp_s, {"start": start, "ramp_s": h.ramp_s}
            return settle, {"start": start}

        out = []
        stop_rtol = h.stop_rtol if h.stop == "steady" else 0.0
        for start in h.starts:
            first_settle, kw = how(start)
            for lam, x in zip(lambdas, h.wavelengths_m or h.frequencies_hz, strict=True):
                if x in singles:
                    out.append(
                        Case(
                            CaseKind.HARMONIC,
                            vehicle,
                            speed_m_s,
                            first_settle + h.steady_s,
                            wavelength_m=lam,
                            settle_s=first_settle,
                            stop_rtol=stop_rtol,
                            **common,
                            **kw,
                        )
                    )
        first_settle, kw = how(h.starts[0])
        common |= kw
        for branch in h.sweep.branches:
            # Up: rising frequency, falling wavelength.
            order = sorted(lambdas, reverse=branch is Branch.UP)
            previous = None
            for lam in order:
                s = settle if previous is not None else first_settle
                previous = Case(
                    CaseKind.HARMONIC,
                    vehicle,
                    speed_m_s,
                    s + h.steady_s,
                    wavelength_m=lam,
                    settle_s=s,
                    branch=branch,
                    previous=previous,
                    **common,
                )
                out.append(previous)
        return out

    def to_attrs(self) -> dict:
        return {
            "name": self.name,
            "description": self.description,
            "source": self.source,
            "vehicles": [v.name for v in self.vehicles],
            "speeds_m_s": list(self.speeds_m_s),
            "output_rate_hz": self.output_rate_hz,
            "timestep_s": self.timestep_s,
            "integrator": self.integrator.name,
            "mode": self.mode.value,
            "models": [m.value for m in self.models],
            "drive": self.drive.to_attrs(),
            "ablation": list(self.ablation),
            "onset": None
            if self.onset is None
            else {
                "frequencies_hz": list(self.onset.frequencies_hz),
                "starts": [s.value for s in self.onset.starts],
                "ramp_s": self.onset.ramp_s,
                "amplitude_min_m": self.onset.amplitude_min_m,
                "amplitude_max_m": self.onset.amplitude_max_m,
                "steps": self.onset.steps,
                "steady_s": self.onset.steady_s,
                "settle_s": self.onset.settle_s,
            },
            "postproc": {
                "band_lo_hz": self.postproc.band_lo_hz,
                "band_hi_hz": self.postproc.band_hi_hz,
                "confidence": self.postproc.confidence,
                "welch_segment_s": self.postproc.welch_segment_s,
                "bundled": self.postproc.bundled,
            },
        }


_TOP = {
    "onset",
    "models",
    "ablation",
    "integrator",
    "mode",
    "drive",
    "name",
    "description",
    "vehicles",
    "speeds_m_s",
    "output_rate_hz",
    "timestep_s",
    "harmonic",
    "random",
    "postproc",
}
_HARM = {
    "amplitude_m",
    "frequencies_hz",
    "wavelengths_m",
    "settle_s",
    "steady_s",
    "start",
    "ramp_s",
    "sweep",
    "singles",
    "stop",
    "stop_rtol",
}
_RAND = {
    "gd_omega0_m3",
    "gd_n0_m3",
    "iso_class",
    "waviness",
    "duration_s",
    "seeds",
    "min_wavelength_m",
    "max_wavelength_m",
    "amplitudes",
    "same_profile",
    "profile",
}
# Keys that describe a generated road, meaningless with a measured profile.
_GENERATED = ("seeds", "min_wavelength_m", "max_wavelength_m", "amplitudes", "same_profile")
_POST = {"band_lo_hz", "band_hi_hz", "confidence", "welch_segment_s", "bundled"}


_DRIVE_KEYS = {
    Mode.DRIVE: {"wheel_radius", "horizontal_forces", "drive_at_ground"},
    Mode.FIALA: {"driven_axles", "touch_only", "drawbar_pull_n", "drawbar_height_m"},
}


def _parse_drive_table(src: str, t: dict, section: str, allowed: set[str]) -> dict:
    """The switches of a [drive] (or [ablation]) table as DriveOptions keyword arguments."""
    _check_keys(src, section, t, allowed)
    kw = {}
    for key, value in t.items():
        where = f"{section}.{key}"
        if key == "driven_axles":
            names = [d.value for d in DrivenAxles]
            if value not in names:
                raise _err(src, where, value, " or ".join(repr(n) for n in names))
            kw[key] = DrivenAxles(value)
        elif key in ("drawbar_pull_n", "drawbar_height_m"):
            unit = "N" if key.endswith("_n") else "m"
            kw[key] = _num(src, where, value, lo=0.0, allowed=f">= 0 {unit}")
        elif key in _DRIVE_KEYS[Mode.DRIVE] | {"touch_only"}:
            if not isinstance(value, bool):
                raise _err(src, where, value, "true or false")
            kw[key] = value
    return kw


def _parse_drive(src: str, data: dict) -> tuple[Mode, tuple[Mode, ...], DriveOptions]:
    """``mode`` or ``models``, and the [drive] table of the travelling modes among them."""
    modes = [m.value for m in Mode]
    if "mode" in data and "models" in data:
        raise CampaignConfigError(
            f"{src}: mode and models both given; allowed: one of them (models runs the same "
            "roads on several)"
        )
    if "models" in data:
        given = data["models"]
        if (
            not isinstance(given, list)
            or len(given) < 2
            or not all(x in modes for x in given)
            or len(set(given)) != len(given)
        ):
            raise _err(src, "models", given, f"a list of two or more distinct values of {modes}")
        models = tuple(Mode(x) for x in given)
    else:
        name = data.get("mode", Mode.RIG.value)
        if name not in modes:
            raise _err(src, "mode", name, " or ".join(repr(m) for m in modes))
        models = (Mode(name),)
    if "drive" not in data:
        return models[0], models, DriveOptions()
    t = data["drive"]
    if not isinstance(t, dict):
        raise _err(src, "drive", t, "a table")
    allowed = set().union(*(_DRIVE_KEYS.get(m, set()) for m in models))
    if not allowed:
        raise CampaignConfigError(
            f"{src}: [drive] is given but the campaign rides only mode 'rig'; allowed: [drive] "
            "with mode or models 'drive' or 'fiala'"
        )
    kw = _parse_drive_table(src, t, "drive", allowed)
    if kw.get("driven_axles") is DrivenAxles.NONE:
        # Every road of a campaign has height (amplitude_m > 0, random roads): a coasting
        # vehicle would fall behind the path the road is fed along (RideConfig refuses it).
        raise _err(
            src,
            "drive.driven_axles",
            "none",
            "'cg', 'front', 'rear' or 'both' (a campaign rides at constant speed: a coasting "
            "vehicle slows down and leaves the path its road is fed along; a coast-down on a "
            "flat road is scripts/ride.py --mode fiala --driven-axles none --amplitude 0)",
        )
    return models[0], models, DriveOptions(**kw)


def _parse_harmonic(src: str, t: dict) -> HarmonicSpec:
    _check_keys(src, "harmonic", t, _HARM)
    kw = {}
    if "amplitude_m" in t:
        kw["amplitude_m"] = _num(
            src, "harmonic.amplitude_m", t["amplitude_m"], lo=0.0, lo_open=True, allowed="> 0 m"
        )
    for key, unit in (("frequencies_hz", "Hz"), ("wavelengths_m", "m")):
        if key in t:
            kw[key] = _num_list(src, f"harmonic.{key}", t[key], allowed=f"> 0 {unit}")
    if ("frequencies_hz" in t) == ("wavelengths_m" in t):
        raise CampaignConfigError(
            f"{src}: [harmonic] needs exactly one of frequencies_hz and wavelengths_m"
        )
    if "settle_s" in t:
        kw["settle_s"] = _num(
            src, "harmonic.settle_s", t["settle_s"], lo=0.0, allowed=">= 0 s (0 = automatic)"
        )
    if "steady_s" in t:
        kw["steady_s"] = _num(
            src, "harmonic.steady_s", t["steady_s"], lo=0.0, lo_open=True, allowed="> 0 s"
        )
    if "sweep" in t:
        names = [e.value for e in Sweep]
        if t["sweep"] not in names:
            raise _err(src, "harmonic.sweep", t["sweep"], " or ".join(repr(n) for n in names))
        kw["sweep"] = Sweep(t["sweep"])
    if "start" in t:
        names = [e.value for e in Start]
        given = t["start"] if isinstance(t["start"], list) else [t["start"]]
        if not given or not all(x in names for x in given) or len(set(given)) != len(given):
            raise _err(
                src,
                "harmonic.start",
                t["start"],
                f"one of {names} or a list of distinct ones",
            )
        kw["starts"] = tuple(Start(x) for x in given)
    if "ramp_s" in t:
        if Start.RAMP not in kw.get("starts", ()):
            raise CampaignConfigError(
                f"{src}: harmonic.ramp_s = {t['ramp_s']!r} is given but start is not 'ramp'; "
                "allowed: ramp_s only with start = 'ramp'"
            )
        kw["ramp_s"] = _num(
            src, "harmonic.ramp_s", t["ramp_s"], lo=0.0, lo_open=True, allowed="> 0 s"
        )
    if "singles" in t:
        kw["singles"] = _parse_singles(src, t["singles"], kw)
    if "stop" in t:
        if t["stop"] not in ("steady", "duration"):
            raise _err(src, "harmonic.stop", t["stop"], "'steady' or 'duration'")
        kw["stop"] = t["stop"]
    if "stop_rtol" in t:
        kw["stop_rtol"] = _num(
            src, "harmonic.stop_rtol", t["stop_rtol"], lo=0.0, lo_open=True, allowed="> 0"
        )
    spec = HarmonicSpec(**kw)
    if spec.sweep is Sweep.NONE and not spec.single_inputs(
        spec.wavelengths_m or spec.frequencies_hz
    ):
        raise CampaignConfigError(
            f"{src}: harmonic.singles = {t.get('singles')!r} with sweep = 'none' runs nothing; "
            "allowed: singles = true, a list of the frequencies, or a sweep"
        )
    return spec


def _parse_singles(src: str, value, kw: dict) -> tuple[float, ...]:
    """``singles = true | false | [Hz, ...]`` as the frequencies or wavelengths to run."""
    inputs = kw.get("wavelengths_m") or kw.get("frequencies_hz") or ()
    if isinstance(value, bool):
        return inputs if value else ()
    listed = kw.get("frequencies_hz", ())
    if (
        not listed
        or not isinstance(value, list)
        or not all(isinstance(x, int | float) and not isinstance(x, bool) for x in value)
        or not set(value) <= set(listed)
    ):
        raise _err(
            src,
            "harmonic.singles",
            value,
            "true, false, or a list of values of harmonic.frequencies_hz",
        )
    return tuple(float(x) for x in value)


def _parse_random(src: str, t: dict) -> RandomSpec:
    _check_keys(src, "random", t, _RAND)
    if "profile" in t:
        return _parse_profile(src, t)
    given = [k for k in ("gd_omega0_m3", "gd_n0_m3", "iso_class") if k in t]
    if len(given) > 1:
        raise CampaignConfigError(
            f"{src}: [random] gives {', '.join(given)}; allowed: at most one of "
            "gd_omega0_m3, gd_n0_m3, iso_class"
        )
    waviness = _num(
        src, "random.waviness", t.get("waviness", 2.0), lo=0.0, lo_open=True, allowed="> 0"
    )
    if "iso_class" in t:
        given = t["iso_class"]  # either case, as RandomRoad.from_iso takes it
        if not isinstance(given, str) or given.upper() not in [c.name for c in IsoClass]:
            raise _err(src, "random.iso_class", given, "one of A, B, C, D, E, F, G, H")
        spectrum = RoadSpectrum(IsoClass[given.upper()].gd_n0_m3, waviness)
    elif "gd_n0_m3" in t:
        spectrum = RoadSpectrum(
            _num(src, "random.gd_n0_m3", t["gd_n0_m3"], lo=0.0, lo_open=True, allowed="> 0 m^3"),
            waviness,
        )
    else:
        gd = _num(
            src,
            "random.gd_omega0_m3",
            t.get("gd_omega0_m3", 1.55e-4),
            lo=0.0,
            lo_open=True,
            allowed="> 0 m^3",
        )
        spectrum = RoadSpectrum.from_omega_form(gd, waviness)
    kw = {"spectrum": spectrum}
    if "duration_s" in t:
        kw["duration_s"] = _num(
            src, "random.duration_s", t["duration_s"], lo=0.0, lo_open=True, allowed="> 0 s"
        )
    if "seeds" in t:
        seeds = t["seeds"]
        if (
            not isinstance(seeds, list)
            or not seeds
            or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)
            or len(set(seeds)) != len(seeds)
        ):
            raise _err(src, "random.seeds", seeds, "a non-empty list of distinct integers >= 0")
        kw["seeds"] = tuple(seeds)
    for key in ("min_wavelength_m", "max_wavelength_m"):
        if key in t:
            kw[key] = _num(
                src,
                f"random.{key}",
                t[key],
                lo=0.0,
                allowed=">= 0 m (0 = the road model's default)",
            )
    if "amplitudes" in t:
        if t["amplitudes"] not in ("gaussian", "random_phase"):
            raise _err(src, "random.amplitudes", t["amplitudes"], "'gaussian' or 'random_phase'")
        kw["amplitudes"] = t["amplitudes"]
    if "same_profile" in t:
        if not isinstance(t["same_profile"], bool):
            raise _err(src, "random.same_profile", t["same_profile"], "true or false")
        kw["same_profile"] = t["same_profile"]
    if 0.0 < kw.get("max_wavelength_m", 0.0) <= kw.get("min_wavelength_m", 0.0):
        raise CampaignConfigError(
            f"{src}: random.max_wavelength_m = {kw['max_wavelength_m']!r} must exceed "
            f"random.min_wavelength_m = {kw['min_wavelength_m']!r}"
        )
    return RandomSpec(**kw)


def _parse_profile(src: str, t: dict) -> RandomSpec:
    """``[random] profile = "road.csv"``: a measured road, resolved relative to the file."""
    from porpoise.roads import RoadFileError

    value = t["profile"]
    allowed = "a path (relative to the campaign file) to a CSV of distance [m], height [m]"
    if not isinstance(value, str) or not value:
        raise _err(src, "random.profile", value, allowed)
    for key in _GENERATED:
        if key in t:
            raise CampaignConfigError(
                f"{src}: random.{key} = {t[key]!r} is given with random.profile = {value!r}; "
                f"allowed: {key} only for generated roads (a measured profile has no seed, "
                "band or amplitude law, and is the same at every speed)"
            )
    base = Path(src).parent if src != "<in memory>" else Path.cwd()
    path = Path(value) if Path(value).is_absolute() else base / value
    try:
        _measured_road(str(path.resolve()))
    except (OSError, RoadFileError, ValueError) as exc:
        raise CampaignConfigError(
            f"{src}: random.profile = {value!r} is not allowed ({exc}); allowed: {allowed}"
        ) from None
    spec = _parse_random(src, {k: v for k, v in t.items() if k != "profile"})
    return RandomSpec(
        spectrum=spec.spectrum, duration_s=spec.duration_s, seeds=(0,), profile=str(path.resolve())
    )


def _check_profile_length(src: str, spec: RandomSpec, vehicles, speeds) -> None:
    """A measured road must hold the fastest ride of every vehicle."""
    if not spec.profile:
        return
    length = _measured_road(spec.profile).length_m
    need = max(v.wheelbase_m for v in vehicles) + max(speeds) * spec.duration_s
    if length < need:
        raise CampaignConfigError(
            f"{src}: random.profile = {spec.profile!r} is {length:.6g} m long; allowed: a road "
            f"of >= {need:.6g} m (a + b + {max(speeds):g} m/s x random.duration_s = "
            f"{spec.duration_s:g} s), or a shorter duration_s"
        )


def _parse_postproc(src: str, t: dict) -> PostprocSpec:
    _check_keys(src, "postproc", t, _POST)
    kw = {
        k: _num(src, f"postproc.{k}", t[k], lo=0.0, lo_open=True, allowed="> 0")
        for k in _POST - {"bundled"}
        if k in t
    }
    if "bundled" in t:
        if not isinstance(t["bundled"], bool):
            raise _err(src, "postproc.bundled", t["bundled"], "true or false")
        kw["bundled"] = t["bundled"]
    try:
        return PostprocSpec(**kw)
    except CampaignConfigError as exc:
        raise CampaignConfigError(f"{src}: {exc}") from None


def parse_campaign(data: dict, src: str = "<in memory>") -> CampaignConfig:
    """Validate a campaign given as the dict of its TOML file."""
    _check_keys(src, "", data, _TOP)
    for key in ("vehicles", "speeds_m_s"):
        if key not in data:
            raise CampaignConfigError(f"{src}: missing key {key} (required)")
    vehicles = data["vehicles"]
    if (
        not isinstance(vehicles, list)
        or not vehicles
        or not all(isinstance(v, str) for v in vehicles)
    ):
        raise _err(src, "vehicles", vehicles, "a non-empty list of vehicle names or paths")
    loaded = []
    base_dir = Path(src).parent if src != "<in memory>" else Path.cwd()
    for name in vehicles:
        ref = name
        if name.endswith(".toml") and not Path(name).is_absolute():
            # Relative to the campaign file's folder only (it fell back to the working
            # directory without a word: the same file gave other vehicles from elsewhere).
            candidate = base_dir / name
            if not candidate.exists():
                raise CampaignConfigError(
                    f"{src}: vehicles: {name!r} is not a file at {candidate}; allowed: a path "
                    f"relative to the campaign file's folder ({base_dir}), an absolute path, "
                    f"or a bundled vehicle name ({', '.join(bundled_vehicle_names())})"
                )
            ref = str(candidate)
        try:
            loaded.append(load_vehicle(ref))
        except VehicleFileError as exc:
            raise CampaignConfigError(f"{src}: vehicles: {exc}") from None
    speeds = _num_list(src, "speeds_m_s", data["speeds_m_s"], allowed="> 0 m/s")
    out_rate = _num(
        src,
        "output_rate_hz",
        data.get("output_rate_hz", 100.0),
        lo=0.0,
        lo_open=True,
        allowed="> 0 Hz",
    )
    dt = _num(
        src, "timestep_s", data.get("timestep_s", 0.001), lo=0.0, lo_open=True, allowed="> 0 s"
    )
    integrator = data.get("integrator", "RK4")
    allowed_integrators = [i.name for i in Integrator]
    if not isinstance(integrator, str) or integrator.upper() not in allowed_integrators:
        raise _err(src, "integrator", integrator, ", ".join(allowed_integrators))
    integrator = Integrator[integrator.upper()]
    steps_per_sample = 1.0 / (out_rate * dt)
    if (
        abs(steps_per_sample - round(steps_per_sample)) > 1e-9 * steps_per_sample
        or round(steps_per_sample) < 1
    ):
        raise CampaignConfigError(
            f"{src}: output_rate_hz = {out_rate!r} with timestep_s = {dt!r}; allowed: "
            "1/(output_rate_hz * timestep_s) a whole number >= 1"
        )
    for key in ("harmonic", "random", "postproc", "onset"):
        if key in data and not isinstance(data[key], dict):
            raise _err(src, key, data[key], "a table")
    if not {"harmonic", "random", "onset"} & set(data):
        raise CampaignConfigError(
            f"{src}: no [harmonic], [random] or [onset] table: nothing to run"
        )
    for key in ("name", "description"):
        if key in data and not isinstance(data[key], str):
            raise _err(src, key, data[key], "a string")
    harmonic = _parse_harmonic(src, data["harmonic"]) if "harmonic" in data else None
    random = _parse_random(src, data["random"]) if "random" in data else None
    if random is not None:
        _check_profile_length(src, random, loaded, speeds)
    if harmonic is not None:
        # The steady-state fit needs at least 4 whole periods of the slowest input.
        f_min = (
            min(harmonic.frequencies_hz)
            if harmonic.frequencies_hz
            else min(speeds) / max(harmonic.wavelengths_m)
        )
        if harmonic.steady_s < 4.0 / f_min:
            raise CampaignConfigError(
                f"{src}: harmonic.steady_s = {harmonic.steady_s!r} holds fewer than 4 periods "
                f"of the lowest input frequency {f_min:.4g} Hz; allowed: >= {4.0 / f_min:.4g} s"
            )
    post = _parse_postproc(src, data.get("postproc", {}))
    mode, models, drive = _parse_drive(src, data)
    ablation, ablation_drive = _parse_ablation(src, data)
    onset = _parse_onset(src, data["onset"]) if "onset" in data else None
    if onset is not None and (len(models) > 1 or ablation):
        what = (
            f"models = {json.dumps([m.value for m in models])}" if len(models) > 1 else "[ablation]"
        )
        raise CampaignConfigError(
            f"{src}: [onset] with {what}: the onset searches ride one model (they would run on "
            f"the first only); allowed: [onset] with one mode (a campaign per model), or "
            f"{what} without [onset]"
        )
    # The third-octave bands are the random rides' analysis: a harmonic or onset campaign's
    # records need only resolve their inputs (check_campaign's Nyquist test).
    if random is not None and out_rate < 2.0 * post.band_hi_hz * 1.25:
        raise CampaignConfigError(
            f"{src}: output_rate_hz = {out_rate!r} cannot resolve the top third-octave band "
            f"(postproc.band_hi_hz = {post.band_hi_hz!r}); allowed: output_rate_hz >= "
            f"{2.5 * post.band_hi_hz:g}"
        )
    return CampaignConfig(
        # A file's campaign is named after the file; one given in memory, "campaign".
        name=data.get("name", Path(src).stem if src != "<in memory>" else "campaign"),
        description=data.get("description", ""),
        vehicles=tuple(loaded),
        speeds_m_s=speeds,
        output_rate_hz=out_rate,
        timestep_s=dt,
        integrator=integrator,
        mode=mode,
        drive=drive,
        harmonic=harmonic,
        random=random,
        postproc=post,
        ablation=ablation,
        ablation_drive=ablation_drive,
        models=models if len(models) > 1 else (),
        onset=onset,
        source=src,
    )


_ONSET = {
    "frequencies_hz",
    "starts",
    "ramp_s",
    "amplitude_min_m",
    "amplitude_max_m",
    "steps",
    "steady_s",
    "settle_s",
}


def _parse_onset(src: str, t: dict) -> OnsetSpec:
    _check_keys(src, "onset", t, _ONSET)
    if "frequencies_hz" not in t:
        raise CampaignConfigError(f"{src}: missing key onset.frequencies_hz (required)")
    kw = {
        "frequencies_hz": _num_list(
            src, "onset.frequencies_hz", t["frequencies_hz"], allowed="> 0 Hz"
        )
    }
    starts = t.get("starts", [s.value for s in Start])
    names = [s.value for s in Start]
    if (
        not isinstance(starts, list)
        or not starts
        or not all(x in names for x in starts)
        or len(set(starts)) != len(starts)
    ):
        raise _err(src, "onset.starts", starts, f"a non-empty list of distinct values of {names}")
    kw["starts"] = tuple(Start(x) for x in starts)
    for key, lo_open, allowed in (
        ("ramp_s", True, "> 0 s"),
        ("amplitude_min_m", True, "> 0 m"),
        ("amplitude_max_m", True, "> 0 m"),
        ("steady_s", True, "> 0 s"),
        ("settle_s", False, ">= 0 s (0 = automatic)"),
    ):
        if key in t:
            kw[key] = _num(src, f"onset.{key}", t[key], lo=0.0, lo_open=lo_open, allowed=allowed)
    if "steps" in t:
        steps = t["steps"]
        if isinstance(steps, bool) or not isinstance(steps, int) or not 1 <= steps <= 20:
            raise _err(src, "onset.steps", steps, "a whole number from 1 to 20")
        kw["steps"] = steps
    spec = OnsetSpec(**kw)
    if not spec.amplitude_min_m < spec.amplitude_max_m:
        raise CampaignConfigError(
            f"{src}: onset.amplitude_min_m = {spec.amplitude_min_m!r} and amplitude_max_m = "
            f"{spec.amplitude_max_m!r}; allowed: amplitude_min_m < amplitude_max_m"
        )
    if spec.steady_s < 4.0 / min(spec.frequencies_hz):
        raise CampaignConfigError(
            f"{src}: onset.steady_s = {spec.steady_s!r} holds fewer than 4 periods of the lowest "
            f"frequency; allowed: >= {4.0 / min(spec.frequencies_hz):.4g} s"
        )
    return spec


_ABLATION_DRIVE = {"driven_axles", "drawbar_pull_n", "drawbar_height_m"}


def _parse_ablation(src: str, data: dict) -> tuple[tuple[str, ...], DriveOptions]:
    """The [ablation] ladder's steps, and the drive of its torque steps."""
    if "ablation" not in data:
        return (), DriveOptions()
    t = data["ablation"]
    if not isinstance(t, dict):
        raise _err(src, "ablation", t, "a table with steps = [...]")
    _check_keys(src, "ablation", t, {"steps"} | _ABLATION_DRIVE)
    steps = t.get("steps")
    order = list(ABLATION_STEPS)
    if (
        not isinstance(steps, list)
        or not steps
        or not all(s in order for s in steps)
        or [order.index(s) for s in steps] != sorted({order.index(s) for s in steps})
    ):
        raise _err(
            src,
            "ablation.steps",
            steps,
            f"a non-empty list of distinct steps in ladder order, from {order}",
        )
    for key in ("mode", "models", "drive"):
        if key in data:
            raise CampaignConfigError(
                f"{src}: {key} and [ablation] both given; allowed: one of them "
                "(each ablation step sets its own mode and switches)"
            )
    table = {k: v for k, v in t.items() if k != "steps"}
    kw = _parse_drive_table(src, table, "ablation", _ABLATION_DRIVE)
    kw.setdefault("driven_axles", DrivenAxles.BOTH)
    if kw["driven_axles"] in (DrivenAxles.CG, DrivenAxles.NONE):
        raise _err(
            src,
            "ablation.driven_axles",
            kw["driven_axles"].value,
            "'front', 'rear' or 'both' (the torque steps drive the wheels)",
        )
    if "drawbar_pull" in steps and not kw.get("drawbar_pull_n", 0.0) > 0.0:
        raise CampaignConfigError(
            f"{src}: ablation.steps has 'drawbar_pull' but ablation.drawbar_pull_n = "
            f"{kw.get('drawbar_pull_n', 0.0)!r}; allowed: drawbar_pull_n > 0 N with that step"
        )
    return tuple(steps), DriveOptions(**kw)


def load_campaign(path: str | Path | None = None) -> CampaignConfig:
    """Load and validate a campaign file or bundled campaign (:func:`campaign_path`; default
    the bundled ``campaigns/paper.toml``)."""
    p = campaign_path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CampaignConfigError(f"{p}: cannot read campaign file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise CampaignConfigError(f"{p}: not UTF-8 text (byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise CampaignConfigError(f"{p}: not valid TOML: {exc}") from exc
    return parse_campaign(data, str(p))
