"""The linear 2-DOF model of the paper: bounce z and pitch phi of a rigid body on two tyres.

Equations of motion (Lagrange, small oscillations, wheels always in contact), with the sign
convention of :mod:`models.vehicle` (z up, phi nose-up, front tyre top at z + a*phi, rear at
z - b*phi) and road inputs x1 (front) and x2 (rear)::

    m z''   = -F1 - F2
    J phi'' = -a F1 + b F2
    F1 = k1 (z + a phi - x1) + c1 (z' + a phi' - x1')      (front tyre, + = extension:
    F2 = k2 (z - b phi - x2) + c2 (z' - b phi' - x2')       -F_i is the dynamic upward force)

With K_i = k_i + j w c_i this gives, in the frequency domain, the 2x2 system
``D(jw) [Z, PHI]^T = [K1 X1 + K2 X2, a K1 X1 - b K2 X2]^T`` whose solution for a unit input
at one axle are the single-axle transfer functions of eqs. (1)-(2). The rear wheel meets the
front wheel's road (a + b)/V later, x2(t) = x1(t - (a + b)/V) (eqs. 3-4), so
X2 = X1 exp(-jw (a+b)/V) and T(jw) = PHI/X1 = T_x1 + T_x2 exp(-jw (a+b)/V) (eq. 5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .vehicle import GRAVITY_M_S2, Vehicle

__all__ = [
    "AxleLoads",
    "Modes",
    "axle_transfer_functions",
    "bounce_transmittance",
    "coupling_coefficient",
    "modes",
    "slowest_time_constant_s",
    "stiffness_matrix",
    "damping_matrix",
    "exact_geometry_transmittance",
    "static_axle_loads",
    "static_limit",
    "transmittance",
    "tyre_force_transmittance",
    "wheelbase_zero_frequencies_hz",
]


def _check_speed(speed_m_s) -> np.ndarray:
    v = np.asarray(speed_m_s, dtype=float)
    if not np.all(np.isfinite(v)) or np.any(v <= 0.0):
        bad = float(v[~(np.isfinite(v) & (v > 0.0))].ravel()[0])
        raise ValueError(f"speed_m_s = {bad!r} is out of range; allowed: finite and > 0 m/s")
    return v


def _check_freq(freq_hz) -> np.ndarray:
    f = np.asarray(freq_hz, dtype=float)
    if not np.all(np.isfinite(f)) or np.any(f < 0.0):
        bad = float(f[~(np.isfinite(f) & (f >= 0.0))].ravel()[0])
        raise ValueError(f"freq_hz = {bad!r} is out of range; allowed: finite and >= 0 Hz")
    return f


def axle_transfer_functions(vehicle: Vehicle, freq_hz):
    """Responses to a unit road input at one axle, eqs. (1)-(2).

    Parameters
    ----------
    vehicle : Vehicle
    freq_hz : array_like
        Input frequency [Hz], >= 0, any shape.

    Returns
    -------
    dict of complex ndarray, each of the shape of ``freq_hz``
        ``"pitch_x1"`` = PHI/X1 and ``"pitch_x2"`` = PHI/X2 [rad/m], ``"bounce_x1"`` = Z/X1 and
        ``"bounce_x2"`` = Z/X2 [m/m].
    """
    f = _check_freq(freq_hz)
    w = 2.0 * np.pi * f
    jw = 1j * w
    m, J, a, b = vehicle.m, vehicle.J, vehicle.a, vehicle.b
    K1 = vehicle.k1 + jw * vehicle.c1
    K2 = vehicle.k2 + jw * vehicle.c2
    d11 = -m * w**2 + K1 + K2
    d12 = a * K1 - b * K2
    d22 = -J * w**2 + a * a * K1 + b * b * K2
    det = d11 * d22 - d12 * d12
    # Cramer's rule on D [Z, PHI] = rhs with rhs = [K1, a K1] (front) or [K2, -b K2] (rear).
    return {
        "bounce_x1": (K1 * d22 - d12 * a * K1) / det,
        "pitch_x1": (d11 * a * K1 - d12 * K1) / det,
        "bounce_x2": (K2 * d22 + d12 * b * K2) / det,
        "pitch_x2": (-d11 * b * K2 - d12 * K2) / det,
    }


def _delay_factor(vehicle: Vehicle, freq_hz, speed_m_s):
    """exp(-jw (a+b)/V), eqs. (3)-(4), broadcast over ``freq_hz`` and ``speed_m_s``."""
    f = _check_freq(freq_hz)
    v = _check_speed(speed_m_s)
    phase = f * (2.0 * np.pi * vehicle.wheelbase_m) / v
    # cos and sin straight into the complex result: about twice as fast as np.exp(-1j*phase),
    # which dominates the cost of T on a large frequency x speed grid (benchmarks/).
    out = np.empty(phase.shape, dtype=complex)
    np.cos(phase, out=out.real)
    np.sin(phase, out=out.imag)
    np.negative(out.imag, out=out.imag)
    return out


def transmittance(vehicle: Vehicle, freq_hz, speed_m_s):
    """Spectral transmittance T(jw) = phi(jw) / x1(jw) of eq. (5) [rad/m].

    Includes the rear input x2(t) = x1(t - (a+b)/V) of eqs. (3)-(4).

    Parameters
    ----------
    vehicle : Vehicle
    freq_hz : array_like
        Temporal input frequency f [Hz], >= 0.
    speed_m_s : array_like
        Vehicle speed V [m/s], > 0. Broadcast against ``freq_hz`` with numpy rules, so
        ``transmittance(v, f[:, None], speed[None, :])`` is a frequency x speed grid.

    Returns
    -------
    complex ndarray, broadcast shape
        Pitch angle per metre of front road height; phi positive nose-up.
    """
    tf = axle_transfer_functions(vehicle, freq_hz)
    # T_x1, T_x2 depend on frequency only; on a (n_f, 1) x (1, n_v) grid they are computed once
    # per frequency and only the delay factor is evaluated on the full grid, in place.
    out = _delay_factor(vehicle, freq_hz, speed_m_s)
    out *= tf["pitch_x2"]
    out += tf["pitch_x1"]
    return out[()]  # a numpy scalar for scalar inputs, as numpy ufuncs give


def exact_geometry_transmittance(
    vehicle: Vehicle,
    freq_hz: float,
    speed_m_s: float,
    *,
    input_gains: tuple[float, float] = (1.0, 1.0),
    slope_moment: bool = True,
) -> complex:
    """phi / x1 [rad/m] of the 2-DOF model linearised with the exact contact geometry.

    The drive mode's ``horizontal_forces`` and the Fiala mode: each tyre force acts at its
    wheel centre, R_i above the road, along the road normal. To first order in the motion
    this adds to eqs. (1)-(2):

    - lever arms of the pitched body: the wheel centres move forward by (h - R_i) phi (h the
      centre of gravity's height), so the static loads F_i add a moment
      F1 (h - R1) phi + F2 (h - R2) phi: the pitch stiffness loses m g (h - R) for equal radii;
    - ``slope_moment`` (a disc's force along the road normal, tilted by the road slope h_i' at
      its contact): a longitudinal -F_i h_i' at h - R_i below the centre of gravity, the pitch
      moment -(h - R_i) F_i h_i', with h_i' = (j w / V) x_i on a harmonic road. (A point
      follower's force stays vertical: ``slope_moment = False``.)

    ``input_gains`` (g1, g2): each wheel's effective road over the road at this frequency, a
    rigid disc's first harmonic on a sine (:func:`porpoise.roads.harmonic_disc_gain`); the
    rear one's input is the front's delayed by (a + b) / V as in eq. (5). With h = R_i, no
    slope moment and unit gains this is :func:`transmittance`. Checked against the drive mode's
    rides (tests/test_drive.py): within 0.05 % on a 1 mm road.

    Parameters
    ----------
    vehicle : Vehicle
    freq_hz : float
        Input frequency [Hz], > 0.
    speed_m_s : float
        Speed [m/s], > 0.
    input_gains : (float, float)
        g1, g2 [1].
    slope_moment : bool
    """
    loads = static_axle_loads(vehicle)
    h = vehicle.cg_height_m
    arm1 = loads.front_n * (h - vehicle.front.wheel_radius_m)
    arm2 = loads.rear_n * (h - vehicle.rear.wheel_radius_m)
    w = 2.0 * math.pi * float(_check_freq(freq_hz))
    v = float(_check_speed(speed_m_s))
    k1, k2 = vehicle.k1 + 1j * w * vehicle.c1, vehicle.k2 + 1j * w * vehicle.c2
    a, b = vehicle.a, vehicle.b
    g1, g2 = (float(g) for g in input_gains)
    d = np.array(
        [
            [-w * w * vehicle.m + k1 + k2, a * k1 - b * k2],
            [a * k1 - b * k2, -w * w * vehicle.J + a * a * k1 + b * b * k2 - arm1 - arm2],
        ]
    )
    e = complex(np.exp(-1j * w * vehicle.wheelbase_m / v))
    rhs = np.array([k1 * g1 + k2 * g2 * e, a * k1 * g1 - b * k2 * g2 * e], dtype=complex)
    if slope_moment:
        rhs[1] -= 1j * w / v * (arm1 * g1 + arm2 * g2 * e)
    return complex(np.linalg.solve(d, rhs)[1])


def bounce_transmittance(vehicle: Vehicle, freq_hz, speed_m_s):
    """Bounce response Z/X1 [m/m] with the delayed rear input.

    Broadcasts ``freq_hz`` against ``speed_m_s`` as :func:`transmittance`; z positive up.
    """
    tf = axle_transfer_functions(vehicle, freq_hz)
    return tf["bounce_x1"] + tf["bounce_x2"] * _delay_factor(vehicle, freq_hz, speed_m_s)


def tyre_force_transmittance(vehicle: Vehicle, freq_hz, speed_m_s):
    """Dynamic tyre forces per metre of front road height [N/m], front and rear.

    Returns
    -------
    (F1/X1, F2/X1) : tuple of complex ndarray
        Dynamic compression force of each tyre (positive = more compression than static).
        A tyre of the linear model would need tension, i.e. leaves the road, once
        ``|F_i/X1| * amplitude`` exceeds its static load (:func:`static_axle_loads`).
    """
    tf = axle_transfer_functions(vehicle, freq_hz)
    e = _delay_factor(vehicle, freq_hz, speed_m_s)
    f = _check_freq(freq_hz)
    jw = 2j * np.pi * f
    z = tf["bounce_x1"] + tf["bounce_x2"] * e
    phi = tf["pitch_x1"] + tf["pitch_x2"] * e
    K1 = vehicle.k1 + jw * vehicle.c1
    K2 = vehicle.k2 + jw * vehicle.c2
    # F_i = -K_i (x_i - contact height), so compression is road minus body at the axle.
    f1 = K1 * (1.0 - (z + vehicle.a * phi))
    f2 = K2 * (e - (z - vehicle.b * phi))
    return f1, f2


def static_limit(vehicle: Vehicle, freq_hz, speed_m_s):
    """Quasi-static pitch response (1 - exp(-jw (a+b)/V)) / (a + b) [rad/m].

    At low frequency the body follows the road and pitches with the chord between the two
    contact points, so T(jw) / static_limit -> 1 as f -> 0.
    """
    return (1.0 - _delay_factor(vehicle, freq_hz, speed_m_s)) / vehicle.wheelbase_m


def wheelbase_zero_frequencies_hz(vehicle: Vehicle, speed_m_s, f_max_hz: float):
    """Frequencies n V / (a + b), n = 1, 2, ..., up to ``f_max_hz`` [Hz].

    There the wheelbase is a whole number of wavelengths, both wheels see the same input and
    pitch is excited only through the coupling s (it vanishes for a symmetric vehicle).
    """
    v = float(_check_speed(speed_m_s))
    f0 = v / vehicle.wheelbase_m
    return f0 * np.arange(1, int(np.floor(f_max_hz / f0)) + 1)


def coupling_coefficient(vehicle: Vehicle) -> float:
    """Oscillation coupling coefficient s = (k1 a - k2 b) / J of eq. (7) [1/(m s^2)]."""
    return (vehicle.k1 * vehicle.a - vehicle.k2 * vehicle.b) / vehicle.J


@dataclass(frozen=True)
class Modes:
    """Undamped natural modes of the 2-DOF model.

    Attributes
    ----------
    freq_hz : (2,) ndarray
        Natural frequencies [Hz], ascending.
    shapes : (2, 2) ndarray
        Column i is mode i as (z [m], phi [rad]), scaled to phi = 1 rad where the pitch
        part is not negligible, else z = 1 m.
    node_x_m : (2,) ndarray
        Position of each mode's node ahead of the centre of gravity, -z/phi [m]
        (inf for pure bounce).
    names : tuple of str
        "pitch" or "bounce", by which coordinate dominates the kinetic energy of the mode.
    """

    freq_hz: np.ndarray
    shapes: np.ndarray
    node_x_m: np.ndarray
    names: tuple[str, str]

    def frequency_of(self, name: str) -> float:
        """Natural frequency [Hz] of the mode called ``name`` ("pitch" or "bounce")."""
        return float(self.freq_hz[self.names.index(name)])


def stiffness_matrix(vehicle: Vehicle) -> np.ndarray:
    """K of the coordinates (z, phi) [N/m, N, N m/rad]."""
    k1, k2, a, b = vehicle.k1, vehicle.k2, vehicle.a, vehicle.b
    return np.array([[k1 + k2, k1 * a - k2 * b], [k1 * a - k2 * b, k1 * a * a + k2 * b * b]])


def damping_matrix(vehicle: Vehicle) -> np.ndarray:
    """C of the coordinates (z, phi) [N s/m, N s, N m s/rad]: the tyre dampers, as K."""
    c1, c2, a, b = vehicle.c1, vehicle.c2, vehicle.a, vehicle.b
    return np.array([[c1 + c2, c1 * a - c2 * b], [c1 * a - c2 * b, c1 * a * a + c2 * b * b]])


def modes(vehicle: Vehicle) -> Modes:
    """Natural frequencies and mode shapes from the 2x2 eigenproblem K v = w^2 M v."""
    from scipy.linalg import eigh

    M = np.diag([vehicle.m, vehicle.J])
    w2, vecs = eigh(stiffness_matrix(vehicle), M)
    freq = np.sqrt(w2) / (2.0 * np.pi)
    names = []
    shapes = np.empty((2, 2))
    node = np.empty(2)
    for i in range(2):
        z, phi = vecs[:, i]
        kinetic_z, kinetic_phi = vehicle.m * z * z, vehicle.J * phi * phi
        names.append("pitch" if kinetic_phi > kinetic_z else "bounce")
        scale = phi if abs(phi) > 1e-12 * max(abs(z), 1.0) else z
        shapes[:, i] = vecs[:, i] / scale
        node[i] = -z / phi if phi != 0.0 else np.inf
    if names[0] == names[1]:  # degenerate naming: call the one with more pitch energy "pitch"
        ratio = [
            vehicle.J * vecs[1, i] ** 2 / (vehicle.m * vecs[0, i] ** 2 + 1e-300) for i in (0, 1)
        ]
        names = ["pitch", "bounce"] if ratio[0] > ratio[1] else ["bounce", "pitch"]
    return Modes(freq_hz=freq, shapes=shapes, node_x_m=node, names=tuple(names))


def slowest_time_constant_s(vehicle: Vehicle) -> float:
    """Longest modal decay time 1/|Re(lambda)| [s] of the damped 2-DOF model (tyres in contact);
    inf for a vehicle without damping (a mode that never decays)."""
    v = vehicle
    minv = np.diag([1.0 / v.m, 1.0 / v.J])
    a = np.block(
        [[np.zeros((2, 2)), np.eye(2)], [-minv @ stiffness_matrix(v), -minv @ damping_matrix(v)]]
    )
    decay = float(np.min(-np.real(np.linalg.eigvals(a))))
    return 1.0 / decay if decay > 0.0 else math.inf


@dataclass(frozen=True)
class AxleLoads:
    """Static axle loads and tyre deflections.

    Attributes
    ----------
    front_n, rear_n : float
        Static vertical load on each axle [N] (m g b/(a+b) and m g a/(a+b)).
    front_deflection_m, rear_deflection_m : float
        Static tyre compression load/k [m].
    """

    front_n: float
    rear_n: float
    front_deflection_m: float
    rear_deflection_m: float


def static_axle_loads(vehicle: Vehicle, gravity_m_s2: float = GRAVITY_M_S2) -> AxleLoads:
    """Static axle loads from moment balance about the centre of gravity."""
    weight = vehicle.m * gravity_m_s2
    front = weight * vehicle.b / vehicle.wheelbase_m
    rear = weight * vehicle.a / vehicle.wheelbase_m
    return AxleLoads(front, rear, front / vehicle.k1, rear / vehicle.k2)


def dynamic_force_ratio(vehicle: Vehicle, freq_hz, speed_m_s, amplitude_m):
    """Dynamic-to-static tyre force ratio of the linear model, per axle.

    The linear model keeps both tyres on the road by assumption; it still says where that
    assumption breaks: a tyre leaves the road once its dynamic force amplitude reaches its
    static load, ``|F_i(jw)/X1| A >= F_i,static`` (the tyre would have to pull).

    Parameters
    ----------
    vehicle : Vehicle
    freq_hz, speed_m_s, amplitude_m : array_like
        Harmonic input frequency [Hz], speed [m/s] and road amplitude [m]; broadcast together.

    Returns
    -------
    (..., 2) ndarray
        ``|F_i| A / F_i,static`` for the front (0) and rear (1) tyre [1]; >= 1 means the
        linear model asks that tyre for tension.
    """
    f1, f2 = tyre_force_transmittance(vehicle, freq_hz, speed_m_s)
    loads = static_axle_loads(vehicle)
    a = np.asarray(amplitude_m, dtype=float)
    return np.stack([np.abs(f1) * a / loads.front_n, np.abs(f2) * a / loads.rear_n], axis=-1)


def critical_amplitude_m(vehicle: Vehicle, freq_hz, speed_m_s):
    """A_crit(f, V) [m]: the smallest harmonic road amplitude at which a tyre force of the
    linear model first reaches zero, min_i F_i,static / |F_i(jw)/X1|."""
    return 1.0 / np.max(dynamic_force_ratio(vehicle, freq_hz, speed_m_s, 1.0), axis=-1)
