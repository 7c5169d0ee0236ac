"""mtg_envs: muscle torque generators (MTGs) for MuJoCo, Gymnasium and CasADi.

``import mtg_envs`` registers the environments ``mtg_envs/PendulumTorque-v1``,
``mtg_envs/PendulumMTG-v1``, ``mtg_envs/GaitTrackTorque-v1`` and
``mtg_envs/GaitTrackMTG-v1`` with Gymnasium, and their running twins
``mtg_envs/GaitRunTorque-v1``, ``mtg_envs/GaitRunMTG-v1`` (the -v0 ids are gone: -v1 has its
``max_episode_steps`` registered, flat ``reward_*`` info keys and keyword-only
constructors; gym.make of a -v0 id says to use -v1). ``gym.make("mtg_envs:mtg_envs/...")``
imports the package itself. An env made with an offscreen ``render_mode`` and no display
selects MuJoCo's headless EGL backend unless ``MUJOCO_GL`` is set (e.g. ``osmesa``);
importing the package sets nothing.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

__version__ = "0.1.0"

_ENVS = {
    # id: (entry point, max_episode_steps). The pendulum's 100 steps are its default 1 s
    # horizon (0.01 s steps), where the task itself terminates (a horizon set longer by
    # kwarg or reset option needs gym.make(id, max_episode_steps=...) to match); the gait
    # envs' 1000 steps are 8 s of walking (about 6.5 gait cycles).
    "mtg_envs/PendulumTorque-v1": ("mtg_envs.envs.pendulum:PendulumTorqueEnv", 100),
    "mtg_envs/PendulumMTG-v1": ("mtg_envs.envs.pendulum:PendulumMTGEnv", 100),
    "mtg_envs/GaitTrackTorque-v1": ("mtg_envs.envs.gait_track:GaitTrackTorqueEnv", 1000),
    "mtg_envs/GaitTrackMTG-v1": ("mtg_envs.envs.gait_track:GaitTrackMTGEnv", 1000),
    # subject02's running (Hamner 2010): 8 s, about 12 strides
    "mtg_envs/GaitRunTorque-v1": ("mtg_envs.envs.gait_run:GaitRunTorqueEnv", 1000),
    "mtg_envs/GaitRunMTG-v1": ("mtg_envs.envs.gait_run:GaitRunMTGEnv", 1000),
}

#: gym.make_vec of every id (default vectorization_mode "vector_entry_point"): N
#: simulations in one mujoco.batch.Batch, the task in numpy (mtg_envs.envs.gait_vector,
#: mtg_envs.envs.pendulum_vector)
_VECTOR = {_id: "mtg_envs.envs.{}_vector:{}VectorEnv".format(
    "gait" if _id.startswith("mtg_envs/Gait") else "pendulum", _id.split("/")[1][:-3])
    for _id in _ENVS}

for _id, (_entry, _steps) in _ENVS.items():
    if _id not in registry:
        register(id=_id, entry_point=_entry, max_episode_steps=_steps,
                 vector_entry_point=_VECTOR.get(_id))
