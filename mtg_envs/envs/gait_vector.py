"""The gait envs batched: N simulations stepped in C threads behind Gymnasium's vector API.

``gym.make_vec("mtg_envs/GaitTrackMTG-v1", num_envs=N)`` (the ids' default
``vectorization_mode="vector_entry_point"``) builds a :class:`GaitVectorEnv`: one model
with the MTGs and the smooth contact as MuJoCo plugins (:mod:`mtg_envs.plugin`), N
simulations of it in a persistent :class:`mujoco.batch.Batch` (one MjData each; each env
step one call, all N simulations on ``nthread`` threads, bit-identical to a loop over N
MjData), and the
task's observation, reward, termination and statistics on all N at once in numpy
(:mod:`mtg_envs.envs.gait_task`, the code the single envs run).

Results are those of N single envs ``gym.make(id, mtg_backend="plugin")`` (the plugin
backends are the vector env's only ones) reset with seeds ``seed, seed + 1, ...``,
stepped with the same actions and reset when they end (tested): the same observations,
rewards, terminations and truncations (``max_episode_steps`` as Gymnasium's TimeLimit).

Autoreset: ``AutoresetMode.SAME_STEP``: an env that ends is reset in the same step; the
step returns the reset observation, and ``info["final_obs"]`` / ``info["final_info"]``
(with their masks ``_final_obs`` / ``_final_info``) hold the ended episode's last
observation and info (``termination``, ``episode_statistics``). ``info`` of every step
holds per env the ``reward_*`` terms and ``phase``.
"""

from __future__ import annotations

import mujoco
from mujoco.batch import Batch
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .base import _INSTABILITY_WARNINGS
from .gait_task import TERMINATIONS, mean_square


