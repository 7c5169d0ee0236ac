"""Where the MJCF models live: ``assets/`` in a checkout, ``mtg_envs/assets`` installed."""

from __future__ import annotations

import os
from importlib import resources


def asset_path(xml_file: str) -> str:
    """Absolute path of ``xml_file``: returned as is if it exists, else looked up in assets/."""
    if os.path.isabs(xml_file) or os.path.exists(xml_file):
        if not os.path.exists(xml_file):
            raise FileNotFoundError(f"MJCF file {xml_file!r} does not exist")
        return os.path.abspath(xml_file)
    path = resources.files("mtg_envs.assets").joinpath(xml_file)
    if not path.is_file():
        known = sorted(p.name for p in resources.files("mtg_envs.assets").iterdir()
                       if p.name.endswith(".xml"))
        raise FileNotFoundError(f"MJCF file {xml_file!r} is neither a path nor one of the "
                                f"bundled assets {known}")
    return str(path)
