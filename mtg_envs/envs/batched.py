"""What the batched envs share: N simulations of one model in a :class:`mujoco.batch.Batch`.

:class:`BatchedVectorEnv` is the base of the vector envs of :mod:`~mtg_envs.envs.gait_vector`
and :mod:`~mtg_envs.envs.pendulum_vector`: it builds the single env of the id once (its
model, spaces and task settings: the *template*), N persistent simulations of its model
(one MjData each, stepped on ``nthread`` C threads, bit-identical to a loop over N
MjData), and does the bookkeeping every batched env needs: seeds per simulation, the
checks of a batch of actions, MuJoCo's divergence warnings, and Gymnasium's same-step
autoreset (``final_obs``, ``final_info`` and their masks).
"""

from __future__ import annotations

import os

import mujoco
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from mujoco.batch import Batch

from ..checks import positive_int
from .base import _INSTABILITY_WARNINGS


class BatchedVectorEnv(VectorEnv):
    """N envs of one kind in one :class:`mujoco.batch.Batch` (subclasses set ``env_class``).

    Args:
        num_envs: number of simulations.
        max_episode_steps: truncation horizon, as the id's TimeLimit.
        nthread: threads of the batch (default: one per CPU, at most ``num_envs``).
        template_kwargs: the single env's constructor kwargs.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}
    env_class: type = None

    def __init__(self, num_envs, max_episode_steps, nthread, template_kwargs):
        self.num_envs = positive_int("num_envs", num_envs)
        self.max_episode_steps = positive_int("max_episode_steps", max_episode_steps)
        self.template = env = self.env_class(**template_kwargs)
        self.single_observation_space = env.observation_space
        self.single_action_space = env.action_space
        self.observation_space = batch_space(env.observation_space, self.num_envs)
        self.action_space = batch_space(env.action_space, self.num_envs)
        self.render_mode = None
        if nthread is None:
            nthread = min(self.num_envs, os.cpu_count() or 1)
        # persistent: one MjData per simulation, as N single envs have (nothing a step
        # leaves in an MjData outside the state rows can pass between simulations)
        self.batch = b = Batch(env.model, self.num_envs, positive_int("nthread", nthread),
                               persistent=True)
        self._qpos, self._qvel, self._ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self._act, self._force = b.bind("act"), b.bind("actuator_force")
        self._rngs = [None] * self.num_envs
        self._elapsed = np.zeros(self.num_envs, int)    # steps in this episode
        self._warned = None  # _warnings' value since the last step or reset (None: unread)
        self._started = False

    def _seeds(self, seed):
        """``reset(seed=...)``'s seeds per simulation (``seed + i``, a list, or None)."""
        if isinstance(seed, (int, np.integer)):
            return [int(seed) + i for i in range(self.num_envs)]
        if seed is None:
            return None
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed must be an int or {self.num_envs} seeds, got {len(seeds)}")
        return seeds

    def _rng(self, i, seed):
        """Simulation ``i``'s generator, re-seeded when ``seed`` is given (as Env.reset)."""
        if seed is not None or self._rngs[i] is None:
            self._rngs[i] = seeding.np_random(seed)[0]
        return self._rngs[i]

    def _checked_actions(self, actions) -> np.ndarray:
        """The batch of actions as float64, clipped to the action space (the single env's
        rule); wrong shapes and non-finite values raise ``ValueError``."""
        if not self._started:
            raise RuntimeError("step() was called before reset(): call reset() first")
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(f"actions have shape {a.shape}, expected {self.action_space.shape}")
        if not np.isfinite(a).all():
            bad = np.flatnonzero(~np.isfinite(a).all(axis=1)).tolist()
            raise ValueError(f"actions must be finite; envs {bad} got NaN or inf")
        return np.minimum(np.maximum(a, self.template._action_low), self.template._action_high)

    def _warnings(self) -> np.ndarray:
        """Per simulation, MuJoCo's count of the warnings that mean a diverged step (as of
        the last step or reset: read once per step, by :meth:`_diverged`)."""
        if self._warned is None:
            # the batch's warning rows are (lastinfo, number), as MjData.warning's fields
            self._warned = self.batch.warning[:, _INSTABILITY_WARNINGS, 1].sum(axis=1)
        return self._warned

    def _reset_batch(self, ids) -> None:
        """Reset simulations ``ids`` to the model's defaults (state rows, warnings)."""
        self.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE.value)
        self._warned = None

    def _diverged(self, warnings_before) -> np.ndarray:
        """Per simulation, whether the steps since ``warnings_before`` diverged."""
        self._warned = None  # the steps since changed them
        # a NaN or inf anywhere in a row makes its sum non-finite (so would finite values
        # near 1e308, far past MuJoCo's own divergence warning at 1e10)
        return ((self._warnings() != warnings_before)
                | ~np.isfinite(self._qpos.sum(axis=1) + self._qvel.sum(axis=1)))

    def _autoreset(self, done, obs, info, final_infos):
        """Gymnasium's same-step autoreset of the simulations ``done``: their last
        observations and ``final_infos`` (one dict each) into ``info``, then
        :meth:`_reset_envs` and their first observations into ``obs``."""
        mask = np.zeros(self.num_envs, bool)
        mask[done] = True
        final_info = np.empty(self.num_envs, dtype=object)
        final_info[done] = final_infos
        info["final_obs"] = np.where(mask[:, None], obs, 0.0)
        info["_final_obs"] = mask
        info["final_info"] = final_info
        info["_final_info"] = mask
        self._reset_envs(done)
        obs[done] = self._observe(done)

    def close_extras(self, **kwargs):
        self.template.close()


def batched_class(base: type, env_class: type, module: str) -> type:
    """The vector env class of ``env_class`` (``<Name>VectorEnv``, a subclass of ``base``)."""
    return type(f"{env_class.__name__[:-3]}VectorEnv", (base,),
                {"env_class": env_class, "__module__": module,
                 "__doc__": f"{env_class.__name__} batched (see :class:`{base.__name__}`)."})
