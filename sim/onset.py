"""The simulated onset of tyre lift-off: bisection on the road amplitude, ride by ride.

For each (vehicle, speed, frequency, start) an :class:`OnsetSearch` looks for the smallest
harmonic road amplitude at which a tyre leaves the road in the steady state (share of time
off the ground after the settle time above :data:`LIFTED_SHARE`). It starts from a bracket
around the linear model's critical amplitude A_crit(f, V) (the amplitude at which a tyre's
dynamic force reaches its static load, :func:`porpoise.models.critical_amplitude_m`),
[A_crit / 1.5, 1.4 A_crit], checks both ends by riding them (moving an end by a factor of 2
while it is on the wrong side, within the campaign's limits), then halves the bracket
geometrically ``steps`` times. The result is an interval [lo, hi] with lo not lifted and hi
lifted, hi / lo = 2.1^(2^-steps) from the first bracket (1.2 % after 6 halvings).

Every ride is an ordinary harmonic :class:`~porpoise.sim.Case` (its amplitude in its key), so
the searches are resumable: :meth:`OnsetSearch.advance` replays the outcomes of the rides
already stored and asks for the next one. The bisection of one search is sequential; the
searches run in parallel (:func:`porpoise.sim.run_campaign`).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

from porpoise.models import Vehicle, critical_amplitude_m

#: The first bracket is [A_crit / 1.5, 1.4 A_crit], asymmetric so that A_crit itself is not a
#: point of the geometric bisection grid (where a force just touches zero, the lift-off count
#: is a knife edge); each end on the wrong side moves by a factor of 2. Tight, to spare rides
#: of wild flight far above the onset.
ONSET_BRACKET = (1.5, 1.4)

__all__ = [
    "LIFTED_SHARE",
    "ONSET_BRACKET",
    "OnsetResult",
    "OnsetSearch",
    "OnsetSpec",
    "OnsetStatus",
]

#: A ride counts as lifted when a tyre was off the ground for more than this share of the
#: steady window (one step in 10^4 is numerical noise at a contact-threshold crossing).
LIFTED_SHARE = 1e-4


class OnsetStatus(enum.Enum):
    """How a search ended."""

    #: lo did not lift, hi did: the onset is in [lo, hi].
    FOUND = "found"
    #: Even the campaign's smallest amplitude lifted: the onset is below it.
    BELOW_RANGE = "below_range"
    #: Even the campaign's largest amplitude did not lift: the onset is above it.
    ABOVE_RANGE = "above_range"


@dataclass(frozen=True)
class OnsetSpec:
    """The ``[onset]`` table of a campaign: searched frequencies, starts and the bracket.

    The searches ride the campaign's one ``mode``: a campaign with ``models`` or
    ``[ablation]`` refuses an ``[onset]`` table (a campaign per model instead).

    Attributes
    ----------
    frequencies_hz : tuple of float
    starts : tuple of porpoise.roads.Start
    ramp_s : float
        Ramp duration [s] of ramped starts.
    amplitude_min_m, amplitude_max_m : float
        Limits of the search [m], 0 < min < max.
    steps : int
        Geometric halvings of the bracket after both ends are checked, >= 1.
    steady_s, settle_s : float
        Record after the transient [s]; settle 0 = automatic as for harmonic cases.
    """

    frequencies_hz: tuple[float, ...]
    starts: tuple = ()
    ramp_s: float = 20.0
    amplitude_min_m: float = 1e-3
    amplitude_max_m: float = 0.1
    steps: int = 6
    steady_s: float = 10.0
    settle_s: float = 0.0


@dataclass(frozen=True)
class OnsetResult:
    """Where one search ended: the onset lies in [lo_m, hi_m] (see :class:`OnsetStatus`)."""

    vehicle: str
    speed_m_s: float
    freq_hz: float
    start: object
    status: OnsetStatus
    lo_m: float
    hi_m: float
    linear_m: float
    rides: int

    @property
    def estimate_m(self) -> float:
        """Geometric middle of the interval [m] (nan for out-of-range searches)."""
        if self.status is not OnsetStatus.FOUND:
            return math.nan
        return math.sqrt(self.lo_m * self.hi_m)


@dataclass
class OnsetSearch:
    """The bisection of one (vehicle, speed, frequency, start); see the module docstring.

    Parameters
    ----------
    vehicle : Vehicle
    speed_m_s, freq_hz : float
    start : porpoise.roads.Start
    spec : OnsetSpec
    make_case : callable(amplitude_m) -> Case
        The ride at an amplitude (the campaign builds it: time step, settle, start, ...).
    """

    vehicle: Vehicle
    speed_m_s: float
    freq_hz: float
    start: object
    spec: OnsetSpec
    make_case: object = field(repr=False)
    lo_m: float = field(init=False)
    hi_m: float = field(init=False)
    linear_m: float = field(init=False)
    # Known outcomes, amplitude -> lifted; halvings done; how the search ended.
    outcomes: dict = field(init=False, default_factory=dict)
    halvings: int = field(init=False, default=0)
    _status: OnsetStatus | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        s = self.spec
        self.linear_m = float(critical_amplitude_m(self.vehicle, self.freq_hz, self.speed_m_s))
        guess = min(max(self.linear_m, s.amplitude_min_m), s.amplitude_max_m)
        self.lo_m = max(s.amplitude_min_m, guess / ONSET_BRACKET[0])
        self.hi_m = min(s.amplitude_max_m, max(guess * ONSET_BRACKET[1], self.lo_m * 2.0))

    def _next_amplitude(self) -> float | None:
        """The amplitude to ride next, or None when the search is over."""
        s = self.spec
        if self._status is not None:
            return None
        for a in (self.lo_m, self.hi_m):
            if a not in self.outcomes:
                return a
        if self.outcomes[self.lo_m]:  # the low end lifted: move the bracket down
            if self.lo_m <= s.amplitude_min_m:
                self._status = OnsetStatus.BELOW_RANGE
                return None
            self.hi_m, self.lo_m = self.lo_m, max(s.amplitude_min_m, self.lo_m / 2.0)
            return self._next_amplitude()
        if not self.outcomes[self.hi_m]:  # the high end did not lift: move it up
            if self.hi_m >= s.amplitude_max_m:
                self._status = OnsetStatus.ABOVE_RANGE
                return None
            self.lo_m, self.hi_m = self.hi_m, min(s.amplitude_max_m, self.hi_m * 2.0)
            return self._next_amplitude()
        if self.halvings >= s.steps:
            self._status = OnsetStatus.FOUND
            return None
        mid = math.sqrt(self.lo_m * self.hi_m)
        if mid not in self.outcomes:
            return mid
        if self.outcomes[mid]:
            self.hi_m = mid
        else:
            self.lo_m = mid
        self.halvings += 1
        return self._next_amplitude()

    def advance(self, lifted_of) -> object | None:
        """The next case to ride, after replaying every outcome ``lifted_of`` already knows.

        Parameters
        ----------
        lifted_of : callable(Case) -> bool or None
            Whether a stored ride lifted off in its steady window (None: not ridden yet).
        """
        while (amp := self._next_amplitude()) is not None:
            case = self.make_case(amp)
            lifted = lifted_of(case)
            if lifted is None:
                return case
            self.outcomes[amp] = bool(lifted)
        return None

    def record(self, amplitude_m: float, lifted: bool) -> None:
        """The outcome of the ride at ``amplitude_m``."""
        self.outcomes[amplitude_m] = bool(lifted)

    def cases(self) -> list:
        """The cases ridden so far, in amplitude order."""
        return [self.make_case(a) for a in sorted(self.outcomes)]

    def result(self) -> OnsetResult:
        """Where the search ended (call when :meth:`advance` returned None)."""
        if self._status is None:
            raise RuntimeError("onset search not finished: call advance() until it returns None")
        lo, hi = self.lo_m, self.hi_m
        if self._status is OnsetStatus.BELOW_RANGE:
            lo, hi = 0.0, self.spec.amplitude_min_m
        elif self._status is OnsetStatus.ABOVE_RANGE:
            lo, hi = self.spec.amplitude_max_m, math.inf
        return OnsetResult(
            vehicle=self.vehicle.name,
            speed_m_s=self.speed_m_s,
            freq_hz=self.freq_hz,
            start=self.start,
            status=self._status,
            lo_m=lo,
            hi_m=hi,
            linear_m=self.linear_m,
            rides=len(self.outcomes),
        )
