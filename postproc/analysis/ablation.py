"""The assumption ablation: which neglected effect causes which difference from the linear model.

The paper's linear model rests on stated simplifications; its Adams check relaxed them all at
once. The ablation relaxes them one at a time, on the same roads, speeds and seeds, as a
ladder of steps (``porpoise.sim.campaign.ABLATION_STEPS``)::

    linear model -> rig with lift-off -> + unsprung mass -> + wheel radius (drive mode)
                 -> + horizontal forces (drive mode, exact geometry)
                 -> + touch-only tyre (Fiala normal force) -> + rolling wheels with slip
                 -> + drive torque at the wheels -> + drawbar pull  (Mode.FIALA)

A campaign of several ``models`` (e.g. rig and fiala on the same roads) is the same ladder
with those steps: its first difference is what lift-off changes in the paper's own model
(linear -> rig), the next what the paper's simplifications cost (rig -> full model).

For each case (vehicle, speed, input frequency or seed) the difference between the last step
and the linear model is split into the contributions of the steps, Delta_i = Q_i - Q_(i-1),
which sum to it exactly; the share of step i is Delta_i / (Q_last - Q_linear). Q is the
steady-state pitch amplitude (harmonic roads, Fig. 6) or the third-octave band RMS of pitch
angle and acceleration (random roads, Figs. 7-8); on a random road the linear value is the
linear model's response to the very road the ride saw, over the same window through the same
estimator (``RandomCase.same_road_pitch_rms_rad``), so no step carries the chance of the road.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .branches import PERIODIC_SPREAD
from .cross_validation import PATH_LAG_LIMIT, CampaignAnalysis, branch_label
from .linear_prediction import geometry_ratio
from .metrics import _sig, _span

__all__ = [
    "STEP_LABELS",
    "AblationLadder",
    "HarmonicLadder",
    "RandomLadder",
    "build_ladder",
    "step_sentences",
    "ladder_sentences",
    "models_verdict",
    "step_label",
]

#: How the steps read in sentences and legends.
STEP_LABELS = {
    "linear": "linear model",
    "rig": "lift-off (rig)",
    "unsprung_mass": "unsprung mass",
    "wheel_radius": "wheel radius (drive mode)",
    "horizontal_forces": "horizontal forces",
    "touch_only": "touch-only tyre",
    "rolling_wheels": "rolling wheels with slip",
    "drive_torque": "drive torque at the wheels",
    "drawbar_pull": "drawbar pull",
    "drive": "drive mode",
    "fiala": "full multibody model",
}


def step_label(step: str) -> str:
    return STEP_LABELS.get(step, step)


# Below this |Q_last - Q_linear| relative to Q_linear, shares are not meaningful (0/0).
_MIN_RELATIVE_DIFFERENCE = 1e-3


@dataclass(frozen=True)
class HarmonicLadder:
    """Pitch amplitude per step for each harmonic case.

    Attributes
    ----------
    steps : tuple of str
        "linear" then the simulated steps, in ladder order.
    vehicle : list of str
    speed_m_s, freq_hz : (n,) ndarray
    amplitude_rad : (n, n_steps) ndarray
        Steady-state pitch amplitude [rad] at each step (column 0: linear |T| A).
    lifted : (n, n_steps) ndarray of bool
        A tyre left the road at that step (False for the linear column).
    amplitude_m : (n,) ndarray
        Road amplitude A [m].
    branch, start : list of str
        Which sweep a ride belongs to and how it started (``HarmonicTable``): a (speed,
        frequency) repeats once per sweep and start.
    geometry_ratio : (n, n_steps) ndarray
        The linear amplitude with the step's contact geometry over |T| A
        (:func:`~.linear_prediction.geometry_ratio`): 1 where the step's tyres push vertically
        at a point (the linear column, rig, drive without ``wheel_radius`` and
        ``horizontal_forces``); nan at an exact wheelbase zero or for a geometry without a
        linear counterpart (drive with ``drive_at_ground``).
    geometry : tuple of (bool, bool or None)
        Per step, its rides' contact geometry: (rigid discs, forces along the road normal at
        the wheel centres) as ``CampaignAnalysis.point_contact`` (negated) and
        ``exact_geometry``; (False, False) for the linear column.
    strobe_spread : (n, n_steps) ndarray
        Spread of the ride's once-per-period samples over its amplitude
        (``HarmonicTable.strobe_spread``; 0 for the linear column): above
        ``PERIODIC_SPREAD`` the ride is not periodic, and its first-harmonic fit moves with the
        fit window, so a step's small share of such a ride is not resolved.
    path_lag : (n, n_steps) ndarray
        How far a travelling step's vehicle strayed from its constant-speed path, in
        wavelengths (``HarmonicTable.path_lag_wavelengths``; 0 for the linear column and the
        rig): beyond ``PATH_LAG_LIMIT`` the ride is not on the road under its wheels.
    """

    steps: tuple[str, ...]
    vehicle: list
    speed_m_s: np.ndarray
    freq_hz: np.ndarray
    amplitude_rad: np.ndarray
    lifted: np.ndarray
    amplitude_m: np.ndarray
    branch: list
    start: list
    geometry_ratio: np.ndarray
    geometry: tuple
    strobe_spread: np.ndarray
    path_lag: np.ndarray

    @property
    def contribution_rad(self) -> np.ndarray:
        """(n, n_steps - 1): Q_i - Q_(i-1) for the simulated steps [rad]."""
        return np.diff(self.amplitude_rad, axis=1)

    @property
    def share(self) -> np.ndarray:
        """(n, n_steps - 1): each step's share of Q_last - Q_linear (nan where it is ~0)."""
        total = self.amplitude_rad[:, -1] - self.amplitude_rad[:, 0]
        ok = np.abs(total) > _MIN_RELATIVE_DIFFERENCE * self.amplitude_rad[:, 0]
        out = np.full(self.contribution_rad.shape, np.nan)
        out[ok] = self.contribution_rad[ok] / total[ok, None]
        return out


