"""Cross-validation metrics of a campaign and the verdict they support.

Per case: amplitude ratio sim/linear and phase error (harmonic), band RMS ratio and whether
the linear value lies in the simulated value's confidence interval (random), each with its
lift-off flag, since the linear model is not valid where a tyre leaves the road.
Overall: the same aggregated over the cases with and without lift-off, the peak frequency
shift per speed, and whether the record length suffices band by band.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from .cross_validation import AMPLITUDE_RTOL, CampaignAnalysis

__all__ = [
    "COVERAGE_SLACK",
    "CaseMetric",
    "Finding",
    "OverallMetrics",
    "case_metrics",
    "overall_metrics",
    "verdict",
    "verdict_findings",
]


@dataclass(frozen=True)
class CaseMetric:
    """One row of the metrics table (and of ``summary.csv``)."""

    key: str
    kind: str
    vehicle: str
    speed_m_s: float
    freq_hz: float  # input frequency (harmonic) or nan-free 0 (random)
    seed: int
    start: str  # harmonic: "abrupt" or "ramp" ("" for random)
    branch: str  # harmonic: "single", "up" or "down" ("" for random)
    sim_value: float  # pitch amplitude [rad] or broadband pitch RMS [rad]
    lin_value: float
    ratio: float  # sim / linear: amplitude or broadband RMS
    phase_error_deg: float  # harmonic only (0 for random)
    bands_within_ci: str  # random only: "k/n" pitch angle, "" for harmonic
    share_off_front: float
    share_off_rear: float
    longest_flight_s: float
    longest_flight_front_s: float
    longest_flight_rear_s: float
    min_force_ratio_front: float  # minimum tyre force / static load
    min_force_ratio_rear: float
    max_force_ratio_front: float  # maximum tyre force / static load (landing impact)
    max_force_ratio_rear: float
    half_peak_to_peak_rad: float  # harmonic: half the pitch range in the fit window
    peak_rad: float  # harmonic: largest |pitch| in the fit window
    bounce_amp_m: float  # harmonic: first-harmonic bounce amplitude
    lifted: bool
    steady: bool
    periodic: bool  # harmonic: the response repeats with the input period
    coexisting: bool  # harmonic: another start or sweep settled on another branch

    def as_row(self) -> dict:
        return dict(self.__dict__)

    @classmethod
    def columns(cls) -> list[str]:
        """The row's column names, in order (``summary.csv``'s header)."""
        return [f.name for f in fields(cls)]


def case_metrics(an: CampaignAnalysis) -> list[CaseMetric]:
    out: list[CaseMetric] = []
    h = an.harmonic
    if h is not None:
        ratio, phase, lifted = h.amplitude_ratio, h.phase_error_deg, h.lifted
        periodic, coexisting = h.periodic, h.coexisting
        for i in range(len(h)):
            out.append(
                CaseMetric(
                    key=h.key[i],
                    kind="harmonic",
                    vehicle=h.vehicle[i],
                    speed_m_s=float(h.speed_m_s[i]),
                    freq_hz=float(h.freq_hz[i]),
                    seed=0,
                    start=h.start[i],
                    branch=h.branch[i],
                    sim_value=float(h.sim_amplitude_rad[i]),
                    lin_value=float(h.lin_amplitude_rad[i]),
                    ratio=float(ratio[i]),
                    phase_error_deg=float(phase[i]),
                    bands_within_ci="",
                    share_off_front=float(h.share_off_ground[i, 0]),
                    share_off_rear=float(h.share_off_ground[i, 1]),
                    longest_flight_s=float(np.max(h.longest_flight_s[i])),
                    longest_flight_front_s=float(h.longest_flight_s[i, 0]),
                    longest_flight_rear_s=float(h.longest_flight_s[i, 1]),
                    min_force_ratio_front=float(h.min_force_ratio[i, 0]),
                    min_force_ratio_rear=float(h.min_force_ratio[i, 1]),
                    max_force_ratio_front=float(h.max_force_ratio[i, 0]),
                    max_force_ratio_rear=float(h.max_force_ratio[i, 1]),
                    half_peak_to_peak_rad=float(h.sim_half_range_rad[i]),
                    peak_rad=float(h.sim_peak_rad[i]),
                    bounce_amp_m=float(h.bounce_amplitude_m[i]),
                    lifted=bool(lifted[i]),
                    steady=bool(h.steady[i]),
                    periodic=bool(periodic[i]),
                    coexisting=bool(coexisting[i]),
                )
            )
    for c in an.random:
        sim = float(np.sqrt(np.sum(c.sim_pitch_rms_rad**2)))
        lin = float(np.sqrt(np.sum(c.lin_pitch_rms_rad**2)))
        out.append(
            CaseMetric(
                key=c.key,
                kind="random",
                vehicle=c.vehicle,
                speed_m_s=c.speed_m_s,
                freq_hz=0.0,
                seed=c.seed,
                start="",
                branch="",
                sim_value=sim,
                lin_value=lin,
                ratio=sim / lin,
                phase_error_deg=0.0,
                bands_within_ci=f"{int(np.sum(c.pitch_within_ci))}/{c.n_compared}",
                share_off_front=float(c.share_off_ground[0]),
                share_off_rear=float(c.share_off_ground[1]),
                longest_flight_s=float(np.max(c.longest_flight_s)),
                longest_flight_front_s=float(c.longest_flight_s[0]),
                longest_flight_rear_s=float(c.longest_flight_s[1]),
                min_force_ratio_front=float(c.min_force_ratio[0]),
                min_force_ratio_rear=float(c.min_force_ratio[1]),
                max_force_ratio_front=float(c.max_force_ratio[0]),
                max_force_ratio_rear=float(c.max_force_ratio[1]),
                half_peak_to_peak_rad=0.0,
                peak_rad=0.0,
                bounce_amp_m=0.0,
                lifted=c.lifted,
                steady=True,
                periodic=False,
                coexisting=False,
            )
        )
    return out


@dataclass(frozen=True)
class OverallMetrics:
    """Aggregates over the campaign.

    Attributes
    ----------
    n_harmonic, n_harmonic_lifted : int
    n_coexisting, n_not_periodic : int
        Harmonic cases on one of several coexisting branches; whose response does not
        repeat with the input period.
    max_abs_amplitude_error_unlifted : float
        max |sim/linear - 1| over harmonic cases without lift-off (nan if none).
    max_abs_phase_error_deg_unlifted : float
    n_unlifted_within_tol : int
        Harmonic cases without lift-off whose amplitude is within AMPLITUDE_RTOL.
    lifted_ratio_min, lifted_ratio_max : float
        Range of sim/linear amplitude over lifted harmonic cases (nan if none).
    n_random, bands_total, pitch_bands_within_ci, acc_bands_within_ci : int
    bands_long_enough : list of str
        Band labels for which the record gives a +-10 % RMS interval at every speed.
    bands_too_short : list of str
        The others: too short at one speed at least.
    bands_short_at_some_speeds : list of str
        Of those, the bands long enough at some speeds (the need varies with speed).
    record_s : float
        Random record length used (after the settle time) [s].
    """

    n_harmonic: int
    n_harmonic_lifted: int
    n_coexisting: int
    n_not_periodic: int
    max_abs_amplitude_error_unlifted: float
    max_abs_phase_error_deg_unlifted: float
    n_unlifted_within_tol: int
    lifted_ratio_min: float
    lifted_ratio_max: float
    n_random: int
    bands_total: int
    pitch_bands_within_ci: int
    acc_bands_within_ci: int
    bands_long_enough: list
    bands_too_short: list
    bands_short_at_some_speeds: list
    record_s: float


def overall_metrics(an: CampaignAnalysis) -> OverallMetrics:
    h = an.harmonic
    nan = float("nan")
    if h is not None and len(h):
        un = ~h.lifted
        err = np.abs(h.amplitude_ratio[un] - 1.0)
        ph = np.abs(h.phase_error_deg[un])
        lr = h.amplitude_ratio[h.lifted]
        harm = dict(
            n_harmonic=len(h),
            n_harmonic_lifted=int(np.sum(h.lifted)),
            n_coexisting=int(np.sum(h.coexisting)),
            n_not_periodic=int(np.sum(~h.periodic)),
            max_abs_amplitude_error_unlifted=float(err.max()) if err.size else nan,
            max_abs_phase_error_deg_unlifted=float(ph.max()) if ph.size else nan,
            n_unlifted_within_tol=int(np.sum(err <= AMPLITUDE_RTOL)),
            lifted_ratio_min=float(lr.min()) if lr.size else nan,
            lifted_ratio_max=float(lr.max()) if lr.size else nan,
        )
    else:
        harm = dict(
            n_harmonic=0,
            n_harmonic_lifted=0,
            n_coexisting=0,
            n_not_periodic=0,
            max_abs_amplitude_error_unlifted=nan,
            max_abs_phase_error_deg_unlifted=nan,
            n_unlifted_within_tol=0,
            lifted_ratio_min=nan,
            lifted_ratio_max=nan,
        )
    rnd = dict(
        n_random=len(an.random),
        bands_total=0,
        pitch_bands_within_ci=0,
        acc_bands_within_ci=0,
        bands_long_enough=[],
        bands_too_short=[],
        bands_short_at_some_speeds=[],
        record_s=nan,
    )
    if an.random:
        c0 = an.random[0]
        rnd["bands_total"] = sum(c.n_compared for c in an.random)
        rnd["pitch_bands_within_ci"] = int(sum(np.sum(c.pitch_within_ci) for c in an.random))
        rnd["acc_bands_within_ci"] = int(sum(np.sum(c.acc_within_ci) for c in an.random))
        # Long enough in a band when it is so at every speed (the need varies with speed).
        each = np.array([c.required_record_s <= c.record_s for c in an.random])
        enough, somewhere = np.all(each, axis=0), np.any(each, axis=0)
        labels = c0.bands.labels
        rnd["bands_long_enough"] = [lab for lab, e in zip(labels, enough, strict=True) if e]
        rnd["bands_too_short"] = [lab for lab, e in zip(labels, enough, strict=True) if not e]
        rnd["bands_short_at_some_speeds"] = [
            lab for lab, e, s in zip(labels, enough, somewhere, strict=True) if s and not e
        ]
        rnd["record_s"] = c0.record_s
    return OverallMetrics(**harm, **rnd)


def _sig(x: float, digits: int = 2) -> str:
    """``x`` to ``digits`` significant digits without an exponent (0.0042, 0.04, 1.3)."""
    if not np.isfinite(x) or x == 0.0:
        return f"{x:g}"
    decimals = max(0, digits - 1 - int(np.floor(np.log10(abs(x)))))
    return f"{x:.{decimals}f}"


def _span(lo: float, hi: float, fmt: str) -> str:
    """'1.78' for a single value, '1.60-2.40' for a range."""
    a, b = format(lo, fmt), format(hi, fmt)
    return a if a == b else f"{a}-{b}"


#: A random-road group "holds" while the share of its bands whose linear value lies inside
#: the simulated interval is at most this far below the nominal confidence: with some 17
#: correlated bands per ride, chance alone moves the share by several points.
COVERAGE_SLACK = 0.10


@dataclass(frozen=True)
class Finding:
    """One sentence of the verdict and what it says of the linear model.

    Attributes
    ----------
    kind : str
        "holds" (the linear model agrees with the rides), "fails" (it does not, or is not
        valid there) or "note" (context: counts, record length).
    text : str
    """

    kind: str
    text: str

    def __post_init__(self) -> None:
        if self.kind not in ("holds", "fails", "note"):
            raise ValueError(f"kind = {self.kind!r}; allowed: 'holds', 'fails', 'note'")


def verdict(an: CampaignAnalysis) -> list[str]:
    """A few sentences naming where the linear model holds and where it fails."""
    return [f.text for f in verdict_findings(an)]


def verdict_findings(an: CampaignAnalysis) -> list[Finding]:
    """The verdict's sentences, each marked "holds", "fails" or "note"."""
    m = overall_metrics(an)
    out: list[Finding] = []
    h = an.harmonic
    if h is not None and len(h):
        n_un = m.n_harmonic - m.n_harmonic_lifted
        ok = n_un and m.n_unlifted_within_tol == n_un
        out.append(
            Finding(
                "holds" if ok else "fails",
                f"Harmonic roads: in {n_un} of {m.n_harmonic} cases both tyres stayed on the road; "
                f"there the simulated pitch amplitude agrees with |T| A within "
                f"{_sig(100 * m.max_abs_amplitude_error_unlifted)} % (phase within "
                f"{_sig(m.max_abs_phase_error_deg_unlifted)}°), and {m.n_unlifted_within_tol} of "
                f"{n_un} are within the {100 * AMPLITUDE_RTOL:g} % target: "
                + (
                    "the linear model holds."
                    if ok
                    else f"{n_un - m.n_unlifted_within_tol} miss it."
                )
                if n_un
                else "Harmonic roads: a tyre left the road in every case.",
            )
        )
        if m.n_harmonic_lifted:
            lifted = h.lifted
            # The case the linear model gets most wrong in absolute terms: its resonance.
            worst = int(
                np.argmax(np.where(lifted, h.lin_amplitude_rad - h.sim_amplitude_rad, -np.inf))
            )
            speeds = np.unique(h.speed_m_s[lifted])
            freqs = h.freq_hz[lifted]
            out.append(
                Finding(
                    "fails",
                    f"It fails where a tyre leaves the road: {m.n_harmonic_lifted} "
                    f"{'case' if m.n_harmonic_lifted == 1 else 'cases'}, at "
                    f"{_span(speeds.min(), speeds.max(), 'g')} m/s and "
                    f"{_span(freqs.min(), freqs.max(), '.2f')} Hz. There the simulated "
                    f"amplitude is {_span(m.lifted_ratio_min, m.lifted_ratio_max, '.2f')} "
                    f"times the linear one. Largest difference at {h.speed_m_s[worst]:g} m/s, "
                    f"{h.freq_hz[worst]:.2f} Hz: {_sig(1e3 * h.sim_amplitude_rad[worst], 3)} "
                    f"mrad against {_sig(1e3 * h.lin_amplitude_rad[worst], 3)} mrad linear "
                    f"(ratio {h.amplitude_ratio[worst]:.2f}), with the front tyre off the ground "
                    f"{_sig(100 * h.share_off_ground[worst, 0])} % and the rear "
                    f"{_sig(100 * h.share_off_ground[worst, 1])} % of the time"
                    + (
                        "; that ride is not periodic, and half its pitch range is "
                        f"{_sig(1e3 * h.sim_half_range_rad[worst], 3)} mrad"
                        if not h.periodic[worst]
                        else ""
                    )
                    + (
                        f"; its fit has not settled (the amplitude drifts "
                        f"{_sig(100 * h.sim_drift[worst])} % within the window: a longer "
                        "harmonic.steady_s measures it)."
                        if not h.steady[worst]
                        else "."
                    ),
                )
            )
        onset = np.max(h.lin_force_ratio, axis=1) >= 1.0
        agree = int(np.sum(onset == h.lifted))
        text = (
            f"The linear model's own lift-off criterion (dynamic tyre force = static load) "
            f"predicts lift-off correctly in {agree} of {m.n_harmonic} cases"
        )
        misses = []
        for rows, what in (
            (onset & ~h.lifted, "it predicts lift-off and no tyre left the road"),
            (~onset & h.lifted, "a tyre left the road below the predicted onset"),
        ):
            if rows.any():
                speeds, freqs = h.speed_m_s[rows], h.freq_hz[rows]
                force = np.max(h.lin_force_ratio[rows], axis=1)
                how = sorted({f"{b} sweeps" if b != "single" else "single rides" for b in
                              np.asarray(h.branch)[rows]})  # fmt: skip
                misses.append(
                    f"in {int(rows.sum())} {what} (at {_span(speeds.min(), speeds.max(), 'g')} "
                    f"m/s, {_span(freqs.min(), freqs.max(), '.2f')} Hz, linear force ratio "
                    f"{_span(force.min(), force.max(), '.2f')}; on {' and '.join(how)})"
                )
        out.append(
            Finding(
                "holds" if agree == m.n_harmonic else "fails",
                text + (f": {'; '.join(misses)}." if misses else "."),
            )
        )
        if m.n_coexisting or len(set(h.branch)) > 1 or len(set(h.start)) > 1:
            inputs = h.input_groups()
            n_coex = sum(1 for rows in inputs.values() if h.coexisting[rows[0]])
            out.append(
                Finding(
                    "fails",
                    f"Where a tyre lifts off the answer need not be unique: at {n_coex} of "
                    f"{len(inputs)} inputs (speed, frequency) two or more steady states coexist "
                    f"({m.n_coexisting} rides), and which one a ride shows depends on how it "
                    "started or from which side a sweep came.",
                )
                if n_coex
                else Finding(
                    "note",
                    f"Every start and sweep settled on one steady state at each of the "
                    f"{len(inputs)} inputs (speed, frequency).",
                )
            )
        if m.n_not_periodic:
            out.append(
                Finding(
                    "fails",
                    f"{m.n_not_periodic} of {m.n_harmonic} rides "
                    f"{'is' if m.n_not_periodic == 1 else 'are'} not periodic at the input "
                    "frequency; their amplitudes are first-harmonic fits of a modulated motion.",
                )
            )
    if an.random:
        out.append(
            Finding(
                "note",
                f"Random road: the linear band RMS of pitch angle lies within the simulated "
                f"value's {100 * an.confidence:g} % interval in {m.pitch_bands_within_ci} of "
                f"{m.bands_total} bands, of pitch acceleration in {m.acc_bands_within_ci}.",
            )
        )
        for label, group, off in (
            (
                "tyres off the ground < 5 % of the time",
                [c for c in an.random if np.max(c.share_off_ground) < 0.05],
                False,
            ),
            (
                "tyres off the ground >= 5 % of the time",
                [c for c in an.random if np.max(c.share_off_ground) >= 0.05],
                True,
            ),
        ):
            if group:
                inside = sum(int(np.sum(c.pitch_within_ci)) for c in group)
                total = sum(c.n_compared for c in group)
                if _ride_naming(an.random) == (False, False):  # one road per speed
                    where = ", ".join(f"{v:g}" for v in sorted({c.speed_m_s for c in group}))
                    where += " m/s"
                else:
                    where = ", ".join(_ride_name(c, an.random) for c in _ride_order(group))
                holds = inside / total >= an.confidence - COVERAGE_SLACK
                text = (
                    f"At {where} ({label}): {inside} of {total} bands "
                    f"({100 * inside / total:.0f} %) within the interval (expected "
                    f"{100 * an.confidence:g} % if the linear model holds)"
                )
                if any(c.profile for c in group):  # the ensemble is of a stated spectrum
                    out.append(
                        Finding(
                            "note",
                            f"{text}: the ensemble value is of the spectrum the campaign states "
                            "for the measured profile, which the profile need not follow; the "
                            "model error alone, below, compares each ride with the linear "
                            "response to its own road.",
                        )
                    )
                elif holds and off:  # lift-off is a model error the intervals do not resolve
                    out.append(
                        Finding(
                            "note",
                            f"{text}: the scatter of one road hides what the lift-off changes "
                            "(the model error alone, below, shows it).",
                        )
                    )
                else:
                    # The intervals' power: the bands the record resolves to +-10 %.
                    sharp = sum(
                        int(np.sum((c.required_record_s <= c.record_s) & c.has_road_content))
                        for c in group
                    )
                    weak = (
                        " (the record resolves the band RMS to ±10 % in none of these "
                        f"{total} bands: the intervals are wide, and a band inside one "
                        "confirms little)"
                        if holds and sharp == 0
                        else f" (in {sharp} of these {total} bands the record resolves the band "
                        "RMS to ±10 %: elsewhere the interval is wide, and a band inside it "
                        "does not confirm much)"
                        if holds and sharp < total / 2
                        else ""
                    )
                    out.append(Finding("holds" if holds else "fails", f"{text}{weak}."))
        # Both at once (numerics where the tyres stay on, model error where they leave the
        # road): context for the two findings above, not a verdict of its own.
        out.append(Finding("note", _same_road_sentence(an)))
        if m.bands_too_short:
            labels = an.random[0].bands.labels
            enough, short = m.bands_long_enough, ", ".join(m.bands_too_short)
            head = f"A record of {m.record_s:.0f} s"
            conf = f"(at {100 * an.confidence:g} % confidence)"
            if not enough:
                text = (
                    f"{head} is too short to give the band RMS to ±10 % {conf} in any band "
                    f"({labels[0]}-{labels[-1]} Hz)"
                )
            elif list(labels[-len(enough) :]) == enough:  # the bands from one up
                text = (
                    f"{head} gives the band RMS to ±10 % {conf} only from the {enough[0]} Hz "
                    f"band up; in the bands {short} Hz it is too short"
                )
            else:
                text = (
                    f"{head} gives the band RMS to ±10 % {conf} only in the bands "
                    f"{', '.join(enough)} Hz; in {short} Hz it is too short"
                )
            some = m.bands_short_at_some_speeds
            everywhere = [b for b in m.bands_too_short if b not in some]
            if some:
                why = "the need varies with speed; the band table has it per speed"
                text += (
                    f" (at every speed in {', '.join(everywhere)} Hz, at some speeds only in "
                    f"{', '.join(some)} Hz: {why})"
                    if everywhere
                    else f" at some speeds (long enough at others: {why})"
                )
            out.append(Finding("note", f"{text}, as the paper suspected of its 150 s."))
        else:
            out.append(
                Finding("note", f"A record of {m.record_s:.0f} s gives every band RMS to ±10 %.")
            )

        # The same 5 % line as the groups above: a ride off the road longer fails the linear
        # model; a briefer lift-off is a note beside the group that holds.
        def off(c) -> str:
            front, rear = (100 * float(x) for x in c.share_off_ground)
            tyres = (
                f"front {front:.1f} %, rear {rear:.1f} %"
                if front and rear
                else (f"front {front:.1f} %" if front else f"rear {rear:.1f} %")
            )
            return f"{_ride_name(c, an.random)} ({tyres})"

        lifted = [c for c in an.random if c.lifted]
        for kind, rides, head, tail in (
            (
                "fails",
                [c for c in lifted if np.max(c.share_off_ground) >= 0.05],
                "for >= 5 % of the time",
                "; there the linear model is not valid.",
            ),
            (
                "note",
                [c for c in lifted if np.max(c.share_off_ground) < 0.05],
                "briefly (< 5 % of the time)",
                ": the linear model holds there only approximately (the model error alone, "
                "above, measures how far).",
            ),
        ):
            if rides:
                where = ", ".join(off(c) for c in _ride_order(rides))
                out.append(Finding(kind, f"Tyres left the random road {head} at {where}{tail}"))
    return out


