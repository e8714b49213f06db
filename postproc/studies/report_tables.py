"""The report's tables of a campaign analysis, as data (:class:`.report_content.TableBlock`).

Vehicles, campaign settings, overall metrics, peak frequency per speed, the random road's
band tables and the per-case metrics: each function turns analysis objects into typed rows
with readable headings; :mod:`.html_report` renders them.
"""

from __future__ import annotations

import math
from dataclasses import fields
from pathlib import Path

import numpy as np

from porpoise.models import DriveOptions, Mode, coupling_coefficient, modes
from porpoise.sim import ONSET_BRACKET, CampaignConfig

from ..analysis import AMPLITUDE_RTOL, CampaignAnalysis, OverallMetrics, case_metrics
from .report_content import Cell, Column, Paragraph, TableBlock, format_number

__all__ = [
    "campaign_table",
    "case_table",
    "overall_table",
    "peak_shift_table",
    "random_blocks",
    "run_table",
    "vehicle_table",
]

C = Column


def vehicle_table(an: CampaignAnalysis) -> TableBlock:
    """One row per vehicle: the parameters of Tab. 1-3, s of eq. (7), natural frequencies."""
    rows = []
    for v in an.vehicles.values():
        md = modes(v)
        rows.append(
            (
                v.name,
                v.description,
                v.m,
                v.J,
                v.a,
                v.b,
                v.k1,
                v.k2,
                v.c1,
                v.c2,
                coupling_coefficient(v),
                md.frequency_of("bounce"),
                md.frequency_of("pitch"),
            )
        )
    cols = (
        C("name", "text"),
        C("description", "text"),
        C("m [kg]"),
        C("J [kg m²]"),
        C("a [m]"),
        C("b [m]"),
        C("k1 [N/m]"),
        C("k2 [N/m]"),
        C("c1 [N s/m]"),
        C("c2 [N s/m]"),
        C("s [1/(m s²)]", ".2f"),
        C("f bounce [Hz]", ".3f"),
        C("f pitch [Hz]", ".3f"),
    )
    return TableBlock(cols, tuple(rows))


def _values(xs, unit: str = "", fmt: str = "g") -> str:
    """'1-12 m/s in steps of 1' for an even grid of more than three values, else a list."""
    xs = [float(x) for x in xs]
    u = f" {unit}" if unit else ""
    if len(xs) > 3:
        steps = np.diff(xs)
        if np.allclose(steps, steps[0], rtol=1e-6, atol=1e-9):
            return (
                f"{format(xs[0], fmt)}-{format(xs[-1], fmt)}{u} in steps of "
                f"{format(float(steps[0]), 'g')} ({len(xs)} values)"
            )
    return ", ".join(format(x, fmt) for x in xs) + u


def _source(source: str) -> str:
    """The campaign file as a reader finds it: its folder and name, never a full path."""
    p = Path(source)
    return source if not p.is_absolute() else "/".join(p.parts[-2:])


_MODE_WORDS = {
    Mode.RIG: "each tyre driven from below by its road input",
    Mode.DRIVE: "the vehicle travels over the road",
    Mode.FIALA: "the full multibody model, Fiala tyres",
}


def model_text(mode: Mode, drive: DriveOptions, explain: bool = False) -> str:
    """A model as the report names it: its mode and the switches that act in it
    (:class:`~porpoise.models.DriveOptions`: the drive mode's geometry switches, the Fiala
    mode's driven axles, contact law and drawbar pull); ``explain`` adds what the mode is."""
    if mode is Mode.DRIVE:
        keys = ("wheel_radius", "horizontal_forces", "drive_at_ground")
        parts = [k.replace("_", " ") for k in keys if getattr(drive, k)]
    elif mode is Mode.FIALA:
        parts = [
            f"driven axles {drive.driven_axles.value}",
            "Fiala normal force" if drive.touch_only else "the rig's tyre law",
        ]
        if drive.drawbar_pull_n > 0.0:
            parts.append(
                f"drawbar pull {drive.drawbar_pull_n / 1e3:g} kN at {drive.drawbar_height_m:g} m"
            )
    else:
        parts = []
    name = f"{mode.value} ({_MODE_WORDS[mode]})" if explain else mode.value
    return f"{name}: {', '.join(parts)}" if parts else name