@dataclass(frozen=True)
class RandomLadder:
    """Band RMS per step for one random-road case (vehicle, speed, seed).

    Attributes
    ----------
    steps : tuple of str
    vehicle : str
    speed_m_s : float
    seed : int
    band_labels : tuple of str
    pitch_rms_rad, acc_rms_rad_s2 : (n_steps, n_bands) ndarray
        Row 0: the linear model's band RMS on the very road of the ride (its same-road
        response, ``RandomCase.same_road_pitch_rms_rad``: no chance of the road in a step);
        then each simulated step.
    share_off_ground : (n_steps, 2) ndarray
    road_label : str
        ``seed 3`` or ``profile road.csv`` (``RandomCase.road_label``).
    """

    steps: tuple[str, ...]
    vehicle: str
    speed_m_s: float
    seed: int
    band_labels: tuple
    pitch_rms_rad: np.ndarray
    acc_rms_rad_s2: np.ndarray
    share_off_ground: np.ndarray
    road_label: str = ""

    def __post_init__(self) -> None:
        if not self.road_label:
            object.__setattr__(self, "road_label", f"seed {self.seed}")

    def broadband_pitch_rms_rad(self) -> np.ndarray:
        """(n_steps,) pitch RMS over all bands [rad]."""
        return np.sqrt(np.sum(self.pitch_rms_rad**2, axis=1))

    def broadband_share(self) -> np.ndarray:
        """(n_steps - 1,) shares of the broadband pitch RMS difference (nan if ~0)."""
        q = self.broadband_pitch_rms_rad()
        total = q[-1] - q[0]
        if abs(total) <= _MIN_RELATIVE_DIFFERENCE * q[0]:
            return np.full(q.size - 1, np.nan)
        return np.diff(q) / total


@dataclass(frozen=True)
class AblationLadder:
    """The whole ladder: harmonic cases in one table, random cases one by one.

    Attributes
    ----------
    steps : tuple of str
        "linear" then the simulated steps, in ladder order.
    harmonic : HarmonicLadder or None
    random : list of RandomLadder
    """

    steps: tuple[str, ...]
    harmonic: HarmonicLadder | None
    random: list


def _key(vehicle: str, speed: float, x: float, *how: str) -> tuple:
    """A case's input: vehicle, speed, frequency (or seed), and how a harmonic ride started."""
    return (vehicle, round(float(speed), 9), round(float(x), 9), *how)


def _harmonic_keys(h) -> list[tuple]:
    return [
        _key(v, s, f, b, st)
        for v, s, f, b, st in zip(h.vehicle, h.speed_m_s, h.freq_hz, h.branch, h.start, strict=True)
    ]


