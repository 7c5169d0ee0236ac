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
