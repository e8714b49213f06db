"""What it means: amplitude fits, PSDs, third-octave RMS, lift-off, comparison, reports."""

# Steady-state sine fit at a known frequency with transient rejection (postproc.steady_state)
# and the one-line summary of a ride (postproc.ride_summary).
from .ride_summary import RideSummary, summarize_ride
from .steady_state import (
    SineFit,
    SteadyStateError,
    fit_steady_sine,
    settling_time_s,
    slowest_time_constant_s,
)

__all__ = [  # extends whatever the lines above this block export
    *globals().get("__all__", []),
    "RideSummary",
    "SineFit",
    "SteadyStateError",
    "fit_steady_sine",
    "settling_time_s",
    "slowest_time_constant_s",
    "summarize_ride",
]
