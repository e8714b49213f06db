"""The Fiala tyre of the full multibody model (``Mode.FIALA``): a native MuJoCo plugin.

- ``fiala.c``: the plugin ``porpoise.fiala`` (C, MuJoCo's plugin API): per vehicle, the
  touch-only normal force, the longitudinal slip force, rolling resistance, the PI speed
  controller at the driven wheels and the drawbar pull, evaluated at every force evaluation
  (each RK4 stage), and a sensor of what it applied.
- :func:`load_plugin` builds it once per MuJoCo version into a cache folder with the system's C
  compiler and loads it; :func:`plugin_config` writes the MJCF attributes of one vehicle;
  :func:`plugin_source_sha256` names the source a full-model case was ridden with.
"""

from .fiala import (
    IDEAL_WHEEL_INERTIA_KG_M2,
    PLUGIN_NAME,
    SENSOR_COLUMNS,
    TyrePluginError,
    ideal_wheels,
    load_plugin,
    max_drawbar_pull_n,
    plugin_config,
    plugin_library,
    plugin_source_sha256,
    rolling_resistance_n,
)

__all__ = [
    "IDEAL_WHEEL_INERTIA_KG_M2",
    "PLUGIN_NAME",
    "SENSOR_COLUMNS",
    "TyrePluginError",
    "ideal_wheels",
    "load_plugin",
    "plugin_config",
    "plugin_library",
    "plugin_source_sha256",
    "max_drawbar_pull_n",
    "rolling_resistance_n",
]
