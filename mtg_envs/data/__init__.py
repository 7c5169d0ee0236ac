"""Gait data: OpenSim file readers, gait trials, and the example data download.

The names below are loaded on first use (PEP 562), so that importing one of them (e.g.
an error class) does not import every reader (the trials need scipy)."""

from ..lazy import lazy_names

# fetch.py needs only the standard library: eager, so that the name ``fetch`` is the
# function, not its submodule
from .fetch import (DATASETS, ENV_VAR, SUBJECT01, ChecksumError, DataNotFoundError,  # noqa: F401
                    FetchError, data_dir, data_path, fetch, subject01_trial,
                    subject02_running_trial)

_WHERE = {
    "external_loads": ("ExternalForceSpec", "ExternalLoads", "ExternalLoadsError",
                       "read_external_loads"),
    "storage": ("Storage", "StorageFormatError", "coordinates_in_radians", "read_storage",
                "short_label", "write_storage"),
    "trc": ("MarkerTrajectories", "TRCFormatError", "read_trc"),
    "trial": ("FootLoad", "GaitEvents", "GaitTrial", "detect_events", "lowpass"),
}
_MODULE = {name: module for module, names in _WHERE.items() for name in names}
__all__ = sorted(set(_MODULE) | {"DATASETS", "ENV_VAR", "SUBJECT01", "ChecksumError",
                                 "DataNotFoundError", "FetchError", "data_dir", "data_path",
                                 "fetch", "subject01_trial", "subject02_running_trial"})


__getattr__, __dir__ = lazy_names(__name__, _MODULE, globals())
