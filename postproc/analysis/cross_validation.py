"""Cross-validation of a campaign: each stored ride against the linear model.

Reads the results store (``results.h5``, plain h5py) and returns a :class:`CampaignAnalysis`
data object; figures and the report consume it.

Harmonic cases (Fig. 6): the steady-state pitch amplitude and phase at the input frequency
(:func:`postproc.steady_state.fit_steady_sine` after the case's settle time) against
|T(jw)| A and arg T(jw); with lift-off flags and the linear model's predicted onset.
Random cases (Figs. 7-8, 3): third-octave band RMS of pitch angle and acceleration with
chi-square confidence intervals, against the linear model's band RMS on the same road
spectrum and speed; Welch PSD of pitch against |T|^2 G(f).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import h5py
import numpy as np

from porpoise.models import Vehicle
from porpoise.models.linear import static_axle_loads, transmittance
from porpoise.postproc.confidence import band_dof, band_rms_confidence, record_length_for_rms_error_s
from porpoise.postproc.liftoff import linear_force_ratio
from porpoise.postproc.linear_prediction import pitch_acceleration_psd, pitch_psd
from porpoise.postproc.steady_state import SteadyStateError, fit_steady_sine
from porpoise.postproc.third_octave import ThirdOctaveBands, band_rms_from_function, band_rms_from_signal
from porpoise.roads import RoadSpectrum

__all__ = ["CampaignAnalysis", "HarmonicTable", "RandomCase", "analyse_store"]

# A case counts as "lifted" when a tyre was off the ground for more than this share of the
# steady window (one step in 10^4 is numerical noise at a contact-threshold crossing).
_LIFTED_SHARE = 1e-4
# Accuracy the MuJoCo issue asks of the linear regime: amplitude within 0.5 %.
AMPLITUDE_RTOL = 0.005


@dataclass(frozen=True)
class HarmonicTable:
    """All harmonic cases of a campaign as columns, one row per case (n rows).

    Attributes
    ----------
    key : (n,) list of str
    vehicle : (n,) list of str
    speed_m_s, freq_hz, amplitude_m : (n,) ndarray
        Speed [m/s], input frequency [Hz], road amplitude [m].
    sim_amplitude_rad, sim_phase_rad : (n,) ndarray
        Steady-state pitch amplitude [rad] and phase [rad] at the input frequency.
    sim_half_range_rad : (n,) ndarray
        Half the peak-to-peak pitch over the fit window [rad] (the amplitude an
        oscillogram shows; differs from the fundamental once tyres lift off).
    steady : (n,) ndarray of bool
        The fit window had converged (amplitude drift below 0.2 %); False: the response is
        not periodic at the input frequency (lift-off), the fit is the fundamental component.
    lin_amplitude_rad, lin_phase_rad : (n,) ndarray
        |T(jw)| A and arg T(jw).
    share_off_ground : (n, 2) ndarray
        Share of time each tyre (front, rear) had zero force after the settle time.
    longest_flight_s : (n, 2) ndarray
    min_force_ratio : (n, 2) ndarray
        Minimum tyre force over its static load (0 = lift-off, 1 = never unloaded).
    lin_force_ratio : (n, 2) ndarray
        Linear model's dynamic force amplitude over static load; >= 1: predicted lift-off.
    """

    key: list
    vehicle: list
    speed_m_s: np.ndarray
    freq_hz: np.ndarray
    amplitude_m: np.ndarray
    sim_amplitude_rad: np.ndarray
    sim_phase_rad: np.ndarray
    sim_half_range_rad: np.ndarray
    steady: np.ndarray
    lin_amplitude_rad: np.ndarray
    lin_phase_rad: np.ndarray
    share_off_ground: np.ndarray
    longest_flight_s: np.ndarray
    min_force_ratio: np.ndarray
    lin_force_ratio: np.ndarray

    @property
    def amplitude_ratio(self) -> np.ndarray:
        """Simulated over linear pitch amplitude."""
        return self.sim_amplitude_rad / self.lin_amplitude_rad

    @property
    def phase_error_deg(self) -> np.ndarray:
        """Simulated minus linear phase, wrapped to (-180, 180] degrees."""
        d = np.angle(np.exp(1j * (self.sim_phase_rad - self.lin_phase_rad)))
        return np.degrees(d)

    @property
    def lifted(self) -> np.ndarray:
        """A tyre left the road in the steady window (the linear model does not hold)."""
        return np.max(self.share_off_ground, axis=1) > _LIFTED_SHARE

    def __len__(self) -> int:
        return len(self.key)


@dataclass(frozen=True)
class RandomCase:
    """One random-road ride against the linear model.

    Attributes
    ----------
    key, vehicle : str
    speed_m_s : float
    seed : int
    record_s : float
        Length of the record used, after dropping the settle time [s].
    bands : ThirdOctaveBands
    sim_pitch_rms_rad, lin_pitch_rms_rad : (n_bands,) ndarray
        Band RMS of pitch angle [rad], simulated and linear.
    sim_acc_rms_rad_s2, lin_acc_rms_rad_s2 : (n_bands,) ndarray
        Band RMS of pitch acceleration [rad/s^2].
    pitch_ci_lo, pitch_ci_hi, acc_ci_lo, acc_ci_hi : (n_bands,) ndarray
        Confidence interval of the true band RMS around each simulated value.
    dof : (n_bands,) ndarray
        Degrees of freedom 2 B T of each band estimate.
    required_record_s : (n_bands,) ndarray
        Record length giving a +-10 % RMS interval at the campaign's confidence level [s].
    psd_freq_hz, sim_pitch_psd, lin_pitch_psd : (n_f,) ndarray
        Welch PSD of pitch [rad^2/Hz] and the linear |T|^2 G(f).
    share_off_ground, longest_flight_s : (2,) ndarray
    min_force_ratio : (2,) ndarray
        Minimum tyre force over its static load (0 = the tyre left the road).
    """

    key: str
    vehicle: str
    speed_m_s: float
    seed: int
    record_s: float
    bands: ThirdOctaveBands
    sim_pitch_rms_rad: np.ndarray
    lin_pitch_rms_rad: np.ndarray
    sim_acc_rms_rad_s2: np.ndarray
    lin_acc_rms_rad_s2: np.ndarray
    pitch_ci_lo: np.ndarray
    pitch_ci_hi: np.ndarray
    acc_ci_lo: np.ndarray
    acc_ci_hi: np.ndarray
    dof: np.ndarray
    required_record_s: np.ndarray
    psd_freq_hz: np.ndarray
    sim_pitch_psd: np.ndarray
    lin_pitch_psd: np.ndarray
    share_off_ground: np.ndarray
    longest_flight_s: np.ndarray
    min_force_ratio: np.ndarray

    @property
    def pitch_within_ci(self) -> np.ndarray:
        return (self.lin_pitch_rms_rad >= self.pitch_ci_lo) & (
            self.lin_pitch_rms_rad <= self.pitch_ci_hi
        )

    @property
    def acc_within_ci(self) -> np.ndarray:
        return (self.lin_acc_rms_rad_s2 >= self.acc_ci_lo) & (
            self.lin_acc_rms_rad_s2 <= self.acc_ci_hi
        )

    @property
    def lifted(self) -> bool:
        return bool(np.max(self.share_off_ground) > _LIFTED_SHARE)


@dataclass(frozen=True)
class CampaignAnalysis:
    """Everything the figures and the report need, computed from the store."""

    campaign: dict
    vehicles: dict  # name -> Vehicle
    harmonic: HarmonicTable | None
    random: list = field(default_factory=list)
    confidence: float = 0.90

    def peak_shift(self) -> list[dict]:
        """Per (vehicle, speed): frequency of the largest simulated and linear amplitude.

        The simulated peak is located on the campaign's frequency grid with a parabola
        through the largest point and its neighbours; the linear peak on a 1 mHz grid.
        """
        h = self.harmonic
        out = []
        if h is None:
            return out
        for name in dict.fromkeys(h.vehicle):
            v = self.vehicles[name]
            for speed in np.unique(h.speed_m_s[np.array(h.vehicle) == name]):
                sel = (np.array(h.vehicle) == name) & (h.speed_m_s == speed)
                f = h.freq_hz[sel]
                order = np.argsort(f)
                f, amp = f[order], (h.sim_amplitude_rad[sel] / h.amplitude_m[sel])[order]
                fs = _parabolic_peak(f, amp)
                fine = np.arange(f.min(), f.max(), 1e-3)
                fl = float(fine[np.argmax(np.abs(transmittance(v, fine, speed)))])
                lifted = bool(np.any(h.lifted[sel]))
                out.append(
                    {
                        "vehicle": name,
                        "speed_m_s": float(speed),
                        "sim_peak_hz": fs,
                        "lin_peak_hz": fl,
                        "shift_hz": fs - fl,
                        "lifted": lifted,
                    }
                )
        return out


def _parabolic_peak(f: np.ndarray, y: np.ndarray) -> float:
    i = int(np.argmax(y))
    if i == 0 or i == len(y) - 1:
        return float(f[i])
    x0, x1, x2 = f[i - 1 : i + 2]
    y0, y1, y2 = y[i - 1 : i + 2]
    denom = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denom
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / denom
    return float(-b / (2.0 * a)) if a < 0 else float(f[i])


def _liftoff(attrs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lo = json.loads(attrs["liftoff"])
    return (
        np.asarray(lo["share_off_ground"]),
        np.asarray(lo["longest_flight_s"]),
        np.asarray(lo["min_tyre_force_n"]),
    )


def _harmonic_row(g: h5py.Group, vehicle: Vehicle, cfg: dict) -> dict:
    t = g["t_s"][()]
    pitch = g["pitch_rad"][()]
    speed, lam, amp = cfg["speed_m_s"], cfg["wavelength_m"], cfg["amplitude_m"]
    f = speed / lam
    settle = cfg["settle_s"]
    try:
        fit = fit_steady_sine(t, pitch, f, settle)
        steady = True
    except SteadyStateError:
        fit = fit_steady_sine(t, pitch, f, settle, convergence_rtol=np.inf)
        steady = False
    window = t >= fit.start_s
    T = complex(transmittance(vehicle, f, speed))
    share, longest, fmin = _liftoff(g.attrs)
    loads = static_axle_loads(vehicle)
    return {
        "sim_amplitude_rad": fit.amplitude,
        "sim_phase_rad": fit.phase_rad,
        "sim_half_range_rad": 0.5 * float(np.ptp(pitch[window])),
        "steady": steady,
        "lin_amplitude_rad": abs(T) * amp,
        "lin_phase_rad": float(np.angle(T)),
        "share_off_ground": share,
        "longest_flight_s": longest,
        "min_force_ratio": fmin / np.array([loads.front_n, loads.rear_n]),
        "lin_force_ratio": linear_force_ratio(vehicle, f, speed, amp),
        "freq_hz": f,
        "speed_m_s": speed,
        "amplitude_m": amp,
    }


def _random_case(
    key: str, g: h5py.Group, vehicle: Vehicle, cfg: dict, post: dict, settle_s: float
) -> RandomCase:
    from scipy.signal import welch

    t = g["t_s"][()]
    fs = 1.0 / (t[1] - t[0])
    keep = t >= t[0] + settle_s
    pitch = g["pitch_rad"][()][keep]
    acc = g["pitch_acc_rad_s2"][()][keep]
    record_s = pitch.size / fs
    bands = ThirdOctaveBands.standard(post["band_lo_hz"], post["band_hi_hz"])
    speed = cfg["speed_m_s"]
    spectrum = RoadSpectrum(cfg["gd_n0_m3"], cfg["waviness"])
    road = json.loads(g.attrs["ride"])["road"]
    # The road holds no power outside its wavelength band: neither does the prediction.
    n_lo, n_hi = 1.0 / road["max_wavelength_m"], 1.0 / road["min_wavelength_m"]

    def in_road_band(freq):
        n = np.asarray(freq) / speed
        return ((n >= n_lo) & (n <= n_hi)).astype(float)

    # Band RMS from one Hann-windowed periodogram of the whole record. Not the raw
    # periodogram: pitch falls ~f^-6 above resonance and a rectangular window leaks the large
    # low-frequency content into the high bands (measured: 10-35x too much at 8-20 Hz on a
    # 30 s record). Not short Welch segments either: their resolution smears the wheelbase
    # notches across band edges (20 s segments: -13 % / +14 % bias in the 0.8 / 1 Hz bands
    # at 1 m/s over 20 seeds; whole record: within the seed scatter).
    sim_p = band_rms_from_signal(bands, pitch, fs, nperseg=pitch.size)
    sim_a = band_rms_from_signal(bands, acc, fs, nperseg=acc.size)
    lin_p = band_rms_from_function(
        bands, lambda f: pitch_psd(vehicle, spectrum, f, speed) * in_road_band(f)
    )
    lin_a = band_rms_from_function(
        bands, lambda f: pitch_acceleration_psd(vehicle, spectrum, f, speed) * in_road_band(f)
    )
    width = bands.upper_hz - bands.lower_hz
    conf = post["confidence"]
    # Degrees of freedom from the shape of the PSD within each band (not 2 B T: the
    # wheelbase notches and the resonance put the power on few lines), taken from the linear
    # model on a fine grid, and divided by the Hann window's variance inflation
    # xi = N sum(w^4) / sum(w^2)^2 (35/18 for Hann). Measured coverage of the resulting 90 %
    # intervals over 20 seeds at 1 m/s (no lift-off): 94 % of the bands.
    win = np.hanning(pitch.size)
    xi = pitch.size * np.sum(win**4) / np.sum(win**2) ** 2
    fine = np.linspace(bands.lower_hz[0], bands.upper_hz[-1], 20000)
    shape_p = pitch_psd(vehicle, spectrum, fine, speed) * in_road_band(fine)
    dof_p = band_dof(fine, shape_p, bands.lower_hz, bands.upper_hz, record_s) / xi
    dof_a = band_dof(fine, shape_p * fine**4, bands.lower_hz, bands.upper_hz, record_s) / xi
    ci_p = band_rms_confidence(sim_p, width, record_s, conf, dof=dof_p)
    ci_a = band_rms_confidence(sim_a, width, record_s, conf, dof=dof_a)
    nper = int(min(pitch.size, round(post["welch_segment_s"] * fs)))
    freq, psd = welch(pitch - pitch.mean(), fs=fs, nperseg=nper)
    sel = (freq >= bands.lower_hz[0]) & (freq <= bands.upper_hz[-1])
    freq, psd = freq[sel], psd[sel]
    share, longest, fmin = _liftoff(g.attrs)
    loads = static_axle_loads(vehicle)
    return RandomCase(
        key=key,
        vehicle=vehicle.name,
        speed_m_s=speed,
        seed=cfg["seed"],
        record_s=record_s,
        bands=bands,
        sim_pitch_rms_rad=sim_p,
        lin_pitch_rms_rad=lin_p,
        sim_acc_rms_rad_s2=sim_a,
        lin_acc_rms_rad_s2=lin_a,
        pitch_ci_lo=ci_p.lower,
        pitch_ci_hi=ci_p.upper,
        acc_ci_lo=ci_a.lower,
        acc_ci_hi=ci_a.upper,
        dof=ci_p.dof,
        required_record_s=record_length_for_rms_error_s(
            width, 0.10, conf, dof_per_s=dof_p / record_s
        ),
        psd_freq_hz=freq,
        sim_pitch_psd=psd,
        lin_pitch_psd=pitch_psd(vehicle, spectrum, freq, speed) * in_road_band(freq),
        share_off_ground=share,
        longest_flight_s=longest,
        min_force_ratio=fmin / np.array([loads.front_n, loads.rear_n]),
    )


def analyse_store(path, keys: list[str], campaign: dict) -> CampaignAnalysis:
    """Analyse the cases ``keys`` (in this order) of the results file ``path``.

    Parameters
    ----------
    path : path of ``results.h5``
    keys : list of str
        Case keys of the current campaign.
    campaign : dict
        The campaign's attributes (:meth:`sim.campaign.CampaignConfig.to_attrs`).
    """
    from porpoise.postproc.steady_state import settling_time_s

    post = campaign["postproc"]
    vehicles: dict[str, Vehicle] = {}
    rows: list[tuple[str, str, dict]] = []
    randoms: list[RandomCase] = []
    with h5py.File(path, "r") as f:
        for key in keys:
            if key not in f["cases"]:
                raise KeyError(f"case {key} is not in {path}; run the campaign first")
            g = f["cases"][key]
            cfg = json.loads(g.attrs["config"])
            vehicle = Vehicle.from_dict(cfg["vehicle"], source=f"case {key}")
            vehicles.setdefault(vehicle.name, vehicle)
            if cfg["kind"] == "harmonic":
                rows.append((key, vehicle.name, _harmonic_row(g, vehicle, cfg)))
            else:
                settle = settling_time_s(vehicle, 1.0)
                randoms.append(_random_case(key, g, vehicle, cfg, post, settle))
    harmonic = None
    if rows:

        def col(name):
            return np.array([r[2][name] for r in rows])

        harmonic = HarmonicTable(
            key=[r[0] for r in rows],
            vehicle=[r[1] for r in rows],
            **{
                name: col(name)
                for name in (
                    "speed_m_s",
                    "freq_hz",
                    "amplitude_m",
                    "sim_amplitude_rad",
                    "sim_phase_rad",
                    "sim_half_range_rad",
                    "steady",
                    "lin_amplitude_rad",
                    "lin_phase_rad",
                    "share_off_ground",
                    "longest_flight_s",
                    "min_force_ratio",
                    "lin_force_ratio",
                )
            },
        )
    return CampaignAnalysis(
        campaign=campaign,
        vehicles=vehicles,
        harmonic=harmonic,
        random=randoms,
        confidence=post["confidence"],
    )
