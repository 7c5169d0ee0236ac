import os

# Headless rendering on CPU (Mesa); mtg_envs sets the same default without a display.
os.environ.setdefault("MUJOCO_GL", "egl")

import pytest


@pytest.fixture(scope="session")
def subject01():
    """Paths of the subject01 files, read through the library's one data setting.

    ``MTG_ENVS_DATA`` (or the cache filled by ``mtg-envs data fetch``). Skipped when the
    data are absent, except on CI (``CI`` set), where that is a failure.
    """
    from mtg_envs.data import SUBJECT01, data_path

    try:
        return {name: data_path(name) for name in SUBJECT01}
    except (FileNotFoundError, RuntimeError) as e:
        if os.environ.get("CI"):
            pytest.fail(f"CI needs the subject01 data: {e}")
        pytest.skip(f"subject01 data not available: {e}")


def _example_files(folder_name, names, what):
    """Paths of an example data folder beside the subject01 data's (its SOURCE.md says
    what it holds); skipped when absent, except on CI, where that is a failure."""
    from mtg_envs.data import data_dir

    folder = os.path.join(os.path.dirname(data_dir()), folder_name)
    paths = {n: os.path.join(folder, n) for n in names}
    if not all(os.path.isfile(p) for p in paths.values()):
        if os.environ.get("CI"):
            pytest.fail(f"CI needs the {what} in {folder}")
        pytest.skip(f"{what} not in {folder}")
    return paths


@pytest.fixture(scope="session")
def gait2354():
    """The gait2354/gait2392 example files (``../shared/data/opensim-gait2354``)."""
    return _example_files("opensim-gait2354", (
        "subject01_simbody.osim", "gait2392_subject01.osim", "subject01_walk1_ik.mot",
        "subject01_walk1_grf.mot", "subject01_walk1_grf.xml", "inverse_dynamics.sto"),
        "gait2354 example files")


@pytest.fixture(scope="session")
def hamner():
    """The Hamner 2010 running example, subject02 (``../shared/data/opensim-hamner2010-running``)."""
    return _example_files("opensim-hamner2010-running", (
        "subject02_scaled.osim", "subject02_running_ik.mot", "subject02_running_grf.mot",
        "subject02_running_grf.xml"), "Hamner running files")
