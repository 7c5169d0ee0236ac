"""The example subjects' planar HAT models, converted from their .osim on first use.

:func:`example_model` converts a dataset's scaled .osim (:mod:`mtg_envs.data.fetch`) with
:func:`mtg_envs.models.osim_to_mjcf.convert` into the user cache
(``$XDG_CACHE_HOME/mtg_envs/models/<dataset>-<key>``, default ``~/.cache/...``), keyed by
the .osim's sha256 and the converter's source, so that a changed converter converts again.
The folder is written under a temporary name and renamed when complete.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile

#: dataset -> its scaled model's file name
OSIM = {"subject02-running": "subject02_scaled.osim", "subject01": "subject01.osim"}

_FILES = {"torque": "hat2d.xml", "mtg": "hat2d_mtg.xml"}


def _converter_key() -> str:
    here = os.path.dirname(__file__)
    h = hashlib.sha256()
    for name in ("osim.py", "osim_to_mjcf.py", "planar.py"):
        with open(os.path.join(here, name), "rb") as f:
            h.update(f.read())
    return h.hexdigest()[:10]


def example_model(dataset: str = "subject02-running", kind: str = "torque") -> str:
    """Path of the dataset's converted MJCF (``kind``: ``"torque"`` or ``"mtg"``)."""
    import warnings

    from ..data.fetch import data_path, sha256

    if dataset not in OSIM:
        raise KeyError(f"unknown dataset {dataset!r}; known: {sorted(OSIM)}")
    if kind not in _FILES:
        raise ValueError(f"kind must be one of {sorted(_FILES)}, got {kind!r}")
    osim = data_path(OSIM[dataset])
    root = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    cache = os.path.join(root, "mtg_envs", "models")
    folder = os.path.join(cache, f"{dataset}-{sha256(osim)[:10]}-{_converter_key()}")
    if not os.path.isfile(os.path.join(folder, _FILES["mtg"])):
        from .osim_to_mjcf import convert

        os.makedirs(cache, exist_ok=True)
        tmp = tempfile.mkdtemp(prefix=".convert-", dir=cache)
        try:
            with warnings.catch_warnings():  # the converter's notes were shown by its tests
                warnings.simplefilter("ignore")
                convert(osim, tmp)
            try:
                os.replace(tmp, folder)
            except OSError:  # another process converted it meanwhile
                if not os.path.isfile(os.path.join(folder, _FILES["mtg"])):
                    raise
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    return os.path.join(folder, _FILES[kind])
