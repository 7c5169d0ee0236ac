"""Model conversion: OpenSim ``.osim`` -> MJCF."""

from .osim import OsimFormatError, read_osim
from .osim_to_mjcf import R_WORLD, convert, fit_fixed_axis, osim_to_mjcf

__all__ = ["OsimFormatError", "read_osim", "R_WORLD", "convert", "fit_fixed_axis", "osim_to_mjcf"]