def campaign_table(config: CampaignConfig) -> TableBlock:
    """The campaign's settings, one readable row each (no dicts, no absolute paths)."""
    rows: list[tuple[str, str]] = [
        ("campaign file", _source(config.source)),
        ("vehicles", ", ".join(v.name for v in config.vehicles)),
        ("speeds", _values(config.speeds_m_s, "m/s")),
        (
            "integration",
            f"{config.integrator.name} at {1e3 * config.timestep_s:g} ms, output at "
            f"{config.output_rate_hz:g} Hz",
        ),
    ]
    steps = config.steps()
    if config.ablation:
        pass  # each step's model in the ablation row below
    elif len(steps) > 1:
        rows.append(("models", "; ".join(model_text(s.mode, s.drive, True) for s in steps)))
    else:
        rows.append(("mode", model_text(config.mode, config.drive, True)))
    h = config.harmonic
    if h is not None:
        inputs = (
            _values(h.frequencies_hz, "Hz")
            if h.frequencies_hz
            else _values(h.wavelengths_m, "m wavelength")
        )
        rows.append(
            (
                "harmonic roads",
                f"amplitude {1e3 * h.amplitude_m:g} mm; {inputs}; starts "
                f"{', '.join(s.value for s in h.starts)}; "
                + ("" if h.sweep.value == "none" else f"sweeps {h.sweep.value}; ")
                + f"steady "
                f"{h.steady_s:g} s after "
                + ("the vehicle's own settle time" if h.settle_s == 0 else f"{h.settle_s:g} s"),
            )
        )
    r = config.random
    if r is not None:
        sp = r.spectrum
        psd = (
            f"G_d(Ω0) = {_sci(sp.gd_omega0_m3)} m³ at 1 rad/m (G_d(n0) = "
            f"{_sci(sp.gd_n0_m3)} m³ at 0.1 cycles/m, ISO 8608 class "
            f"{sp.iso_class().name}), w = {sp.waviness:g}"
        )
        if r.profile:  # a measured road: the spectrum is only the ensemble value's reference
            road = (
                f"the measured profile {Path(r.profile).name}, the same at every speed "
                f"(linear ensemble value from {psd})"
            )
        else:
            road = f"{psd}; seeds {', '.join(str(s) for s in r.seeds)}" + (
                "; one profile per seed at every speed" if r.same_profile else ""
            )
        rows.append(("random road", f"{road}; {r.duration_s:g} s per ride"))
    if config.ablation:
        rows.append(
            (
                "ablation steps",
                " → ".join(
                    f"{s.name} ({model_text(s.mode, s.drive)}"
                    + (f"; {s.vehicle_note})" if s.vehicle_note else ")")
                    for s in steps
                ),
            )
        )
    o = config.onset
    if o is not None:
        down, up = ONSET_BRACKET
        width = (down * up) ** (2.0**-o.steps) - 1.0  # the bracket's ratio, halved in ln
        rows.append(
            (
                "lift-off onset searches",
                f"{_values(o.frequencies_hz, 'Hz')}; starts "
                f"{', '.join(s.value for s in o.starts)}; the bracket [A_crit / {down:g}, "
                f"{up:g} A_crit] around the linear critical amplitude halved {o.steps} times "
                f"(a final interval {100 * width:.2g} % wide), within the amplitude limits "
                f"{1e3 * o.amplitude_min_m:g}-{1e3 * o.amplitude_max_m:g} mm",
            )
        )
    p = config.postproc
    rows.append(
        (
            "post-processing",
            f"third-octave bands {p.band_lo_hz:g}-{p.band_hi_hz:g} Hz, "
            f"{100 * p.confidence:g} % intervals, Welch segments of {p.welch_segment_s:g} s",
        )
    )
    return TableBlock((C("setting", "text"), C("value", "text")), tuple(rows))


def _sci(x: float) -> str:
    return format_number(x, "sci")


def run_table(timings: dict) -> TableBlock:
    """The run's figures (cases run and skipped, wall time, speed-up) as given."""
    return TableBlock(
        (C("run", "text"), C("value")),
        tuple((str(k), v) for k, v in timings.items()),
    )


#: Heading and format of each overall metric; a field not listed reads as its name.
_OVERALL = {
    "n_harmonic": ("harmonic rides", "int"),
    "n_harmonic_lifted": ("harmonic rides with a tyre off the road", "int"),
    "n_coexisting": ("harmonic rides on one of coexisting steady states", "int"),
    "n_not_periodic": ("harmonic rides not periodic at the input frequency", "int"),
    "max_abs_amplitude_error_unlifted": (
        "largest pitch amplitude error, both tyres on the road",
        "percent",
    ),
    "max_abs_phase_error_deg_unlifted": ("largest phase error, both tyres on the road [°]", "auto"),
    "n_unlifted_within_tol": (
        f"rides with both tyres on the road within {100 * AMPLITUDE_RTOL:g} %",
        "int",
    ),
    "lifted_ratio_min": ("simulated / linear amplitude with lift-off, lowest", ".3f"),
    "lifted_ratio_max": ("simulated / linear amplitude with lift-off, highest", ".3f"),
    "n_random": ("random-road rides", "int"),
    "bands_total": ("third-octave bands compared", "int"),
    "pitch_bands_within_ci": ("bands with the linear pitch RMS inside the interval", "int"),
    "acc_bands_within_ci": ("bands with the linear acceleration RMS inside the interval", "int"),
    "bands_long_enough": ("bands the record gives to ±10 % [Hz]", "text"),
    "bands_too_short": ("bands the record is too short for at one speed at least [Hz]", "text"),
    "bands_short_at_some_speeds": ("of those, long enough at other speeds [Hz]", "text"),
    "record_s": ("record after the transient [s]", ".1f"),
}


