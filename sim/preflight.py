"""What a campaign must satisfy before its first ride, beyond each key's own range.

:func:`check_campaign` (run by :class:`~porpoise.sim.CampaignConfig` as it is built) refuses,
with the file, the key, the value and what is allowed:

- a campaign name or a vehicle name that is not a safe file name (the name becomes
  ``out/<name>`` and figure files ``fig6_amplitude_<vehicle>.png``: ``../../x`` or ``a/b``
  would write outside them);
- two vehicles of one name (tables, figures and the sensitivity section are per name: they
  would be merged silently);
- with ``postproc.bundled`` (the report adds the bundled vehicles by name), a campaign
  vehicle named like a bundled one that is not that vehicle (Figs. 4-5 would draw it as the
  bundled version, the sensitivity table hold two columns of one name); a vehicle without
  any tyre damping (no steady state, no end to the transient) or with a = 0 or b = 0 (the
  report's sensitivity moves the CG between the axles): :func:`vehicle_set_problem`, which
  the linear and sensitivity studies' scripts run too;
- a time step at which the integrator is unstable for a vehicle on its tyres
  (:func:`porpoise.sim.step_check`: every ride would diverge);
- a Fiala step's drawbar pull beyond what its driven tyres deliver (the vehicle would slow
  down and leave the constant-speed path its road is fed along);
- a harmonic input at or above the Nyquist frequency of the output rate (the stored series
  alias it and the sine fit cannot see it; the output rate is at most the step rate, so the
  step's Nyquist frequency is then respected too).

:func:`campaign_warnings` lists settings that run but whose results are questionable (a
step coarse against the fastest mode or an input frequency, :func:`setting_warnings`).
What the post-processing needs of the records (the record length of a random ride for its
lowest third-octave band) is checked by :mod:`porpoise.postproc` before the first ride.
"""

from __future__ import annotations

import math
import re

from .stepping import setting_warnings, step_check

__all__ = ["SAFE_NAME", "campaign_warnings", "check_campaign", "vehicle_set_problem"]

#: A name that is one path component on every platform: a letter, digit or underscore, then
#: letters, digits, "_", "-", "." and spaces, at most 100 in all, not ending in "." or space.
SAFE_NAME = re.compile(r"[A-Za-z0-9_](?:[A-Za-z0-9_. -]{0,98}[A-Za-z0-9_-])?")
_SAFE_ALLOWED = (
    "a file name: letters, digits, '_', '-', '.' and spaces, starting with a letter, digit "
    "or '_', ending with a letter, digit, '_' or '-', at most 100 characters"
)


def _error(config, text: str):
    from .campaign import CampaignConfigError

    return CampaignConfigError(f"{config.source}: {text}")


def vehicle_set_problem(
    vehicles, *, bundled: bool, sensitivity: bool = True, bundled_hint: str = ""
) -> str | None:
    """Why a set of vehicles cannot be studied together (one line: the vehicle, the value,
    what is allowed), or None. What a campaign and the linear and sensitivity studies share:

    - a name that is not a safe file name (figure files are named after it: ``a/b`` would
      write outside the output folder);
    - two vehicles of one name (tables, figures and the sensitivity section are per name);
    - with ``bundled`` (the bundled vehicles are added by name: Figs. 4-5, the sensitivity
      table), a vehicle named like a bundled one that is not that vehicle;
    - no tyre damping at all (c1 = c2 = 0): the free vibration never decays, so no ride has
      a steady state and no transient ends (the automatic settle time is infinite), and the
      linear gain is infinite at the resonances;
    - with ``sensitivity`` (the CG moved along the wheelbase), a = 0 or b = 0.

    ``bundled_hint`` ends the bundled-name message (the campaign's other way out).
    """
    from porpoise.models import bundled_vehicle_names, load_vehicle

    seen: dict = {}
    names = set(bundled_vehicle_names()) if bundled else set()
    for v in vehicles:
        if not SAFE_NAME.fullmatch(v.name):
            return f"vehicle name = {v.name!r} is not allowed; allowed: {_SAFE_ALLOWED}"
        if v.name in seen:
            same = "the same vehicle listed twice" if seen[v.name] == v else "two vehicles"
            return (
                f"{same} named {v.name!r}; allowed: vehicles with distinct names (tables and "
                "figures are per name)"
            )
        seen[v.name] = v
        if v.name in names and v != load_vehicle(v.name):
            return (
                f"{v.source} is named {v.name!r} like the bundled vehicle {v.name} but differs "
                f"from it; allowed: another name in that file{bundled_hint}"
            )
        if v.c1 == 0.0 and v.c2 == 0.0:
            return (
                f"vehicle {v.name}: front and rear tyre_damping_n_s_m = 0: its free vibration "
                "never decays, so no ride reaches a steady state and the linear gain is "
                "infinite at resonance; allowed: damping > 0 on at least one axle"
            )
        if sensitivity and not (v.a > 0.0 and v.b > 0.0):
            return (
                f"vehicle {v.name}: front.distance_m = {v.a!r}, rear.distance_m = {v.b!r}: "
                "the sensitivity study moves the CG along the wheelbase and needs it between "
                "the axles; allowed: both > 0"
            )
    return None


