"""mtg_envs: muscle torque generators (MTGs) for MuJoCo, Gymnasium and CasADi.

``import mtg_envs`` registers the environments ``mtg_envs/PendulumTorque-v0`` and
``mtg_envs/PendulumMTG-v0`` with Gymnasium. Without a display and without
``MUJOCO_GL`` set, it selects MuJoCo's headless EGL backend for ``rgb_array``
rendering (set ``MUJOCO_GL`` yourself to choose another, e.g. ``osmesa``).
"""

from __future__ import annotations

import os

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "egl"

from gymnasium.envs.registration import register, registry  # noqa: E402

__version__ = "0.1.0"

_ENVS = {
    "mtg_envs/PendulumTorque-v0": "mtg_envs.envs.pendulum:PendulumTorqueEnv",
    "mtg_envs/PendulumMTG-v0": "mtg_envs.envs.pendulum:PendulumMTGEnv",
}

for _id, _entry in _ENVS.items():
    if _id not in registry:
        # No TimeLimit: the task has its own horizon and terminates there.
        register(id=_id, entry_point=_entry)