def overall_table(m: OverallMetrics, coexistence_searched: bool = True) -> TableBlock:
    """The campaign's aggregates with readable names, units and formats.

    ``coexistence_searched``: the harmonic rides rode an input more than one way (sweeps or
    several starts); else their count on coexisting states reads "not looked for", not 0."""
    rows = []
    for f in fields(m):
        label, fmt = _OVERALL.get(f.name, (f.name.replace("_", " "), "auto"))
        value = getattr(m, f.name)
        if f.name == "n_coexisting" and not coexistence_searched and m.n_harmonic:
            rows.append((label, "not looked for (one start, no sweeps)"))
            continue
        if isinstance(value, list | tuple):
            text = ", ".join(str(x) for x in value) or "none"
        elif isinstance(value, int | np.integer) and not isinstance(value, bool):
            text = format_number(float(value), "int")
        else:
            text = format_number(value, "auto" if fmt == "text" else fmt)
        rows.append((label, text))
    return TableBlock((C("metric", "text"), C("value", "text")), tuple(rows))


def peak_shift_table(an: CampaignAnalysis) -> TableBlock | None:
    """Frequency of the largest pitch amplitude per speed and branch, simulated and linear."""
    shifts = an.peak_shift()
    if not shifts:
        return None
    coarse = [s for s in shifts if not s.resolved]
    caption = (
        "Frequency of the largest pitch amplitude per speed (rows shaded: a tyre left the road "
        "at that speed)."
    )
    if coarse:
        steps = [s.grid_step_hz for s in coarse]
        # A speed of one frequency has no width within its grid: it tells nothing here.
        widths = [s.lin_bandwidth_hz for s in coarse if math.isfinite(s.grid_step_hz)] or [math.nan]
        caption += (
            " A MuJoCo peak marked 'grid' is the ridden frequency of the largest amplitude, "
            "not a peak: the frequency grid beside it ("
            + (
                "one frequency"
                if all(math.isinf(x) for x in steps)
                else f"steps up to {format_number(max(x for x in steps if math.isfinite(x)))} Hz"
            )
            + (
                ") is coarser than the linear peak's half-power width ("
                f"{format_number(min(widths))}-{format_number(max(widths))} Hz)"
                if math.isfinite(widths[0])
                else ")"
            )
            + ", so no frequency between the rides can be told; a finer grid there measures it."
        )

    def peak(s):
        return f"{s.sim_peak_hz:.3f}" + ("" if s.resolved else " (grid)")

    def shift(s):
        return f"{s.shift_hz:.3f}" + ("" if s.resolved else " (grid)")

    return TableBlock(
        (
            C("vehicle", "text"),
            C("speed [m/s]"),
            C("branch", "text"),
            C("MuJoCo peak [Hz]", "text"),
            C("linear peak [Hz]", ".3f"),
            C("shift [Hz]", "text"),
            C("lift-off", "text"),
        ),
        tuple(
            (
                s.vehicle,
                s.speed_m_s,
                s.branch,
                peak(s),
                s.lin_peak_hz,
                shift(s),
                "yes" if s.lifted else "no",
            )
            for s in shifts
        ),
        caption=caption,
        row_marks=tuple("lift" if s.lifted else "" for s in shifts),
    )