def _ride_naming(rides) -> tuple[bool, bool]:
    """Whether a random ride's name needs its vehicle, its seed (several among ``rides``)."""
    return len({c.vehicle for c in rides}) > 1, len({c.seed for c in rides}) > 1


def _ride_name(ride, rides) -> str:
    """A random ride as the verdict names it: its speed, with its vehicle and seed where
    ``rides`` hold several ("v1 6 m/s seed 2")."""
    vehicle, seed = _ride_naming(rides)
    return (
        (f"{ride.vehicle} " if vehicle else "")
        + f"{ride.speed_m_s:g} m/s"
        + (f" {ride.road_label}" if seed else "")
    )


def _ride_order(rides) -> list:
    return sorted(rides, key=lambda c: (c.vehicle, c.speed_m_s, c.seed))


def _same_road_sentence(an: CampaignAnalysis) -> str:
    """The model error alone: simulated over same-road linear band RMS, per ride."""
    parts = []
    for c in _ride_order(an.random):
        ratio = c.pitch_ratio_same_road[c.has_road_content]
        if not ratio.size:
            continue
        share = 100 * float(np.max(c.share_off_ground))
        name = _ride_name(c, an.random)
        parts.append(
            f"{name} {_span(ratio.min(), ratio.max(), '.2f')} (a tyre off the road up to "
            f"{share:.1f} % of the time)"
            if c.lifted
            else f"{name} within {100 * float(np.max(np.abs(ratio - 1.0))):.2g} %"
        )
    clean = [c for c in an.random if not c.lifted]
    head = (
        "Model error alone, the simulated band RMS of pitch over the linear response to the "
        "very road each ride saw (same window, same estimator: no chance in it), per "
        + ("speed" if _ride_naming(an.random) == (False, False) else "ride")
        + " over the bands: "
    )
    worst = max(
        (
            float(np.max(np.abs(c.pitch_ratio_same_road[c.has_road_content] - 1.0)))
            for c in clean
            if np.any(c.has_road_content)
        ),
        default=0.0,
    )
    if not clean:
        tail = "."
    elif an.point_contact and worst <= AMPLITUDE_RTOL:
        tail = (
            f". Where the tyres stay on it is numerics only (< {100 * AMPLITUDE_RTOL:g} %); "
            "where they leave the road it is the model's error, which the ensemble comparison "
            "above mixes with the scatter of one road."
        )
    elif an.point_contact:  # said as measured: a measured profile's rides reached 0.54 %
        tail = (
            f". Where the tyres stay on, the rides differ by up to {100 * worst:.2g} %, more "
            f"than the numerics alone give (< {100 * AMPLITUDE_RTOL:g} % on generated roads): "
            "something of this road reaches the ride and the linear model differently (not "
            "analysed here; a road with content finer than the ride's steps can cause it); "
            "where they leave the road it is the model's error as well."
        )
    else:  # a rigid disc filters the road: not numerics alone even with the tyres on
        tail = (
            ". Here the tyres meet the road as rigid discs, which filter its short wavelengths "
            "where the linear model follows it point by point: where they stay on, that "
            "filtering and the numerics; where they leave the road, lift-off as well."
        )
    return head + ", ".join(parts) + tail