def _geometry_ratios(an: CampaignAnalysis, h) -> np.ndarray:
    """:func:`geometry_ratio` of each harmonic row of ``h`` with the contact geometry of
    ``an``'s rides (nan for a geometry without a linear counterpart)."""
    if an.exact_geometry is None:
        return np.full(len(h), np.nan)
    cache: dict = {}
    out = np.empty(len(h))
    for i in range(len(h)):
        key = (h.vehicle[i], float(h.freq_hz[i]), float(h.speed_m_s[i]), float(h.amplitude_m[i]))
        if key not in cache:
            cache[key] = geometry_ratio(
                an.vehicles[key[0]],
                *key[1:],
                disc=not an.point_contact,
                exact=an.exact_geometry,
            )
        out[i] = cache[key]
    return out


def build_ladder(steps: list[tuple[str, CampaignAnalysis]]) -> AblationLadder:
    """Match the cases of each simulated step and stack them into a ladder.

    Parameters
    ----------
    steps : list of (step name, CampaignAnalysis)
        The simulated steps in ladder order, each analysed against the linear model. The
        linear column is taken from the first step's linear predictions.

    Raises
    ------
    ValueError
        If a case of the first step has no counterpart in another step.
    """
    if not steps:
        raise ValueError("steps is empty; allowed: at least one simulated step")
    names = ("linear", *(s for s, _ in steps))
    first = steps[0][1]
    harmonic = None
    if first.harmonic is not None:
        h0 = first.harmonic
        keys = _harmonic_keys(h0)
        amp = np.empty((len(keys), len(names)))
        lifted = np.zeros((len(keys), len(names)), dtype=bool)
        spread = np.zeros((len(keys), len(names)))
        lag = np.zeros((len(keys), len(names)))
        amp[:, 0] = h0.lin_amplitude_rad
        geometry = np.ones((len(keys), len(names)))
        for j, (name, an) in enumerate(steps, start=1):
            h = an.harmonic
            index = {k: i for i, k in enumerate(_harmonic_keys(h))}
            missing = [k for k in keys if k not in index]
            if missing:
                raise ValueError(f"step {name!r} lacks the harmonic case {missing[0]}")
            rows = [index[k] for k in keys]
            amp[:, j] = h.sim_amplitude_rad[rows]
            lifted[:, j] = h.lifted[rows]
            spread[:, j] = np.nan_to_num(h.strobe_spread[rows], nan=np.inf)
            lag[:, j] = h.path_lag_wavelengths[rows]
            if not an.point_contact or an.exact_geometry is not False:
                geometry[:, j] = _geometry_ratios(an, h0)
        harmonic = HarmonicLadder(
            names,
            list(h0.vehicle),
            h0.speed_m_s.copy(),
            h0.freq_hz.copy(),
            amp,
            lifted,
            h0.amplitude_m.copy(),
            list(h0.branch),
            list(h0.start),
            geometry,
            ((False, False), *((not an.point_contact, an.exact_geometry) for _, an in steps)),
            spread,
            lag,
        )
    randoms = []
    for c0 in first.random:
        # The linear model's response to the very road of the ride, same window and estimator:
        # the ensemble value put the road's chance into the first step ("-0.27 mrad from
        # lift-off" on a ride whose tyres never left the road).
        pitch = [c0.same_road_pitch_rms_rad]
        acc = [c0.same_road_acc_rms_rad_s2]
        off = [np.zeros(2)]
        for name, an in steps:
            match = [
                c
                for c in an.random
                if _key(c.vehicle, c.speed_m_s, c.seed) == _key(c0.vehicle, c0.speed_m_s, c0.seed)
            ]
            if not match:
                raise ValueError(
                    f"step {name!r} lacks the random case {c0.vehicle} "
                    f"{c0.speed_m_s} m/s seed {c0.seed}"
                )
            pitch.append(match[0].sim_pitch_rms_rad)
            acc.append(match[0].sim_acc_rms_rad_s2)
            off.append(match[0].share_off_ground)
        randoms.append(
            RandomLadder(
                names,
                c0.vehicle,
                c0.speed_m_s,
                c0.seed,
                tuple(c0.bands.labels),
                np.array(pitch),
                np.array(acc),
                np.array(off),
                c0.road_label,
            )
        )
    return AblationLadder(names, harmonic, randoms)


def _how(h: HarmonicLadder, i: int) -> str:
    """How row i's ride came about: "down sweep", "abrupt start"."""
    how = branch_label(h.branch[i], h.start[i])
    return f"{how} sweep" if how in ("up", "down") else how.replace("single, ", "") + " start"


