"""A wheel built from pyproject.toml holds every subpackage and the files they read."""

import os
try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _config():
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        return tomllib.load(f)["tool"]["setuptools"]


def test_every_subpackage_is_listed():
    found = {os.path.relpath(d, ROOT).replace(os.sep, ".")
             for d, _, files in os.walk(os.path.join(ROOT, "mtg_envs"))
             if "__init__.py" in files and "__pycache__" not in d}
    assert found <= set(_config()["packages"])


def test_the_plugin_source_is_package_data():
    assert "*.c" in _config()["package-data"]["mtg_envs.plugin"]
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as f:
        entry = tomllib.load(f)["project"]["entry-points"]["mujoco.plugins"]
    assert entry == {"mtg_envs": "mtg_envs.plugin.build:load_cached"}
