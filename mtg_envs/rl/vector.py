"""stable-baselines3 on the batched envs: a ``VecEnv`` over a Gymnasium vector env.

:class:`BatchVecEnv` adapts :class:`~mtg_envs.envs.batched.BatchedVectorEnv` (gait and
pendulum)
(``AutoresetMode.SAME_STEP``) to SB3's ``VecEnv`` conventions: ``dones`` are
``terminated | truncated``, an ended env's last observation is
``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` says a
truncation, seeds given by ``seed()`` apply at the next reset (``seed + i``, as
``DummyVecEnv`` seeds its envs). With ``rescale``, actions in [-1, 1] are mapped
affinely onto the action space (as ``RescaleAction`` does for the single envs).
Wrap it in ``VecMonitor`` for episode returns and lengths.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv


class BatchVecEnv(VecEnv):
    """SB3's view of a Gymnasium vector env with same-step autoreset.

    Args:
        venv: the vector env (e.g. ``gym.make_vec("mtg_envs/GaitTrackMTG-v1", 16)``).
        rescale: actions in [-1, 1] (mapped onto the single action space's bounds).
    """

    def __init__(self, venv, rescale: bool = False):
        space = venv.single_action_space
        self._low, self._high = space.low.astype(np.float64), space.high.astype(np.float64)
        self.rescale = bool(rescale)
        if self.rescale:
            space = gym.spaces.Box(-1.0, 1.0, shape=space.shape, dtype=np.float32)
        self.venv = venv  # before VecEnv.__init__, which asks for render_mode
        self._actions = None
        super().__init__(venv.num_envs, venv.single_observation_space, space)

    def _env_actions(self, actions):
        a = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, -1)
        if not self.rescale:
            return a
        return self._low + (np.clip(a, -1.0, 1.0) + 1.0) * 0.5 * (self._high - self._low)

    def reset(self):
        seeds = [s for s in self._seeds if s is not None]
        obs, _ = self.venv.reset(seed=self._seeds if seeds else None)
        self._reset_seeds()
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs

    def step_async(self, actions) -> None:
        self._actions = self._env_actions(actions)

    def step_wait(self):
        obs, reward, terminated, truncated, info = self.venv.step(self._actions)
        dones = terminated | truncated
        infos = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            infos[i].update(info["final_info"][i])
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.venv, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name, value, indices=None) -> None:
        raise AttributeError(f"BatchVecEnv cannot set {attr_name!r} per env")

    def env_method(self, method_name, *args, indices=None, **kwargs):
        raise AttributeError(f"BatchVecEnv has no per-env method {method_name!r}")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._get_indices(indices))
