"""Stop a harmonic ride when its steady response is measured: the rule and its check.

A harmonic ride from rest carries a free transient; a fixed duration has to be long enough
for the slowest vehicle at the slowest input, and is mostly wasted elsewhere. With
:class:`SteadyStop` the ride ends at the first check time t_k = settle_s + k W (k >= 2, W a
whole number of input periods, at least :data:`MIN_WINDOW_S` and :data:`MIN_PERIODS`
periods) at which the last two windows [t_{k-2}, t_{k-1}] and [t_{k-1}, t_k] give the same
fundamental of pitch and of bounce: |C_k - C_{k-1}| <= rtol |C_k| for the complex amplitude
C (amplitude and phase at once), fitted by least squares on 1, cos, sin of f, 2f and 3f (the
harmonics of a response with lift-off do not leak into the fundamental, whatever the
window's phase), or at the configured duration, whichever comes first.

What the rule does not stop: a response that is not periodic at the input frequency never
agrees (it runs to its full duration), and a frequency sweep's case is never given a rule
(its successor starts from its final state: its length is part of the sweep). The rule
depends on the ride's own record only, so where a ride stops does not depend on the rides
it is batched with. :class:`StopRecord` says what happened (stored with the case).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["MIN_PERIODS", "MIN_WINDOW_S", "SteadyStop", "StopRecord"]

#: Shortest check window [s] and periods: long enough for a least-squares fit of three
#: harmonics at the output rate, short against the transients it measures.
MIN_WINDOW_S = 1.0
MIN_PERIODS = 2
_HARMONICS = 3


@dataclass(frozen=True)
class StopRecord:
    """How a ride ended.

    Attributes
    ----------
    rule : str
        ``"steady"`` (stopped by :class:`SteadyStop`), or ``"duration"`` (ran to its
        configured duration: no rule, or never converged).
    stopped_s : float
        Time the ride ended [s].
    error : float
        The last check's relative change of the fundamental, max over pitch and bounce
        (NaN if no check ran: no rule, or the duration came before the second window).
    rtol : float
        The rule's tolerance (NaN without a rule).
    window_s : float
        The rule's window W [s] (NaN without a rule).
    """

    rule: str
    stopped_s: float
    error: float
    rtol: float
    window_s: float

    def to_attrs(self) -> dict:
        return {
            "rule": self.rule,
            "stopped_s": float(self.stopped_s),
            "error": None if math.isnan(self.error) else float(self.error),
            "rtol": None if math.isnan(self.rtol) else float(self.rtol),
            "window_s": None if math.isnan(self.window_s) else float(self.window_s),
        }


@dataclass(frozen=True)
class SteadyStop:
    """The steady-state stopping rule of one harmonic ride.

    Parameters
    ----------
    frequency_hz : float
        The input frequency f [Hz], > 0.
    settle_s : float
        Time [s] >= 0 before which nothing is checked (the first window starts here).
    rtol : float
        Relative agreement of consecutive windows' fundamentals, > 0 (default 1e-4).
    """

    frequency_hz: float
    settle_s: float
    rtol: float = 1e-4

    def __post_init__(self):
        for name, low in (("frequency_hz", 0.0), ("rtol", 0.0)):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > low):
                raise ValueError(f"{name} = {value!r} is out of range; allowed: finite and > 0")
        if not (math.isfinite(self.settle_s) and self.settle_s >= 0.0):
            raise ValueError(f"settle_s = {self.settle_s!r} is out of range; allowed: >= 0")

    @property
    def window_s(self) -> float:
        """W [s]: the fewest whole periods that last MIN_WINDOW_S and MIN_PERIODS periods."""
        period = 1.0 / self.frequency_hz
        return max(MIN_PERIODS, math.ceil(MIN_WINDOW_S / period - 1e-9)) * period

    def check_samples(self, output_rate_hz: float, n_output: int) -> np.ndarray:
        """Output sample indices of the check times t_2, t_3, ... (t_k rounded up to the
        output grid, so that a ride ending there holds at least the 2 windows, i.e. at least
        2 MIN_PERIODS whole periods after settle_s, as the steady-state fit of the analysis
        needs) that fall inside a record of ``n_output`` samples."""
        k = np.arange(2, 2 + max(0, int(n_output / (self.window_s * output_rate_hz)) + 1))
        t_k = (self.settle_s + k * self.window_s) * output_rate_hz
        samples = np.ceil(t_k - 1e-9).astype(int)
        return samples[samples < n_output]

    def change(self, t_s: np.ndarray, series: list[np.ndarray], sample: int, rate: float):
        """Relative change of the fundamental between the two windows that end at output
        sample ``sample`` (exclusive), max over ``series``; ``t_s`` the output times."""
        w = int(round(self.window_s * rate))
        a, b, c = sample - 2 * w, sample - w, sample
        if a < 0:
            return math.inf
        worst = 0.0
        for y in series:
            first = _fundamental(t_s[a:b], y[a:b], self.frequency_hz)
            second = _fundamental(t_s[b:c], y[b:c], self.frequency_hz)
            scale = abs(second)
            if scale == 0.0:
                worst = max(worst, 0.0 if first == 0.0 else math.inf)
            else:
                worst = max(worst, abs(second - first) / scale)
        return worst

    def to_attrs(self) -> dict:
        return {
            "rule": "steady",
            "frequency_hz": float(self.frequency_hz),
            "settle_s": float(self.settle_s),
            "rtol": float(self.rtol),
        }


def _fundamental(t_s: np.ndarray, y: np.ndarray, f_hz: float) -> complex:
    """Complex amplitude of the fundamental, y ~ Re(C exp(j w t)) + harmonics + mean."""
    w = 2.0 * math.pi * f_hz
    cols = [np.ones_like(t_s)]
    for h in range(1, _HARMONICS + 1):
        cols += [np.cos(h * w * t_s), np.sin(h * w * t_s)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), y, rcond=None)
    return complex(coef[1], -coef[2])
