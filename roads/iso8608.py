"""Road roughness spectra: the paper's eq. (6) form and ISO 8608 classes, and their conversions.

Two ways of writing the same one-sided displacement PSD of a road profile h(s):

* the paper's (eq. 6), in angular spatial frequency Omega [rad/m]::

      G_d(Omega) = G_d(Omega0) * (Omega0 / Omega)**w,  Omega0 = 1 rad/m,
      G_d(Omega0) = 155 cm^3 = 1.55e-4 m^3 (units m^2 / (rad/m)),  w = 2;

* ISO 8608's, in spatial frequency n [cycles/m]::

      G_d(n) = G_d(n0) * (n / n0)**(-w),  n0 = 0.1 cycles/m,  units m^2 / (cycles/m) = m^3.

The same variance lies under both: G(n) dn = G(Omega) dOmega with Omega = 2 pi n, so
``G_n(n) = 2 pi G_Omega(2 pi n)`` and, for the power law,
``G_n(n0) = 2 pi G_d(Omega0) (Omega0 / (2 pi n0))**w`` (:func:`omega_form_to_iso`). For the
paper's road (1.55e-4 m^3, w = 2) that is G_d(n0) = 2.467e-3 m^3: ISO class E (2.048e-3 to
8.192e-3 m^3, :meth:`RoadSpectrum.iso_class`).

Driving at constant speed V turns distance into time, s = V t, so the temporal frequency is
f = V n [Hz] (and w_t = V Omega [rad/s]). Conserving variance, G_f(f) df = G_n(n) dn with
df = V dn::

      G_f(f) = G_n(f / V) / V       [m^2/Hz]

This is the conversion eq. (6) leaves implicit; :meth:`RoadSpectrum.temporal_psd_m2_hz` does it.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "ISO_N0_CYCLES_M",
    "PAPER_GD0_M3",
    "PAPER_OMEGA0_RAD_M",
    "IsoClass",
    "RoadSpectrum",
    "iso_to_omega_form",
    "omega_form_to_iso",
]

PAPER_OMEGA0_RAD_M = 1.0
PAPER_GD0_M3 = 1.55e-4  # 155 cm^3, the paper's road roughness index
ISO_N0_CYCLES_M = 0.1


class IsoClass(enum.Enum):
    """ISO 8608 road classes by the geometric mean G_d(n0) of their range [m^3], w = 2."""

    A = 16e-6
    B = 64e-6
    C = 256e-6
    D = 1024e-6
    E = 4096e-6
    F = 16384e-6
    G = 65536e-6
    H = 262144e-6

    @property
    def gd_n0_m3(self) -> float:
        return self.value


def omega_form_to_iso(gd_omega0_m3: float, waviness: float, omega0_rad_m: float = 1.0) -> float:
    """G_d(n0) [m^3] of ISO 8608 for the paper's G_d(Omega0) [m^3] and waviness w.

    G_n(n0) = 2 pi G_Omega(2 pi n0) = 2 pi G_d(Omega0) (Omega0 / (2 pi n0))**w.
    """
    ratio = omega0_rad_m / (2.0 * math.pi * ISO_N0_CYCLES_M)
    return 2.0 * math.pi * gd_omega0_m3 * ratio**waviness


def iso_to_omega_form(gd_n0_m3: float, waviness: float, omega0_rad_m: float = 1.0) -> float:
    """Inverse of :func:`omega_form_to_iso`: the paper's G_d(Omega0) [m^3] from ISO G_d(n0)."""
    return gd_n0_m3 / (2.0 * math.pi) * (2.0 * math.pi * ISO_N0_CYCLES_M / omega0_rad_m) ** waviness


@dataclass(frozen=True)
class RoadSpectrum:
    """A power-law road PSD, stored in ISO 8608 form.

    Parameters
    ----------
    gd_n0_m3 : float
        G_d(n0) at n0 = 0.1 cycles/m [m^3], > 0.
    waviness : float
        Exponent w, > 0 (2 for the paper and ISO 8608).
    """

    gd_n0_m3: float
    waviness: float = 2.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.gd_n0_m3) and self.gd_n0_m3 > 0.0):
            raise ValueError(f"gd_n0_m3 = {self.gd_n0_m3!r} is out of range; allowed: > 0 m^3")
        if not (math.isfinite(self.waviness) and self.waviness > 0.0):
            raise ValueError(f"waviness = {self.waviness!r} is out of range; allowed: > 0")

    @classmethod
    def paper(cls) -> RoadSpectrum:
        """The paper's random road: G_d(Omega0 = 1 rad/m) = 1.55e-4 m^3, w = 2."""
        return cls.from_omega_form(PAPER_GD0_M3, 2.0)

    @classmethod
    def from_omega_form(cls, gd_omega0_m3: float, waviness: float = 2.0) -> RoadSpectrum:
        """From the paper's G_d(Omega0) [m^3] at Omega0 = 1 rad/m."""
        return cls(omega_form_to_iso(gd_omega0_m3, waviness), waviness)

    @classmethod
    def iso(cls, road_class: IsoClass | str) -> RoadSpectrum:
        """An ISO 8608 class A-H (geometric mean of the class), w = 2."""
        c = road_class if isinstance(road_class, IsoClass) else _iso_class(road_class)
        return cls(c.gd_n0_m3, 2.0)

    @property
    def gd_omega0_m3(self) -> float:
        """The paper's G_d(Omega0) at Omega0 = 1 rad/m [m^3]."""
        return iso_to_omega_form(self.gd_n0_m3, self.waviness)

    def spatial_psd_m3(self, n_cycles_m):
        """One-sided G_d(n) [m^2/(cycles/m) = m^3] at spatial frequency n [cycles/m] > 0."""
        n = np.asarray(n_cycles_m, dtype=float)
        if np.any(n <= 0.0):
            raise ValueError("n_cycles_m must be > 0 cycles/m (the power law diverges at 0)")
        return self.gd_n0_m3 * (n / ISO_N0_CYCLES_M) ** (-self.waviness)

    def angular_spatial_psd_m3(self, omega_rad_m):
        """One-sided G_d(Omega) [m^2/(rad/m)] at Omega [rad/m] > 0, the form of eq. (6)."""
        omega = np.asarray(omega_rad_m, dtype=float)
        return self.spatial_psd_m3(omega / (2.0 * np.pi)) / (2.0 * np.pi)

    def temporal_psd_m2_hz(self, freq_hz, speed_m_s):
        """One-sided PSD of road height seen by a wheel at speed V [m^2/Hz]: G_n(f/V)/V."""
        f = np.asarray(freq_hz, dtype=float)
        v = np.asarray(speed_m_s, dtype=float)
        if np.any(v <= 0.0):
            raise ValueError("speed_m_s must be > 0 m/s")
        return self.spatial_psd_m3(f / v) / v

    def iso_class(self) -> IsoClass:
        """The ISO 8608 class whose range (a factor 2 either side of its mean) holds G_d(n0)."""
        best = min(IsoClass, key=lambda c: abs(math.log(self.gd_n0_m3 / c.gd_n0_m3)))
        return best


def _iso_class(name: str) -> IsoClass:
    try:
        return IsoClass[name.strip().upper()]
    except KeyError:
        raise ValueError(
            f"road class = {name!r} is unknown; allowed: ISO 8608 classes A, B, C, D, E, F, G, H"
        ) from None
