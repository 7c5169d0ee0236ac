"""Gymnasium environments of mtg_envs (registered by ``import mtg_envs``).

Each env class says what it is: ``task_family`` (``"pendulum"``, ``"gait"``) and
``model_kind`` (``"TD"``, ``"MTG"``); :func:`env_kinds` reads them for an id."""

from .base import MTGMujocoEnv
from .pendulum import PRESETS_DEG, PendulumMTGEnv, PendulumTorqueEnv

__all__ = ["MTGMujocoEnv", "PRESETS_DEG", "PendulumMTGEnv", "PendulumTorqueEnv", "env_class",
           "env_dataset", "env_kinds"]


def env_class(env_id: str):
    """The class a registered id builds (imported, no env is built)."""
    import gymnasium as gym
    from gymnasium.envs.registration import load_env_creator

    import mtg_envs  # noqa: F401  (registers the ids)

    return load_env_creator(gym.spec(env_id).entry_point)


def env_dataset(env_id: str) -> str | None:
    """The example dataset an id's default reference comes from (class ``dataset``), or None."""
    return getattr(env_class(env_id), "dataset", None)


def env_kinds(env_id: str) -> tuple[str, str]:
    """``(task_family, model_kind)`` of a registered mtg_envs id, from its class: the
    family ``"pendulum"`` or ``"gait"``, the model ``"TD"`` or ``"MTG"`` (no env is built)."""
    cls = env_class(env_id)
    family, kind = getattr(cls, "task_family", None), getattr(cls, "model_kind", None)
    if family is None or kind is None:
        raise ValueError(f"{env_id} is not an mtg_envs environment (its class "
                         f"{getattr(cls, '__name__', cls)} names no task_family/model_kind)")
    return family, kind
