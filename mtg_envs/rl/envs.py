"""The environments an agent sees: a configuration's env, wrapped, vectorised, normalised.

Per environment (innermost first): the registered env with the configuration's kwargs
(and Gymnasium's ``TimeLimit`` where it is registered with one), then optionally
:class:`ReciprocalActivation` (``action_wrapper = "reciprocal"``), then either
:class:`~mtg_envs.rl.feedforward.FeedforwardResidual` (warm start) or
``RescaleAction`` to [-1, 1] (``rescale_actions``), then ``Monitor`` (episode returns
and lengths for the logs). Vectorised in-process (``DummyVecEnv``: on 2 cores it beats
subprocesses), then ``VecNormalize`` where the configuration asks for it; its
statistics are saved beside the model and reloaded, frozen, for evaluation.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from .config import TrainConfig


class ReciprocalActivation(gym.ActionWrapper):
    """One net command per MTG pair instead of two activations: ``n`` in [-1, 1] gives
    the flexor ``max(n, 0)`` and the extensor ``max(-n, 0)``; further actions (reserve,
    assist) pass through. A policy parametrisation, not another problem: it excludes
    co-contraction, which costs activation and which the pendulum's optimum does not use
    (the MTG OCP's activations never overlap), but also the stiffness co-contraction
    gives. The environment, its dynamics and its rewards are unchanged."""

    def __init__(self, env):
        super().__init__(env)
        base = env.unwrapped
        self.n_pairs = base.n_mtg // 2
        if self.n_pairs == 0:
            raise ValueError(f"{env.spec.id if env.spec else env}: reciprocal activation needs "
                             "MTGs")
        low, high = env.action_space.low, env.action_space.high
        rest = slice(2 * self.n_pairs, None)
        self.action_space = gym.spaces.Box(
            np.r_[-np.ones(self.n_pairs), low[rest]].astype(np.float32),
            np.r_[np.ones(self.n_pairs), high[rest]].astype(np.float32))

    def action(self, action):
        a = np.asarray(action, dtype=np.float64)
        n = np.clip(a[:self.n_pairs], -1.0, 1.0)
        pairs = np.column_stack([np.maximum(n, 0.0), np.maximum(-n, 0.0)]).ravel()
        return np.r_[pairs, a[self.n_pairs:]]

    def reverse_action(self, action):
        """The command of the env's activations ``action`` (flexor, extensor per pair, then
        the rest): ``a_flexor - a_extensor``, exact where a pair does not co-contract."""
        u = np.asarray(action, dtype=np.float64)
        n = self.n_pairs
        return np.r_[u[0:2 * n:2] - u[1:2 * n:2], u[2 * n:]]


WRAPPERS = {"reciprocal": ReciprocalActivation}


def make_base_env(config: TrainConfig, *, evaluation=False, render_mode=None) -> gym.Env:
    """``config``'s environment as ``gym.make`` gives it, without the training wrappers."""
    kwargs = config.eval_kwargs() if evaluation else dict(config.env_kwargs)
    if render_mode is not None:
        kwargs["render_mode"] = render_mode
    return gym.make(config.env_id, **_env_kwargs(kwargs))


def make_single_env(config: TrainConfig, *, evaluation=False, feedforward=None,
                    render_mode=None):
    """One wrapped environment of ``config`` (``evaluation``: its eval kwargs)."""
    from stable_baselines3.common.monitor import Monitor

    env = make_base_env(config, evaluation=evaluation, render_mode=render_mode)
    if config.action_wrapper:
        env = WRAPPERS[config.action_wrapper](env)
    if config.warm_start:
        from .feedforward import FeedforwardResidual

        if feedforward is None:
            raise ValueError(f"{config.name}: a warm-started config needs its feedforward")
        env = FeedforwardResidual(env, feedforward, config.warm_start.get("residual_scale", 0.3))
    elif config.rescale_actions and _asymmetric(env.action_space):
        env = gym.wrappers.RescaleAction(env, np.float32(-1.0), np.float32(1.0))
    return Monitor(env)


def _asymmetric(space) -> bool:
    return not (np.all(space.low == -1.0) and np.all(space.high == 1.0))


def _env_kwargs(kwargs: dict) -> dict:
    """TOML has no tuples: lists become tuples (ranges, reference_steps)."""
    return {k: tuple(v) if isinstance(v, list) else v for k, v in kwargs.items()}


def make_feedforward(config: TrainConfig):
    """The OCP feedforward table of a warm-started config (None otherwise)."""
    if not config.warm_start:
        return None
    from .feedforward import ocp_feedforward

    env = make_base_env(config)
    try:
        return ocp_feedforward(env)
    finally:
        env.close()


def make_vec_env(config: TrainConfig, seed: int, *, n_envs=None, evaluation=False,
                 feedforward=None):
    """``n_envs`` (default the config's) seeded environments in a DummyVecEnv, or with
    ``vec_env = "batch"`` in one batched vector env (:mod:`mtg_envs.rl.vector`; training
    only: evaluation always steps single envs)."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    n = config.n_envs if n_envs is None else n_envs
    if config.vec_env == "batch" and not evaluation:
        from stable_baselines3.common.vec_env import VecMonitor

        from .vector import BatchVecEnv

        venv = gym.make_vec(config.env_id, num_envs=n, **_env_kwargs(config.env_kwargs))
        space = venv.single_action_space
        venv = VecMonitor(BatchVecEnv(venv, rescale=config.rescale_actions
                                      and _asymmetric(space)))
        venv.seed(seed)
        return venv

    def factory(rank):
        def make():
            env = make_single_env(config, evaluation=evaluation, feedforward=feedforward)
            env.reset(seed=seed + rank)
            env.action_space.seed(seed + rank)
            return env
        return make

    venv = DummyVecEnv([factory(i) for i in range(n)])
    venv.seed(seed)
    return venv


def normalize(venv, config: TrainConfig, stats_path=None, training=True):
    """Wrap ``venv`` in VecNormalize per ``config`` (loading ``stats_path`` if given)."""
    from stable_baselines3.common.vec_env import VecNormalize

    if not (config.normalize_obs or config.normalize_reward):
        return venv
    if stats_path is not None:
        venv = VecNormalize.load(stats_path, venv)
    else:
        venv = VecNormalize(venv, norm_obs=config.normalize_obs,
                            norm_reward=config.normalize_reward, gamma=config.gamma)
    venv.training = training
    if not training:
        venv.norm_reward = False
    return venv