def _modes(config):
    """Every mode the campaign rides: its ablation steps', its ``models`` or its ``mode``
    (the step check looked at the first model only: a Fiala second model went unchecked)."""
    return {step.mode for step in config.steps()}


def _check_traction(config) -> None:
    """A Fiala step's drawbar pull must leave the vehicle its speed (RideConfig refuses the
    ride; here before the first): a campaign's roads all have height."""
    from porpoise.models import Mode, max_drawbar_pull_n

    for step in config.steps():
        pull = step.drive.drawbar_pull_n
        if step.mode is not Mode.FIALA or pull <= 0.0:
            continue
        for vehicle in config.vehicles:
            v = step.vehicle(vehicle)
            limit = max_drawbar_pull_n(v, step.drive.driven_axles, step.drive.drawbar_height_m)
            if pull >= limit:
                where = "ablation" if config.ablation else "drive"
                raise _error(
                    config,
                    f"{where}.drawbar_pull_n = {pull!r} is out of range for vehicle "
                    f"{vehicle.name}: its {step.drive.driven_axles.value} axle(s) hold at most "
                    f"{limit:.6g} N at constant speed (each driven tyre's peak force at its "
                    "load under the pull, within the drivetrain's torque limit, less the rolling "
                    "resistance), so it would slow down and leave the constant-speed path its "
                    f"road is fed along; allowed: < {limit:.6g} N (within about 8 % of it the "
                    "start transient can still stall it)",
                )


def _harmonic_inputs_hz(config) -> list[tuple[str, float]]:
    """(key, input frequency [Hz]) of every harmonic input of the campaign."""
    out = []
    h = config.harmonic
    if h is not None:
        if h.frequencies_hz:
            out += [("harmonic.frequencies_hz", f) for f in h.frequencies_hz]
        else:
            out += [
                ("harmonic.wavelengths_m", v / lam)
                for lam in h.wavelengths_m
                for v in config.speeds_m_s
            ]
    if config.onset is not None:
        out += [("onset.frequencies_hz", f) for f in config.onset.frequencies_hz]
    return out


