"""What the vehicle is.

- :mod:`porpoise.models.vehicle`: :func:`load_vehicle`, :class:`Vehicle`, :class:`Axle`,
  :func:`bundled_vehicle_names`, :class:`VehicleFileError` (TOML parameter files).
- :mod:`porpoise.models.linear`: the paper's linear 2-DOF model: :func:`transmittance`
  T(jw) = phi/x1 (eq. 5), :func:`axle_transfer_functions` (eqs. 1-2),
  :func:`bounce_transmittance`, :func:`tyre_force_transmittance`, natural :func:`modes`
  (of :func:`stiffness_matrix`; :func:`damping_matrix` beside it),
  :func:`static_axle_loads`, the coupling coefficient :func:`coupling_coefficient` (eq. 7),
  :func:`slowest_time_constant_s`, :func:`wheelbase_zero_frequencies_hz`, the lift-off
  onset :func:`dynamic_force_ratio` and :func:`critical_amplitude_m` A_crit(f, V);
  :func:`exact_geometry_transmittance`, the same model with the drive and Fiala modes' contact
  geometry (tyre forces at the wheel centres along the road normal).
- :mod:`porpoise.models.mjcf`: the MuJoCo vehicle, :func:`build_mjcf` (MJCF text) and
  :func:`build_model` (``mujoco.MjModel``) for every :class:`Mode`, and
  :func:`build_model_batch`, many independent vehicles in one model (rig or drive, with
  :class:`DriveOptions`): a rigid body on unilateral Kelvin-Voigt tyres in N/m and N s/m;
  :func:`element_names`, :data:`SENSORS` (:func:`sensor_columns`; :func:`state_column`
  for the joint sensors, which the rides read from the state), :func:`tyre_control`,
  :func:`tyre_gains`;
  :class:`Integrator`, :data:`DEFAULT_TIMESTEP_S`, :data:`DEFAULT_INTEGRATOR`.
- :mod:`porpoise.models.nonlinear`: an independent scipy reference of the same 2-DOF
  equations with tyres that leave the road, :func:`simulate_nonlinear` ->
  :class:`NonlinearRide`.
- :mod:`porpoise.models.tyre`: the Fiala tyre plugin of the full model;
  :func:`plugin_source_sha256` names its source (part of every full-model case key);
  :func:`max_drawbar_pull_n` and :func:`rolling_resistance_n`, what a drive can pull
  against.
"""

from . import linear, mjcf, nonlinear
from .linear import (
    AxleLoads,
    Modes,
    axle_transfer_functions,
    bounce_transmittance,
    coupling_coefficient,
    critical_amplitude_m,
    damping_matrix,
    dynamic_force_ratio,
    exact_geometry_transmittance,
    modes,
    slowest_time_constant_s,
    static_axle_loads,
    stiffness_matrix,
    transmittance,
    tyre_force_transmittance,
    wheelbase_zero_frequencies_hz,
)
from .mjcf import (
    SENSORS,
    Sensor,
    batch_prefix,
    build_mjcf,
    build_mjcf_batch,
    build_model,
    build_model_batch,
    element_names,
    sensor_column,
    sensor_columns,
    state_column,
    tyre_control,
    tyre_gains,
)
from .mjcf_options import (
    DEFAULT_INTEGRATOR,
    DEFAULT_TIMESTEP_S,
    SERVO_TIME_CONSTANT_S,
    SPEED_CONTROL_HZ,
    DrivenAxles,
    DriveOptions,
    Integrator,
    Mode,
)
from .nonlinear import NonlinearRide, simulate_nonlinear
from .tyre import (
    IDEAL_WHEEL_INERTIA_KG_M2,
    ideal_wheels,
    max_drawbar_pull_n,
    plugin_source_sha256,
    rolling_resistance_n,
)
from .vehicle import (
    GRAVITY_M_S2,
    Axle,
    Vehicle,
    VehicleFileError,
    bundled_vehicle_names,
    load_vehicle,
)

__all__ = [
    "IDEAL_WHEEL_INERTIA_KG_M2",
    "DEFAULT_INTEGRATOR",
    "DEFAULT_TIMESTEP_S",
    "GRAVITY_M_S2",
    "SENSORS",
    "SERVO_TIME_CONSTANT_S",
    "Axle",
    "AxleLoads",
    "SPEED_CONTROL_HZ",
    "DriveOptions",
    "DrivenAxles",
    "Integrator",
    "Mode",
    "Modes",
    "NonlinearRide",
    "Sensor",
    "Vehicle",
    "VehicleFileError",
    "axle_transfer_functions",
    "bounce_transmittance",
    "batch_prefix",
    "build_mjcf",
    "build_mjcf_batch",
    "build_model",
    "build_model_batch",
    "bundled_vehicle_names",
    "coupling_coefficient",
    "critical_amplitude_m",
    "dynamic_force_ratio",
    "element_names",
    "exact_geometry_transmittance",
    "linear",
    "load_vehicle",
    "mjcf",
    "modes",
    "max_drawbar_pull_n",
    "nonlinear",
    "rolling_resistance_n",
    "sensor_column",
    "sensor_columns",
    "state_column",
    "simulate_nonlinear",
    "slowest_time_constant_s",
    "static_axle_loads",
    "stiffness_matrix",
    "damping_matrix",
    "transmittance",
    "ideal_wheels",
    "plugin_source_sha256",
    "tyre_control",
    "tyre_force_transmittance",
    "tyre_gains",
    "wheelbase_zero_frequencies_hz",
]
