"""Harmonic road h(s) = A sin(2 pi s / lambda), the paper's section-4 input (A = 15 mm)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .base import Road

__all__ = ["DEFAULT_AMPLITUDE_M", "HarmonicRoad"]

DEFAULT_AMPLITUDE_M = 0.015


@dataclass(frozen=True)
class HarmonicRoad(Road):
    """A sine road of amplitude ``amplitude_m`` [m] and wavelength ``wavelength_m`` [m].

    h(s) = A sin(2 pi (s - s0) / lambda + phase) for s >= s0 = ``start_m`` and 0 before it (a
    flat run-in, so a wheel that has not reached the start sees a flat road: the rear wheel
    starts (a+b) behind the front one). The defaults (s0 = 0, phase 0) make
    x1(t) = A sin(w t), x2(t) = x1(t - (a+b)/V).
    """

    wavelength_m: float
    amplitude_m: float = DEFAULT_AMPLITUDE_M
    start_m: float = 0.0
    phase_rad: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.wavelength_m) and self.wavelength_m > 0.0):
            raise ValueError(
                f"wavelength_m = {self.wavelength_m!r} is out of range; allowed: > 0 m"
            )
        if not (math.isfinite(self.amplitude_m) and self.amplitude_m >= 0.0):
            raise ValueError(f"amplitude_m = {self.amplitude_m!r} is out of range; allowed: >= 0 m")
        if not math.isfinite(self.start_m):
            raise ValueError(f"start_m = {self.start_m!r} is out of range; allowed: finite")
        if not math.isfinite(self.phase_rad):
            raise ValueError(f"phase_rad = {self.phase_rad!r} is out of range; allowed: finite")

    @classmethod
    def from_frequency(
        cls, freq_hz: float, speed_m_s: float, amplitude_m: float = DEFAULT_AMPLITUDE_M
    ) -> HarmonicRoad:
        """The road that excites ``freq_hz`` [Hz] at ``speed_m_s`` [m/s]: lambda = V / f."""
        if not (math.isfinite(freq_hz) and freq_hz > 0.0):
            raise ValueError(f"freq_hz = {freq_hz!r} is out of range; allowed: > 0 Hz")
        if not (math.isfinite(speed_m_s) and speed_m_s > 0.0):
            raise ValueError(f"speed_m_s = {speed_m_s!r} is out of range; allowed: > 0 m/s")
        return cls(wavelength_m=speed_m_s / freq_hz, amplitude_m=amplitude_m)

    def input_frequency_hz(self, speed_m_s: float) -> float:
        """Temporal frequency V / lambda [Hz] a wheel sees at speed V."""
        return speed_m_s / self.wavelength_m

    def phase_at(self, distance_m: float) -> float:
        """Phase 2 pi (s - s0) / lambda + phase [rad] at distance s, wrapped to [0, 2 pi)."""
        k = 2.0 * math.pi / self.wavelength_m
        return float((k * (distance_m - self.start_m) + self.phase_rad) % (2.0 * math.pi))

    def _phase(self, distance_m):
        s = np.asarray(distance_m, dtype=float)
        k = 2.0 * np.pi / self.wavelength_m
        return s, k, k * (s - self.start_m) + self.phase_rad

    def height_m(self, distance_m):
        s, _, arg = self._phase(distance_m)
        return np.where(s >= self.start_m, self.amplitude_m * np.sin(arg), 0.0)

    def slope(self, distance_m):
        s, k, arg = self._phase(distance_m)
        return np.where(s >= self.start_m, self.amplitude_m * k * np.cos(arg), 0.0)

    def height_and_slope(self, distance_m):
        s, k, arg = self._phase(distance_m)
        on = s >= self.start_m
        return (
            np.where(on, self.amplitude_m * np.sin(arg), 0.0),
            np.where(on, self.amplitude_m * k * np.cos(arg), 0.0),
        )

    def height_bound_m(self) -> float:
        """|h| <= amplitude everywhere (0 before ``start_m``)."""
        return float(self.amplitude_m)

    def to_attrs(self) -> dict:
        return {
            "kind": "harmonic",
            "wavelength_m": self.wavelength_m,
            "amplitude_m": self.amplitude_m,
            "start_m": self.start_m,
            "phase_rad": self.phase_rad,
        }