class GaitVectorEnv(VectorEnv):
    """N gait envs of one kind in one :class:`mujoco.batch.Batch`.

    Args:
        num_envs: number of simulations.
        max_episode_steps: truncation horizon, as the id's TimeLimit (default 1000).
        nthread: threads of the batch (default: one per CPU, at most ``num_envs``).
        **kwargs: the single env's constructor kwargs (the MTG and contact backends are
            the plugins'; asking for another raises).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP}
    env_class: type = None  # set by the subclasses at the end of this module

    def __init__(self, num_envs: int = 1, max_episode_steps: int = 1000,
                 nthread: int | None = None, **kwargs):
        import os

        from ..checks import positive_int

        self.num_envs = positive_int("num_envs", num_envs)
        self.max_episode_steps = positive_int("max_episode_steps", max_episode_steps)
        for key, plugin in (("mtg_backend", "plugin"), ("contact_backend", "plugin")):
            if kwargs.setdefault(key, plugin) != plugin:
                raise ValueError(f"the vector env runs the MuJoCo plugins only: {key} must "
                                 f"be 'plugin', got {kwargs[key]!r} (use "
                                 "vectorization_mode='sync' for the Python backends)")
        if self.env_class.model_kind == "TD":
            kwargs.pop("mtg_backend")
        if kwargs.get("contact", "smooth") != "smooth":
            kwargs.pop("contact_backend")
        self.template = env = self.env_class(**kwargs)  # model, task, spaces, action map
        if not env._whole_steps:
            raise ValueError("this configuration needs Python between physics steps; the "
                             "vector env cannot batch it")
        self.task = env.task
        self.single_observation_space = env.observation_space
        self.single_action_space = env.action_space
        self.observation_space = batch_space(env.observation_space, self.num_envs)
        self.action_space = batch_space(env.action_space, self.num_envs)
        self.render_mode = None
        if nthread is None:
            nthread = min(self.num_envs, os.cpu_count() or 1)
        # persistent: one MjData per simulation, as N single envs have (nothing a step
        # leaves in an MjData outside the state rows can pass between simulations)
        self.batch = Batch(env.model, self.num_envs, positive_int("nthread", nthread),
                           persistent=True)
        b = self.batch
        self._qpos, self._qvel, self._ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self._act = b.bind("act")
        self._xpos, self._force = b.bind("xpos"), b.bind("actuator_force")
        self._passive = b.bind("qfrc_passive")
        m = env.model
        self._mtg = env.actuation
        self._act_adr = (np.zeros(0, int) if self._mtg is None
                         else m.actuator_actadr[self._mtg.actuator_ids])
        self._dynamics = self._mtg is not None and self._mtg.activation_dynamics
        self._steps = np.zeros(self.num_envs, int)      # absolute step index (reference)
        self._elapsed = np.zeros(self.num_envs, int)    # steps in this episode
        self._n = np.zeros(self.num_envs, int)
        self._sq_q = np.zeros((self.num_envs, m.nq))
        self._sq_tau = np.zeros((self.num_envs, 7))
        self._excitation = np.zeros((self.num_envs, env.n_mtg))
        self._rngs = [None] * self.num_envs
        self._obs = None
        self._started = False

    # --- reset -----------------------------------------------------------------------
    def _reset_envs(self, ids, seeds=None, phase=None):
        b, task = self.batch, self.task
        b.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE.value)
        for k, i in enumerate(ids):
            seed = None if seeds is None else seeds[k]
            if seed is not None or self._rngs[i] is None:
                self._rngs[i] = seeding.np_random(seed)[0]
            step, qpos, qvel = task.initial_state(self._rngs[i], phase)
            self._steps[i] = step
            self._qpos[i], self._qvel[i] = qpos, qvel
        self._elapsed[ids] = 0
        self._n[ids] = 0
        self._sq_q[ids] = 0.0
        self._sq_tau[ids] = 0.0
        self._excitation[ids] = 0.0

    def _activation(self, ids=slice(None)):
        if self._mtg is None:
            return np.zeros((len(self._steps[ids]), 0))
        if self._dynamics:
            return self._act[ids][:, self._act_adr]
        return self._excitation[ids]

    def _observe(self, ids=slice(None), frames=None):
        if frames is None:
            frames = self.task.frames(self._steps[ids])
        return self.task.observe(self._qpos[ids], self._qvel[ids], self._activation(ids),
                                 frames)

    def reset(self, *, seed=None, options=None):
        """Reset every env; ``seed`` an int (env i gets ``seed + i``) or a list."""
        if isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        elif seed is None:
            seeds = None
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be an int or {self.num_envs} seeds, got "
                                 f"{len(seeds)}")
        phase = None
        if options:
            unknown = set(options) - {"phase"}
            if unknown:
                raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: ['phase']")
            phase = options.get("phase")
        self._reset_envs(np.arange(self.num_envs), seeds, phase)
        self._started = True
        self._obs = self._observe()
        return self._obs.copy(), {"phase": self.task.phase(self._steps)}

    # --- step ------------------------------------------------------------------------
    def _controls(self, actions):
        """Write the actions into the simulations' ctrl; the (effort, assist) mean squares."""
        env = self.template
        n = env.n_mtg
        self._ctrl[:, env._residual_ids], assist = env._residual_ctrl(
            actions[:, n:] if n else actions[:, 7:])
        if n:
            self._excitation[:] = actions[:, :n]
            self._ctrl[:, self._mtg._ctrl] = self._excitation
            return None, assist
        self._ctrl[:, env._motor_ids] = actions[:, :7] * env.peak_torque
        return mean_square(actions[:, :7]), assist

    def step(self, actions):
        if not self._started:
            raise RuntimeError("step() was called before reset(): call reset() first")
        env, task = self.template, self.task
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(f"actions have shape {a.shape}, expected {self.action_space.shape}")
        if not np.isfinite(a).all():
            bad = np.flatnonzero(~np.isfinite(a).all(axis=1)).tolist()
            raise ValueError(f"actions must be finite; envs {bad} got NaN or inf")
        a = np.clip(a, env._action_low, env._action_high)
        effort, assist = self._controls(a)
        warn0 = self.batch.warning[:, _INSTABILITY_WARNINGS, 0].sum(axis=1)
        self.batch.step(nstep=env.frame_skip)
        if effort is None:
            effort = mean_square(self._activation())
        self._steps += 1
        self._elapsed += 1
        diverged = ((self.batch.warning[:, _INSTABILITY_WARNINGS, 0].sum(axis=1) != warn0)
                    | ~np.isfinite(self._qpos).all(axis=1) | ~np.isfinite(self._qvel).all(axis=1))
        feet = self._xpos[:, self.task.ref.foot_ids]
        frames = task.frames(self._steps)
        with np.errstate(invalid="ignore", over="ignore"):
            reward, terms, dq, codes = task.evaluate(self._qpos, self._qvel, feet, frames,
                                                     effort, assist)
        ok = ~diverged
        self._n[ok] += 1
        self._sq_q[ok] += dq[ok] * dq[ok]
        if task.tau_ref is not None:
            tau = env._actuated_joint_torque_of(self._force)
            if getattr(env, "_damping", False):
                tau = tau + self._passive[:, env._joint_dofs]
            self._sq_tau[ok] += task.torque_error_sq(tau, frames)[ok]
        terminated = (codes != 0) | diverged
        reward = np.where(diverged, 0.0, reward)
        obs = self._observe(frames=frames)
        obs[diverged] = self._obs[diverged]  # the last finite observation
        truncated = (~terminated & task.ended(self._steps)) | (self._elapsed
                                                                >= self.max_episode_steps)
        info = {f"reward_{k}": np.where(diverged, 0.0, v) for k, v in terms.items()}
        info["phase"] = task.phase(self._steps)
        done = np.flatnonzero(terminated | truncated)
        if len(done):
            final_info = [None] * self.num_envs
            for i in done:
                reason = ("non-finite state" if diverged[i] else TERMINATIONS[int(codes[i])])
                final_info[i] = {"termination": reason, "episode_statistics": task.statistics(
                    self._n[i], self._sq_q[i],
                    self._sq_tau[i] if task.tau_ref is not None else None)}
            mask = np.zeros(self.num_envs, bool)
            mask[done] = True
            info["final_obs"] = np.where(mask[:, None], obs, 0.0)
            info["_final_obs"] = mask
            info["final_info"] = np.array(final_info, dtype=object)
            info["_final_info"] = mask
            self._reset_envs(done)
            obs[done] = self._observe(done)
        self._obs = obs
        return obs.copy(), reward, terminated, truncated, info

    def episode_statistics(self, i: int) -> dict:
        """Env ``i``'s statistics of its episode so far (as the single env's)."""
        return self.task.statistics(self._n[i], self._sq_q[i],
                                    self._sq_tau[i] if self.task.tau_ref is not None else None)

    def close_extras(self, **kwargs):
        self.template.close()


def _vector(env_class):
    return type(f"{env_class.__name__[:-3]}VectorEnv", (GaitVectorEnv,),
                {"env_class": env_class, "__module__": __name__,
                 "__doc__": f"{env_class.__name__} batched (see :class:`GaitVectorEnv`)."})


def _classes():
    from .gait_run import GaitRunMTGEnv, GaitRunTorqueEnv
    from .gait_track import GaitTrackMTGEnv, GaitTrackTorqueEnv

    return [_vector(c) for c in (GaitTrackTorqueEnv, GaitTrackMTGEnv, GaitRunTorqueEnv,
                                 GaitRunMTGEnv)]


(GaitTrackTorqueVectorEnv, GaitTrackMTGVectorEnv, GaitRunTorqueVectorEnv,
 GaitRunMTGVectorEnv) = _classes()
