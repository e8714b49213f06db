"""The linear 2-DOF model against closed forms and against a time-domain integration."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from porpoise.models import Axle, Vehicle, load_vehicle
from porpoise.models.linear import (
    axle_transfer_functions,
    bounce_transmittance,
    modes,
    static_limit,
    transmittance,
    tyre_force_transmittance,
    wheelbase_zero_frequencies_hz,
)

BUNDLED = ["base", "v1", "v2", "v3", "v4", "v5"]


def symmetric_vehicle() -> Vehicle:
    """Tiny inline vehicle with a = b, k1 = k2, c1 = c2: bounce and pitch decouple."""
    axle = Axle(distance_m=1.5, tyre_stiffness_n_m=1.0e6, tyre_damping_n_s_m=1.0e4)
    return Vehicle("sym", "symmetric test vehicle", 10000.0, 30000.0, front=axle, rear=axle)


@pytest.mark.parametrize("name", BUNDLED)
def test_natural_frequencies_closed_form(name):
    # det(K - lam M) = 0 with M = diag(m, J) is the quadratic
    # m J lam^2 - (m k22 + J k11) lam + (k11 k22 - k12^2) = 0, lam = w^2.
    v = load_vehicle(name)
    k11 = v.k1 + v.k2
    k12 = v.k1 * v.a - v.k2 * v.b
    k22 = v.k1 * v.a**2 + v.k2 * v.b**2
    qa, qb, qc = v.m * v.J, -(v.m * k22 + v.J * k11), k11 * k22 - k12**2
    disc = np.sqrt(qb * qb - 4.0 * qa * qc)
    lam = np.array([(-qb - disc) / (2.0 * qa), (-qb + disc) / (2.0 * qa)])
    expected_hz = np.sqrt(lam) / (2.0 * np.pi)
    got = modes(v)
    # eigh and the quadratic formula differ by round-off only (well-separated roots).
    np.testing.assert_allclose(got.freq_hz, expected_hz, rtol=1e-10)
    # Mode shapes solve (K - w^2 M) x = 0.
    K = np.array([[k11, k12], [k12, k22]])
    M = np.diag([v.m, v.J])
    for i in range(2):
        x = got.shapes[:, i]
        residual = (K - lam[i] * M) @ x
        assert np.linalg.norm(residual) <= 1e-9 * np.linalg.norm(K @ x)


def test_base_pitch_mode_and_resonance():
    v = load_vehicle("base")
    f_pitch = modes(v).frequency_of("pitch")
    assert f_pitch == pytest.approx(1.7945, abs=1e-4)

    # Peak of |T| over frequency and speed: the damped resonance lies a little below the
    # undamped pitch mode and near the paper's 1.7 Hz (1.77-1.79 Hz for Tab. 1's numbers).
    def peak_at(speed):
        res = minimize_scalar(
            lambda f: -abs(transmittance(v, f, speed)),
            bounds=(1.5, 2.1),
            method="bounded",
            options={"xatol": 1e-7},
        )
        return -res.fun, res.x

    _, f_res = max(peak_at(speed) for speed in np.linspace(5.0, 20.0, 61))
    assert 1.77 < f_res < min(1.79, f_pitch)
    assert f_res == pytest.approx(1.7885, abs=5e-4)


@pytest.mark.parametrize("speed_m_s", [1.0, 5.0, 15.0])
def test_static_limit_at_low_frequency(speed_m_s):
    # T = (1 - e^{-jw(a+b)/V})/(a+b) * (1 + O(w c/k) + O(w^2/wn^2)): the relative error falls
    # at least linearly with f, and is below 1e-5 at 1 mHz for these vehicles.
    v = load_vehicle("base")
    err = [
        abs(transmittance(v, f, speed_m_s) / static_limit(v, f, speed_m_s) - 1.0)
        for f in (1e-2, 1e-3, 1e-4)
    ]
    assert err[2] < err[1] < err[0] and err[1] < 1e-5
    assert err[1] < 0.2 * err[0] and err[2] < 0.2 * err[1]


def test_sign_convention_static_inputs():
    # A static rise h of the front road only: the body rests on the chord through the two
    # contact points, nose-up pitch h/(a+b) and bounce h b/(a+b) (up), exactly.
    v = load_vehicle("base")
    tf = axle_transfer_functions(v, 0.0)
    L = v.wheelbase_m
    assert tf["pitch_x1"] == pytest.approx(1.0 / L, rel=1e-12)
    assert tf["pitch_x2"] == pytest.approx(-1.0 / L, rel=1e-12)
    assert tf["bounce_x1"] == pytest.approx(v.b / L, rel=1e-12)
    assert tf["bounce_x2"] == pytest.approx(v.a / L, rel=1e-12)
    # At low frequency the body rests on the chord between the contact points, whatever the
    # delay: z = (b x1 + a x2)/(a+b) up, so bounce -> (b + a e^{-jw(a+b)/V})/(a+b); the
    # tyres carry no dynamic force (error O(w c/k) ~ 1e-7 at 1 uHz).
    f, speed = 1e-6, 5.0
    delay = np.exp(-2j * np.pi * f * L / speed)
    assert bounce_transmittance(v, f, speed) == pytest.approx((v.b + v.a * delay) / L, rel=1e-9)
    f1, f2 = tyre_force_transmittance(v, f, speed)
    assert abs(f1) < 1e-6 * v.k1 and abs(f2) < 1e-6 * v.k2


def test_wheelbase_zeros():
    speed = 7.0
    base = load_vehicle("base")
    f0 = wheelbase_zero_frequencies_hz(base, speed, 10.0)
    np.testing.assert_allclose(f0, speed / base.wheelbase_m * np.arange(1, len(f0) + 1))
    assert f0[-1] <= 10.0 < f0[-1] + speed / base.wheelbase_m
    # There the rear input equals the front input, so T = T_x1 + T_x2 (delay factor = 1 up
    # to the round-off of the phase 2 pi n).
    tf = axle_transfer_functions(base, f0)
    np.testing.assert_allclose(
        transmittance(base, f0, speed), tf["pitch_x1"] + tf["pitch_x2"], rtol=1e-12
    )
    # ... and for a symmetric vehicle (s = 0, c1 a = c2 b) pitch is not excited at all.
    sym = symmetric_vehicle()
    fz = wheelbase_zero_frequencies_hz(sym, speed, 10.0)
    peak = np.abs(transmittance(sym, np.linspace(0.1, 10.0, 500), speed)).max()
    assert np.all(np.abs(transmittance(sym, fz, speed)) < 1e-12 * peak)


def _simulate_pitch_and_bounce(v: Vehicle, freq_hz: float, speed_m_s: float):
    """Integrate the equations of motion under x1 = sin(wt), x2 = x1(t - (a+b)/V).

    Written out again from Lagrange's equations, independent of models.linear:
    m z'' = -F1 - F2, J phi'' = -a F1 + b F2, F1 = k1 (z + a phi - x1) + c1 (...)'.
    Returns the complex steady-state amplitudes of phi and z per metre of input, by a least
    squares fit of p sin(wt) + q cos(wt) (so response = p + j q) after the transient.
    """
    w = 2.0 * np.pi * freq_hz
    dt = v.wheelbase_m / speed_m_s

    def rhs(t, y):
        z, phi, zd, phid = y
        x1, x1d = np.sin(w * t), w * np.cos(w * t)
        x2, x2d = np.sin(w * (t - dt)), w * np.cos(w * (t - dt))
        f1 = v.k1 * (z + v.a * phi - x1) + v.c1 * (zd + v.a * phid - x1d)
        f2 = v.k2 * (z - v.b * phi - x2) + v.c2 * (zd - v.b * phid - x2d)
        return [zd, phid, (-f1 - f2) / v.m, (-v.a * f1 + v.b * f2) / v.J]

    # The slowest mode (pitch, zeta ~ 0.06 at 11 rad/s) decays by e^{-0.65 t}: after 22 s the
    # start-up transient is < 1e-6 of the response, far below the 1e-3 being checked.
    t_fit = np.linspace(22.0, 26.0, 801)
    sol = solve_ivp(
        rhs, (0.0, t_fit[-1]), [0.0] * 4, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=t_fit
    )
    assert sol.success
    basis = np.column_stack([np.sin(w * t_fit), np.cos(w * t_fit)])
    (p_phi, q_phi), *_ = np.linalg.lstsq(basis, sol.y[1], rcond=None)
    (p_z, q_z), *_ = np.linalg.lstsq(basis, sol.y[0], rcond=None)
    return p_phi + 1j * q_phi, p_z + 1j * q_z


@pytest.mark.parametrize(
    ("freq_hz", "speed_m_s"), [(0.7, 3.0), (1.7885, 10.65), (3.0, 5.0), (6.0, 12.0)]
)
def test_time_domain_matches_transmittance(freq_hz, speed_m_s):
    # Tolerance 1e-3 (0.1 %, the figure); the error sources (integrator rtol 1e-10,
    # residual transient < 1e-6) are three orders of magnitude smaller.
    v = load_vehicle("base")
    phi, z = _simulate_pitch_and_bounce(v, freq_hz, speed_m_s)
    t = transmittance(v, freq_hz, speed_m_s)
    assert abs(phi - t) <= 1e-3 * abs(t)  # gain and phase together
    assert abs(abs(phi) / abs(t) - 1.0) <= 1e-3
    assert abs(np.angle(phi / t)) <= 1e-3
    zb = bounce_transmittance(v, freq_hz, speed_m_s)
    assert abs(z - zb) <= 1e-3 * abs(zb)


def test_broadcasting_grid_equals_pointwise():
    v = load_vehicle("v1")
    f = np.linspace(0.2, 10.0, 7)
    speed = np.array([1.0, 4.0, 9.0, 15.0])
    grid = transmittance(v, f[:, None], speed[None, :])
    assert grid.shape == (7, 4) and np.iscomplexobj(grid)
    loop = np.array([[transmittance(v, fi, vi) for vi in speed] for fi in f])
    np.testing.assert_allclose(grid, loop, rtol=1e-14)
    assert bounce_transmittance(v, f[:, None], speed[None, :]).shape == (7, 4)
    assert transmittance(v, f, 5.0).shape == (7,)


@pytest.mark.parametrize("speed", [-1.0, 0.0, np.nan, np.inf])
def test_bad_speed_refused(speed):
    with pytest.raises(ValueError, match=r"speed_m_s = .* out of range; allowed: finite and > 0"):
        transmittance(load_vehicle("base"), 1.0, np.array([5.0, speed]))


@pytest.mark.parametrize("freq", [-0.5, np.nan])
def test_bad_frequency_refused(freq):
    with pytest.raises(ValueError, match=r"freq_hz = .* out of range; allowed: finite and >= 0"):
        transmittance(load_vehicle("base"), np.array([1.0, freq]), 5.0)


def test_slowest_time_constant_of_an_undamped_vehicle_is_infinite():
    # c1 = c2 = 0: a mode that never decays. It was 1/0 with numpy's divide-by-zero warning
    # (printed by ride.py).
    import math

    from porpoise.models import slowest_time_constant_s

    base = load_vehicle("base")
    undamped = base.with_axles(tyre_damping_n_s_m=0.0)
    assert slowest_time_constant_s(undamped) == math.inf
    # 1.518 s: 7 of them are the 10.6 s settle time of tests/test_campaign_config.py.
    assert slowest_time_constant_s(base) == pytest.approx(1.518, rel=1e-3)