def check_campaign(config) -> None:
    """Raise ``CampaignConfigError`` for what would fail after the first ride (module
    docstring)."""
    if not isinstance(config.name, str) or not SAFE_NAME.fullmatch(config.name):
        raise _error(config, f"name = {config.name!r} is not allowed; allowed: {_SAFE_ALLOWED}")
    problem = vehicle_set_problem(
        config.vehicles,
        bundled=config.postproc.bundled,
        bundled_hint=", or postproc.bundled = false (no bundled vehicles in the report)",
    )
    if problem is not None:
        raise _error(config, f"vehicles: {problem}")
    for v in config.vehicles:
        for mode in _modes(config):
            check = step_check(v, config.timestep_s, config.integrator, mode)
            if not check.stable:
                raise _error(
                    config,
                    f"timestep_s = {config.timestep_s!r} is unstable for vehicle {v.name}: "
                    f"{check.describe()}; allowed: timestep_s <= {check.stable_below_s:.3g}",
                )
    _check_traction(config)
    nyquist = 0.5 * config.output_rate_hz
    for key, f in _harmonic_inputs_hz(config):
        if f >= nyquist:
            what = f"an input of {f:.6g} Hz" + (
                "" if key.endswith("_hz") else " (a wavelength at a speed)"
            )
            raise _error(
                config,
                f"{key} gives {what}, at or above the Nyquist frequency {nyquist:g} Hz of "
                f"output_rate_hz = {config.output_rate_hz!r}; allowed: input frequencies below "
                f"{nyquist:g} Hz (or a higher output_rate_hz)",
            )


def campaign_warnings(config) -> list[str]:
    """Why the campaign's settings are questionable (:func:`setting_warnings` per vehicle
    and mode over its harmonic inputs); empty if nothing is."""
    freqs = [f for _, f in _harmonic_inputs_hz(config)]
    out: list[str] = []
    for v in config.vehicles:
        for mode in sorted(_modes(config), key=lambda m: m.value):
            for text in setting_warnings(v, config.timestep_s, config.integrator, mode, freqs):
                if text not in out:
                    out.append(text)
    out += _short_settle_warnings(config)
    out += _coarse_output_warnings(config)
    return [f"{config.source}: {w}" for w in out]


#: Output samples per input period below which a ride's periodicity is not judged reliably:
#: the once-per-period samples come from a cubic spline through the record, whose error on a
#: sine is (5/384) (2 pi f / rate)^4 of its amplitude, 0.4 % at 8 samples per period
#: (postproc.analysis.PERIODIC_SPREAD: 1 %), 6 % at 4.
SAMPLES_PER_PERIOD_MIN = 8


def _coarse_output_warnings(config) -> list[str]:
    """An input frequency with fewer than :data:`SAMPLES_PER_PERIOD_MIN` output samples per
    period (the highest one, per key)."""
    rate = config.output_rate_hz
    top: dict[str, float] = {}
    for key, f in _harmonic_inputs_hz(config):
        top[key] = max(top.get(key, 0.0), f)
    out = []
    for key, f in top.items():
        if f * SAMPLES_PER_PERIOD_MIN > rate:
            out.append(
                f"{key} gives an input of {f:.4g} Hz, {rate / f:.3g} output samples per "
                f"period (output_rate_hz = {rate:g}): the test of periodicity errs by up to "
                f"{100 * 5 / 384 * (2 * math.pi * f / rate) ** 4:.2g} % of the amplitude "
                f"there and cannot tell a periodic ride from a modulated one; allowed "
                f"without this warning: output_rate_hz >= {SAMPLES_PER_PERIOD_MIN * f:.4g}"
            )
    return out


def _short_settle_warnings(config) -> list[str]:
    """A settle time set shorter than a ride's own transient (what ``settle_s = 0`` gives:
    the rear input's delay (a + b)/V and 7 slowest time constants): the steady window then
    holds part of the transient, and its fit is off by what is left of it."""
    from .campaign import _settle_s

    out = []
    for table, spec in (("harmonic", config.harmonic), ("onset", config.onset)):
        if spec is None or spec.settle_s <= 0.0:
            continue
        need, v, speed = max(
            (_settle_s(v, speed), v.name, speed)
            for v in config.vehicles
            for speed in config.speeds_m_s
        )
        if spec.settle_s < need:
            out.append(
                f"{table}.settle_s = {spec.settle_s:g} s is shorter than the transient of "
                f"vehicle {v} at {speed:g} m/s ({need:g} s: the rear input's delay and 7 "
                f"slowest time constants, what settle_s = 0 gives); its steady fit holds what "
                "is left of the transient"
            )
    return out
