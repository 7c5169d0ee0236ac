"""Gymnasium environments of mtg_envs (registered by ``import mtg_envs``)."""

from .base import MTGMujocoEnv
from .pendulum import PRESETS_DEG, PendulumMTGEnv, PendulumTorqueEnv

__all__ = ["MTGMujocoEnv", "PRESETS_DEG", "PendulumMTGEnv", "PendulumTorqueEnv"]
