"""MTGs as a native MuJoCo actuator plugin, ``mtg_envs.mtg``.

* :mod:`~mtg_envs.plugin.functions`: the plugin's equations (CasADi, from :mod:`mtg_envs.mtg`);
* :mod:`~mtg_envs.plugin.build`: compile, cache and register the library (``load``);
* :mod:`~mtg_envs.plugin.mjcf`: its config attributes, MTG actuators written from a table;
* :mod:`~mtg_envs.plugin.actuation`: the environments' side (``mtg_backend="plugin"``).

Names load on first use (PEP 562): ``import mujoco`` calls :func:`load_cached` through the
``mujoco.plugins`` entry point, which must stay cheap.
"""

from ..lazy import lazy_names

_MODULE = {"PLUGIN_NAME": "build", "load": "build", "load_cached": "build", "compile_plugin": "build",
           "library_path": "build", "last_error": "build", "mtg_actuators": "mjcf", "plugin_xml": "mjcf",
           "ATTRIBUTES": "mjcf", "PluginActuation": "actuation"}
__all__ = sorted(_MODULE)


__getattr__, __dir__ = lazy_names(__name__, _MODULE, globals())