def ladder_sentences(ladder: AblationLadder, top: int = 3) -> list[str]:
    """Sentences such as "at 12 m/s, 1.80 Hz, 64 % of the difference comes from lift-off"."""
    out = []
    h = ladder.harmonic
    if h is not None:
        total = h.amplitude_rad[:, -1] - h.amplitude_rad[:, 0]
        order = np.argsort(-np.abs(total))[:top]
        for i in order:
            if not np.isfinite(h.share[i]).all():
                continue
            steps = ladder.steps[1:]
            delta = h.contribution_rad[i]
            if np.sum(np.abs(delta)) <= 1.5 * abs(total[i]):  # shares of the change
                parts = ", ".join(
                    f"{round(100 * s)} % from {step_label(name)}"  # round: never "-0 %"
                    for name, s in zip(steps, h.share[i], strict=True)
                )
            else:  # steps that cancel: shares of the small net change run to hundreds of %
                parts = "in mrad " + ", ".join(
                    f"{1e3 * d:+.2f} from {step_label(name)}"
                    for name, d in zip(steps, delta, strict=True)
                )
            loose = h.strobe_spread[i, 1:] > PERIODIC_SPREAD
            out.append(
                f"{h.vehicle[i]} at {h.speed_m_s[i]:g} m/s, {h.freq_hz[i]:.2f} Hz "
                f"({_how(h, i)}): the pitch "
                f"amplitude goes from {1e3 * h.amplitude_rad[i, 0]:.1f} mrad (linear) to "
                f"{1e3 * h.amplitude_rad[i, -1]:.1f} mrad (last step); of that difference "
                f"{parts}."
                + (
                    f" The ride is not periodic at {int(loose.sum())} of {loose.size} steps "
                    f"(its once-per-period samples spread over up to "
                    f"{_sig(100 * np.max(h.strobe_spread[i, 1:]))} % of the amplitude): its "
                    "first-harmonic fits move with the fit window, so small shares there are "
                    "not resolved."
                    if loose.any()
                    else ""
                )
            )
    for r in ladder.random:
        q = r.broadband_pitch_rms_rad()
        # Each step's change in mrad alone: shares of a small net change ran to hundreds of
        # per cent either way ("453 % from lift-off, -353 % from the full model").
        parts = ", ".join(
            f"{1e3 * dq:+.2f} mrad from {step_label(name)}"
            for name, dq in zip(ladder.steps[1:], np.diff(q), strict=True)
        )
        out.append(
            f"{r.vehicle} at {r.speed_m_s:g} m/s on the random road ({r.road_label}): "
            f"broadband pitch RMS {1e3 * q[0]:.2f} mrad (linear) -> {1e3 * q[-1]:.2f} mrad; "
            f"{parts}."
        )
    return out


def step_sentences(ladder: AblationLadder) -> list[str]:
    """For an ablation: per step, what it changes of the harmonic amplitudes against the step
    before (with the tyres on the road and with lift-off, the largest change and where), and
    for a step that changes the contact geometry (wheel radius, horizontal forces) how much of
    that the linear model with the new geometry predicts."""
    h = ladder.harmonic
    if h is None:
        return []
    return [_harmonic_step_sentence(h, j) for j in range(1, len(h.steps))]


def models_verdict(ladder: AblationLadder) -> list[str]:
    """For a campaign of several models: what lift-off changes in the paper's model (linear ->
    first model) and what each further model changes (its simplifications' cost)."""
    out = []
    h = ladder.harmonic
    names = ladder.steps
    for j in range(1, len(names)):
        before, after = step_label(names[j - 1]), step_label(names[j])
        if h is not None:
            out.append(_harmonic_step_sentence(h, j, split_hint=True))
        if ladder.random:
            q = np.array([r.broadband_pitch_rms_rad() for r in ladder.random])
            ratio = q[:, j] / q[:, j - 1]
            rides = (
                "speeds"
                if len({(r.vehicle, r.road_label) for r in ladder.random}) == 1
                else "rides (vehicles, speeds and roads)"
            )
            out.append(
                f"{after} against {before} on the random road: broadband pitch RMS ratio "
                + (
                    f"{ratio.min():.3f}-{ratio.max():.3f} over the {rides}."
                    if f"{ratio.min():.3f}" != f"{ratio.max():.3f}"
                    else f"{ratio.min():.3f} for every one of the {rides}."
                )
            )
    return out


