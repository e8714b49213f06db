"""Independent reference for the MuJoCo rides: the 2-DOF equations with unilateral tyres in scipy.

Same equations as :mod:`models.linear` written about the static equilibrium, but each tyre
force is clamped to compression (the wheel leaves the road instead of pulling)::

    F_i   = max(0, F_static,i + k_i (x_i - L_i) + c_i (x_i' - L_i'))
    L_1   = z + a phi,   L_2 = z - b phi
    m z''   = F_1 + F_2 - m g
    J phi'' = a F_1 - b F_2

Integration: ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-9, atol 1e-12) *piecewise*
between the kinks of the force law: a terminal event stops the integration whenever the
unclamped force of a tyre crosses zero, and it restarts there, so every segment has a smooth
right-hand side and the high-order method keeps its accuracy; the event times also give the
flights exactly. ``max_step_s`` (default 10 ms, a tenth of the 0.1 s scale of the fastest
mode and far below the shortest flight of interest) keeps the step from straddling road
discontinuities the events cannot see (e.g. the rear wheel reaching the start of a harmonic
road). Measured (base vehicle, 15 mm at 1.79 Hz, 12 m/s, 25 s): rtol 1e-10 / max_step 5 ms
and the defaults agree to 1e-9 in pitch amplitude and share of time off the ground; 1.7 s.
This is a code path independent of MuJoCo (no MJCF, no rollout, no fixed step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .linear import static_axle_loads
from .vehicle import GRAVITY_M_S2, Vehicle

__all__ = ["NonlinearRide", "simulate_nonlinear"]


@dataclass(frozen=True)
class NonlinearRide:
    """Reference ride sampled at the output rate (n samples) plus exact flight statistics.

    Attributes
    ----------
    t_s, bounce_m, pitch_rad, pitch_rate_rad_s, pitch_acc_rad_s2 : (n,) ndarray
        As :class:`sim.ride.RideResult` [s, m, rad, rad/s, rad/s^2].
    road_m, tyre_force_n : (n, 2) ndarray
        Road height under front/rear wheel [m], tyre force [N].
    in_contact : (n, 2) ndarray of bool
    share_off_ground : (2,) ndarray
        Share of time with zero tyre force over t >= ``stats_start_s``, from the event times.
    longest_flight_s : (2,) ndarray
        Longest flight in that window [s].
    stats_start_s : float
    final_state : (4,) ndarray
        (z [m], phi [rad], z' [m/s], phi' [rad/s]) at ``duration_s``, about the static
        equilibrium: where a continuing ride starts (``initial_state``).
    """

    t_s: np.ndarray
    bounce_m: np.ndarray
    pitch_rad: np.ndarray
    pitch_rate_rad_s: np.ndarray
    pitch_acc_rad_s2: np.ndarray
    road_m: np.ndarray
    tyre_force_n: np.ndarray
    in_contact: np.ndarray
    share_off_ground: np.ndarray
    longest_flight_s: np.ndarray
    stats_start_s: float
    final_state: np.ndarray


def simulate_nonlinear(
    vehicle: Vehicle,
    road,
    speed_m_s: float,
    duration_s: float,
    output_rate_hz: float = 200.0,
    stats_start_s: float = 0.0,
    rtol: float = 1e-9,
    max_step_s: float = 1e-2,
    gravity_m_s2: float = GRAVITY_M_S2,
    start_distance_m: float = 0.0,
    initial_state=None,
) -> NonlinearRide:
    """Ride of the unilateral 2-DOF model from static equilibrium over ``road`` at ``speed_m_s``.

    Parameters
    ----------
    vehicle : Vehicle
    road : roads.Road
        Anything with ``wheel_inputs(time_s, speed_m_s, wheelbase_m)``.
    speed_m_s, duration_s, output_rate_hz : float
        V [m/s], simulated time [s], output rate [Hz]; outputs at t = k / rate < duration_s.
    stats_start_s : float
        Start of the window of the flight statistics [s].
    rtol, max_step_s : float
        Integrator tolerance and largest step [s].
    gravity_m_s2 : float
    start_distance_m : float
        Distance of the front wheel along the road at t = 0 [m] (the rear is a + b behind).
    initial_state : (4,) array_like, optional
        (z, phi, z', phi') at t = 0 [m, rad, m/s, rad/s]; default at rest in the static
        equilibrium (0, 0, 0, 0), which sits on the road only where it is at height 0.
    """
    for name, value in (
        ("speed_m_s", speed_m_s),
        ("duration_s", duration_s),
        ("output_rate_hz", output_rate_hz),
        ("max_step_s", max_step_s),
    ):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} = {value!r} is out of range; allowed: finite and > 0")
    v = vehicle
    loads = static_axle_loads(v, gravity_m_s2)
    f_static = np.array([loads.front_n, loads.rear_n])
    k = np.array([v.k1, v.k2])
    c = np.array([v.c1, v.c2])
    arm = np.array([v.a, -v.b])
    wb = v.wheelbase_m
    t_shift = start_distance_m / speed_m_s

    last = [None, None]  # the road at the last time asked: the events ask at the step's end

    def raw_force(t, y):
        if last[0] != t:
            last[0], last[1] = t, road.wheel_inputs(np.atleast_1d(t) + t_shift, speed_m_s, wb)
        h, r = last[1]
        length = y[0] + arm * y[1]
        rate = y[2] + arm * y[3]
        return f_static + k * (h[0] - length) + c * (r[0] - rate)

    def rhs(t, y):
        f = np.maximum(raw_force(t, y), 0.0)
        return [y[2], y[3], (f[0] + f[1]) / v.m - gravity_m_s2, (v.a * f[0] - v.b * f[1]) / v.J]

    events = []
    for i in range(2):

        def ev(t, y, i=i):
            return raw_force(t, y)[i]

        ev.terminal = True
        events.append(ev)

    n_out = int(math.ceil(duration_s * output_rate_hz - 1e-9))
    t_out = np.arange(n_out) / output_rate_hz
    y_out = np.empty((n_out, 4))
    t0 = 0.0
    y0 = np.zeros(4) if initial_state is None else np.array(initial_state, dtype=float)
    if y0.shape != (4,) or not np.all(np.isfinite(y0)):
        raise ValueError(
            f"initial_state = {initial_state!r} is not allowed; allowed: 4 finite numbers "
            "(z [m], phi [rad], z' [m/s], phi' [rad/s])"
        )
    flights: list[list[float]] = [[], []]  # alternating lift-off / landing times per tyre
    off = raw_force(0.0, y0) <= 0.0
    for i in range(2):
        if off[i]:
            flights[i].append(0.0)
    from scipy.integrate import solve_ivp

    while t0 < duration_s:
        sol = solve_ivp(
            rhs,
            (t0, duration_s),
            y0,
            method="DOP853",
            rtol=rtol,
            atol=1e-12,
            max_step=max_step_s,
            events=events,
            dense_output=True,
        )
        if sol.status == -1:
            raise RuntimeError(
                f"reference integration failed at t = {sol.t[-1]:.6g} s: {sol.message}"
            )
        t1 = sol.t[-1]
        sel = (t_out >= t0) & (t_out <= t1)
        if sel.any():
            y_out[sel] = sol.sol(t_out[sel]).T
        if sol.status == 1:  # a tyre force crossed zero: record and step past the kink
            for i in range(2):
                if sol.t_events[i].size:
                    flights[i].append(float(sol.t_events[i][-1]))
            # Restart a hair after the event so the same root is not found again.
            y0 = sol.y[:, -1] + 1e-9 * np.asarray(rhs(t1, sol.y[:, -1]))
            t0 = t1 + 1e-9
        else:
            t0, y0 = t1, sol.y[:, -1]
    share = np.zeros(2)
    longest = np.zeros(2)
    span = duration_s - stats_start_s
    for i in range(2):
        times = flights[i] + ([duration_s] if len(flights[i]) % 2 else [])
        for lo, hi in zip(times[0::2], times[1::2], strict=True):
            lo, hi = max(lo, stats_start_s), min(hi, duration_s)
            if hi > lo:
                share[i] += (hi - lo) / span
                longest[i] = max(longest[i], hi - lo)
    forces = np.array([np.maximum(raw_force(t, y), 0.0) for t, y in zip(t_out, y_out, strict=True)])
    road_m, _ = road.wheel_inputs(t_out + t_shift, speed_m_s, wb)
    return NonlinearRide(
        t_s=t_out,
        bounce_m=y_out[:, 0],
        pitch_rad=y_out[:, 1],
        pitch_rate_rad_s=y_out[:, 3],
        pitch_acc_rad_s2=(v.a * forces[:, 0] - v.b * forces[:, 1]) / v.J,
        road_m=np.asarray(road_m, dtype=float),
        tyre_force_n=forces,
        in_contact=forces > 0.0,
        share_off_ground=share,
        longest_flight_s=longest,
        stats_start_s=float(stats_start_s),
        final_state=np.array(y0, dtype=float),
    )
