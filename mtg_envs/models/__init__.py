"""Model conversion: OpenSim ``.osim`` -> MJCF (names loaded on first use, PEP 562).

The converter function itself is ``mtg_envs.models.osim_to_mjcf.osim_to_mjcf`` (the
package's ``osim_to_mjcf`` is that submodule)."""

import importlib

_MODULE = {"OsimFormatError": "osim", "read_osim": "osim", "R_WORLD": "osim_to_mjcf",
           "convert": "osim_to_mjcf", "fit_fixed_axis": "osim_to_mjcf"}
__all__ = sorted(_MODULE)


def __getattr__(name):
    if name in _MODULE:
        value = getattr(importlib.import_module(f".{_MODULE[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