# Relative differences beyond this are counted as large in the models' verdict.
_LARGE_RELATIVE = 0.2


def _harmonic_step_sentence(h: HarmonicLadder, j: int, split_hint: bool = False) -> str:
    """What step j changes of the harmonic amplitudes against step j - 1, in mrad and as
    ratios; where its contact geometry differs, how much of it the linear model with that
    geometry predicts. ``split_hint``: point to the ablation campaign for the rest (a step of
    several changes at once, such as a whole model)."""
    before, after = step_label(h.steps[j - 1]), step_label(h.steps[j])
    a0, a1 = h.amplitude_rad[:, j - 1], h.amplitude_rad[:, j]
    ratio = a1 / a0
    steady = ~(h.lifted[:, j] | h.lifted[:, j - 1])
    lifted = ~steady

    several = len(set(h.vehicle)) > 1

    def where(i: int) -> str:  # "1 m/s, 2.50 Hz, down sweep" (with its vehicle, of several)
        head = f"{h.vehicle[i]} " if several else ""
        return f"{head}{h.speed_m_s[i]:g} m/s, {h.freq_hz[i]:.2f} Hz, {_how(h, i)}"

    def largest(change, rows) -> str:  # "5.4 mrad (1 m/s, 2.50 Hz, ...)" among rows
        i = int(np.flatnonzero(rows)[np.argmax(np.abs(change[rows]))])
        return f"{_sig(1e3 * abs(change[i]))} mrad ({where(i)})"

    def median_pct(r) -> str:
        m = float(np.median(np.abs(r - 1)))
        return "0 %" if m < ROUND_OFF else f"{_sig(100 * m)} %"

    text = f"{after} against {before}: harmonic pitch amplitudes"
    if steady.any():
        text += (
            f" differ by {_pct_range(ratio[steady])} where both keep their tyres on the road "
            f"(median of |difference| {median_pct(ratio[steady])}"
        )
        large = steady & (np.abs(ratio - 1) > _LARGE_RELATIVE)
        # Said only where it tells something: the large ratios sit at small amplitudes.
        if large.any() and np.max(a0[large]) < 0.5 * np.max(a0[steady]):
            text += (
                f"; more than {100 * _LARGE_RELATIVE:g} % only where the amplitude is below "
                f"{_sig(1e3 * np.max(a0[large]))} mrad, of up to "
                f"{_sig(1e3 * np.max(a0[steady]))} mrad with the tyres on"
            )
        text += ")"
        if lifted.any():
            text += f" and by {_pct_range(ratio[lifted])} where a tyre lifts off"
    else:
        text += f" differ by {_pct_range(ratio[lifted])}, a tyre off the road in every ride"
    change = np.abs(a1 - a0)
    if np.max(change) == 0.0:
        text += "; no ride changes at all."
    elif np.max(change / np.maximum(np.maximum(np.abs(a0), np.abs(a1)), 1e-300)) < ROUND_OFF:
        text += (
            f"; no ride changes by more than round-off (largest relative change "
            f"{float(np.max(change / np.maximum(np.abs(a0), 1e-300))):.1g}: the same "
            "arithmetic in another order)."
        )
    else:
        # The largest change in mrad (the largest ratio sat at a 0.03 mrad amplitude).
        i = int(np.argmax(change))
        text += (
            f"; the largest change at {where(i)} ({_pair_mrad(a0[i], a1[i])}"
            + (", a tyre off the road" if lifted[i] else "")
            + ")."
        )
    text += (
        f" Lift-off in {int(h.lifted[:, j - 1].sum())} -> {int(h.lifted[:, j].sum())} of "
        f"{len(ratio)} rides."
    )
    strayed = h.path_lag[:, j] > PATH_LAG_LIMIT
    if strayed.any():
        k = int(np.argmax(h.path_lag[:, j]))
        lost = strayed & h.lifted[:, j]
        metres = h.path_lag[k, j] * h.speed_m_s[k] / h.freq_hz[k]
        text += (
            f" In {int(strayed.sum())} of {len(ratio)} rides the vehicle strayed from its "
            f"constant-speed path by more than {100 * PATH_LAG_LIMIT:g} % of a wavelength "
            f"({int(lost.sum())} of them with a tyre off the road), up to "
            f"{h.path_lag[k, j]:.2g} wavelengths ({_sig(metres, 2)} m) at {where(k)}. The "
            "road reaches the tyres along that path, not under the wheels, so these rides are "
            "not on the exact road, "
            "and their differences from the step before include that error (the tyres' "
            "tangent planes miss a sine by (2 pi lag)^2 / 2 of its amplitude, more where the "
            "lag is a sizeable part of a wavelength)."
        )
    if h.geometry[j][1] is None:
        text += (
            " This step's servo at the ground (drive_at_ground) has no linear counterpart: "
            "its contact geometry is not predicted."
        )
    disc, exact = h.geometry[j]
    parts = []
    if disc and not h.geometry[j - 1][0]:
        parts.append(
            "rigid discs filter the road (a disc's centre follows the road's offset curve: its "
            "contact point moves fore and aft on the slopes, and once the disc bridges the "
            "troughs it leaves out more of the sine)"
        )
    if exact and not h.geometry[j - 1][1]:
        parts.append(
            "the tyre forces act at the wheel centres along the road normal (the pitched "
            "body's lever arms, a longitudinal force on slopes)"
        )
    predicted = h.geometry_ratio[:, j] / h.geometry_ratio[:, j - 1]
    use = steady & np.isfinite(predicted)
    if parts and use.any():
        expected = a0 * predicted  # step j - 1 with step j's contact geometry
        rest = a1 / expected
        worse = use & (np.abs(a1 - expected) > np.abs(a1 - a0))
        text += (
            f" In this {'model' if split_hint else 'step'} {' and '.join(parts)}. The linear "
            "model with that contact geometry ("
            + "; ".join(
                s
                for s, on in (
                    ("the disc's effective road exact", disc),
                    ("the forces' lever arms and tilt to first order in the road's slope", exact),
                )
                if on
            )
            + ") predicts these "
            f"differences: with the tyres on the road the largest, {largest(a1 - a0, use)}, "
            f"falls to {largest(a1 - expected, use)} against the prediction, the median of "
            f"|difference| from {median_pct(ratio[use])} to {median_pct(rest[use])} (the "
            f"largest relative one {_sig(100 * np.max(np.abs(rest[use] - 1)))} %"
            + (
                f"; in {int(worse.sum())} of {int(use.sum())} rides, at "
                f"{_span(h.speed_m_s[worse].min(), h.speed_m_s[worse].max(), 'g')} m/s, the "
                "prediction is further off than no correction"
                if worse.any()
                else ""
            )
            + "); the rest is "
            + (
                f"what else the {after} adds, and the geometry's higher orders (an ablation "
                "campaign, campaigns/ablation.toml, splits it step by step)."
                if split_hint
                else "the geometry's higher orders and the numerics."
            )
        )
    return text