def _ratio(sim: np.ndarray, lin: np.ndarray) -> np.ndarray:
    """sim / lin, nan where the linear value is 0 (no road content in the band)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lin > 0.0, sim / lin, np.nan)


def random_blocks(an: CampaignAnalysis) -> list:
    """Per band and speed: simulated over same-road linear band RMS (the model error alone),
    sim/linear band RMS ratio (outside the interval shaded) and the record length needed for
    ±10 % at the campaign's confidence."""
    cases = sorted(an.random, key=lambda c: (c.vehicle, c.speed_m_s, c.seed))
    if not cases:
        return []
    labels = cases[0].bands.labels
    first = C("ride", "text")

    def label(c) -> str:
        off = f", {100 * float(np.max(c.share_off_ground)):.1f} % off the road" if c.lifted else ""
        return f"{c.vehicle} {c.speed_m_s:g} m/s, {c.road_label}{off}"

    def table(values_of, bad_of, caption: str, fmt: str = ".3g") -> TableBlock:
        rows = tuple(
            (
                label(c),
                *(
                    Cell(float(x), "out" if b else "")
                    for x, b in zip(values_of(c), bad_of(c), strict=True)
                ),
            )
            for c in cases
        )
        return TableBlock((first, *(C(f"{lab} Hz", fmt) for lab in labels)), rows, caption=caption)

    conf = f"{100 * an.confidence:g} %"
    estimator = cases[0].estimator
    return [
        Paragraph(
            "Model error alone: the linear model driven by the very road each ride saw (each "
            "axle's input through its own transfer function), over the same window and "
            f"through the same band estimator ({estimator}): the chance of the road and of "
            "the finite record is the same on both sides and cancels."
        ),
        table(
            lambda c: c.pitch_ratio_same_road,
            lambda c: np.abs(c.pitch_ratio_same_road - 1.0) > AMPLITUDE_RTOL,
            "Band RMS of pitch angle, MuJoCo / linear response to the same road. Shaded: off "
            f"by more than {100 * AMPLITUDE_RTOL:g} % (the harmonic roads' accuracy target); "
            "–: the road holds no content in the band at this speed.",
            fmt=".4f",
        ),
        table(
            lambda c: _ratio(c.sim_pitch_rms_rad, c.lin_pitch_rms_rad),
            lambda c: ~c.pitch_within_ci & c.has_road_content,
            f"Band RMS of pitch angle, MuJoCo / linear (ensemble). Shaded: the linear value "
            f"lies outside the simulated value's {conf} interval.",
        ),
        table(
            lambda c: _ratio(c.sim_acc_rms_rad_s2, c.lin_acc_rms_rad_s2),
            lambda c: ~c.acc_within_ci & c.has_road_content,
            "Band RMS of pitch acceleration, MuJoCo / linear (ensemble; shaded as above).",
        ),
        Paragraph(
            f"Is the record long enough? The record needed for a ±10 % band RMS at {conf} "
            "confidence, in seconds; shaded where it is longer than the record used "
            f"({cases[0].record_s:.0f} s after the transient). Degrees of freedom from the "
            f"linear PSD's shape in each band and the estimator's taper ({estimator}; "
            "docs/random_road_validation.md)."
        ),
        table(
            lambda c: c.required_record_s,
            lambda c: c.required_record_s > c.record_s,
            f"Record needed for ±10 % at {conf} confidence [s].",
            fmt="int",
        ),
    ]


def case_table(an: CampaignAnalysis) -> TableBlock:
    """Every case: simulated and linear pitch, their ratio, lift-off, steadiness."""
    rows = case_metrics(an)
    road = {c.key: c.road_label for c in an.random}
    return TableBlock(
        (
            C("kind", "text"),
            C("vehicle", "text"),
            C("speed [m/s]"),
            C("f [Hz]", ".2f"),
            C("start, branch / road", "text"),
            C("MuJoCo [mrad]", ".2f"),
            C("linear [mrad]", ".2f"),
            C("ratio", ".3f"),
            C("phase error [°]", ".3f"),
            C("bands in CI", "text"),
            C("off the road, front", "percent"),
            C("rear", "percent"),
            C("longest flight [s]", ".2f"),
            C("min force / static, front", ".2f"),
            C("rear", ".2f"),
            C("steady", "text"),
            C("periodic", "text"),
        ),
        tuple(
            (
                r.kind,
                r.vehicle,
                r.speed_m_s,
                r.freq_hz if r.kind == "harmonic" else None,
                f"{r.start}, {r.branch}" if r.kind == "harmonic" else road[r.key],
                1e3 * r.sim_value,
                1e3 * r.lin_value,
                r.ratio,
                r.phase_error_deg if r.kind == "harmonic" else None,
                r.bands_within_ci or "–",
                r.share_off_front,
                r.share_off_rear,
                r.longest_flight_s,
                r.min_force_ratio_front,
                r.min_force_ratio_rear,
                "yes" if r.steady else "no",
                ("yes" if r.periodic else "no") if r.kind == "harmonic" else "–",
            )
            for r in rows
        ),
        caption="Rows shaded: a tyre left the road, so the linear model is not valid there. "
        "Ratio: simulated over linear pitch amplitude (harmonic) or broadband 0.5-20 Hz pitch "
        "RMS (random). Steady: the sine fit converged; periodic: the response repeats with the "
        "input period (the verdict's count of rides that are not).",
        row_marks=tuple("lift" if r.lifted else "" for r in rows),
        collapsed=f"show all {len(rows)} cases",
    )
