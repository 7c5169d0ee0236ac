"""Model conversion: OpenSim ``.osim`` -> MJCF, and the example subjects' converted models
(names loaded on first use, PEP 562).

The converter function itself is ``mtg_envs.models.osim_to_mjcf.osim_to_mjcf`` (the
package's ``osim_to_mjcf`` is that submodule)."""

from ..lazy import lazy_names

_MODULE = {"OsimFormatError": "osim", "read_osim": "osim", "R_WORLD": "osim_to_mjcf",
           "convert": "osim_to_mjcf", "fit_fixed_axis": "osim_to_mjcf",
           "example_model": "examples"}
__all__ = sorted(_MODULE)


__getattr__, __dir__ = lazy_names(__name__, _MODULE, globals())