def _pair_mrad(x_rad: float, y_rad: float) -> str:
    """ "4.10 -> 4.35 mrad": both to the decimals of 3 significant digits of the larger, or
    more where the change needs them to show (2 significant digits of it, at most 6)."""
    big, change = max(abs(x_rad), abs(y_rad)) * 1e3, abs(x_rad - y_rad) * 1e3
    decimals = max(0, 2 - int(np.floor(np.log10(big)))) if big > 0 else 0
    if change > 0:
        decimals = min(6, max(decimals, 1 - int(np.floor(np.log10(change)))))
    return f"{1e3 * x_rad:.{decimals}f} -> {1e3 * y_rad:.{decimals}f} mrad"


#: Relative changes below this are round-off (two MuJoCo models of the same physics, the
#: drive mode's exact arithmetic against the rig's, differ by 1e-15..1e-13): they read as 0,
#: not as -0.00000000000013 %.
ROUND_OFF = 1e-9


def _pct(ratio: float) -> str:
    """ratio - 1 in per cent with its sign: one decimal, or 2 significant digits below 0.05 %
    (a -0.019 % change read "+0.0 %"); 0.0 within :data:`ROUND_OFF`."""
    x = 100.0 * (ratio - 1.0)
    if abs(x) < 100.0 * ROUND_OFF:
        return "0.0"
    return f"{x:+.1f}" if abs(x) >= 0.05 else ("+" if x > 0 else "-") + _sig(abs(x))


def _pct_range(ratio: np.ndarray) -> str:
    if ratio.size == 0:
        return "-"
    lo, hi = (_pct(x) for x in (ratio.min(), ratio.max()))
    return f"{lo} %" if lo == hi else f"{lo} % to {hi} %"
