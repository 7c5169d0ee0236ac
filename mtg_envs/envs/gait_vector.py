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

import numpy as np

from .batched import BatchedVectorEnv, batched_class
from .gait_task import TERMINATIONS, mean_square


class GaitVectorEnv(BatchedVectorEnv):
    """N gait envs of one kind in one :class:`mujoco.batch.Batch`.

    Args:
        num_envs: number of simulations.
        max_episode_steps: truncation horizon, as the id's TimeLimit (default 1000).
        nthread: threads of the batch (default: one per CPU, at most ``num_envs``).
        **kwargs: the single env's constructor kwargs (the MTG and contact backends are
            the plugins'; asking for another raises).
    """

    def __init__(self, num_envs: int = 1, max_episode_steps: int = 1000,
                 nthread: int | None = None, **kwargs):
        for key, plugin in (("mtg_backend", "plugin"), ("contact_backend", "plugin")):
            if kwargs.setdefault(key, plugin) not in (plugin, "auto"):
                raise ValueError(f"the vector env runs the MuJoCo plugins only: {key} must "
                                 f"be 'plugin', got {kwargs[key]!r} (use "
                                 "vectorization_mode='sync' for the Python backends)")
        if self.env_class.model_kind == "TD":
            kwargs.pop("mtg_backend")
        if kwargs.get("contact", "smooth") != "smooth":
            kwargs.pop("contact_backend")
        super().__init__(num_envs, max_episode_steps, nthread, kwargs)
        env = self.template  # model, task, spaces, action map
        if not env._whole_steps:
            raise ValueError("this configuration needs Python between physics steps; the "
                             "vector env cannot batch it")
        self.task = env.task
        b = self.batch
        self._xpos, self._passive = b.bind("xpos"), b.bind("qfrc_passive")
        m = env.model
        self._mtg = env.actuation
        self._act_adr = (np.zeros(0, int) if self._mtg is None
                         else m.actuator_actadr[self._mtg.actuator_ids])
        self._dynamics = self._mtg is not None and self._mtg.activation_dynamics
        self._steps = np.zeros(self.num_envs, int)      # absolute step index (reference)
        self._n = np.zeros(self.num_envs, int)
        self._sq_q = np.zeros((self.num_envs, m.nq))
        self._sq_tau = np.zeros((self.num_envs, 7))
        self._excitation = np.zeros((self.num_envs, env.n_mtg))
        self._obs = None

    # --- reset -----------------------------------------------------------------------
    def _reset_envs(self, ids, seeds=None, phase=None):
        task = self.task
        self._reset_batch(ids)
        for k, i in enumerate(ids):
            rng = self._rng(i, None if seeds is None else seeds[k])
            step, qpos, qvel = task.initial_state(rng, phase)
            self._steps[i] = step
            self._qpos[i], self._qvel[i] = qpos, qvel
            a0 = self.template.initial_activation_at(step)  # None: the batch reset's zeros
            if a0 is not None:
                self._act[i, self._act_adr] = a0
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

    def _observe(self, ids=slice(None), frames=None, act=None):
        """Observations of simulations ``ids`` (``frames``, ``act``: theirs, if known)."""
        if frames is None:
            frames = self.task.frames(self._steps[ids])
        if act is None:
            act = self._activation(ids)
        return self.task.observe(self._qpos[ids], self._qvel[ids], act, frames)

    def reset(self, *, seed=None, options=None):
        """Reset every env; ``seed`` an int (env i gets ``seed + i``) or a list."""
        seeds = self._seeds(seed)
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
        env, task = self.template, self.task
        effort, assist = self._controls(self._checked_actions(actions))
        warn0 = self._warnings()
        self.batch.step(nstep=env.frame_skip)
        act = self._activation()
        if effort is None:
            effort = mean_square(act)
        self._steps += 1
        self._elapsed += 1
        diverged = self._diverged(warn0)
        any_diverged = diverged.any()  # the common case, none, skips the masks below
        feet = self._xpos[:, self.task.ref.foot_ids]
        frames = task.frames(self._steps)
        with np.errstate(invalid="ignore", over="ignore"):
            reward, terms, dq, codes = task.evaluate(self._qpos, self._qvel, feet, frames,
                                                     effort, assist)
        ok = ~diverged if any_diverged else slice(None)
        self._n[ok] += 1
        self._sq_q[ok] += (dq * dq)[ok]
        if task.tau_ref is not None:
            tau = env._actuated_joint_torque_of(self._force)
            if getattr(env, "_damping", False):
                tau = tau + self._passive[:, env._joint_dofs]
            self._sq_tau[ok] += task.torque_error_sq(tau, frames)[ok]
        terminated = (codes != 0) | diverged
        obs = self._observe(frames=frames, act=act)
        if any_diverged:
            reward = np.where(diverged, 0.0, reward)
            obs[diverged] = self._obs[diverged]  # the last finite observation
            info = {f"reward_{k}": np.where(diverged, 0.0, v) for k, v in terms.items()}
        else:
            info = {f"reward_{k}": v for k, v in terms.items()}
        truncated = (~terminated & task.ended(self._steps)) | (self._elapsed
                                                                >= self.max_episode_steps)
        info["phase"] = task.phase(self._steps, frames)
        done = np.flatnonzero(terminated | truncated)
        if len(done):
            self._autoreset(done, obs, info, [
                {"termination": "non-finite state" if diverged[i]
                 else TERMINATIONS[int(codes[i])], "episode_statistics": self.episode_statistics(i)}
                for i in done])
        self._obs = obs
        return obs.copy(), reward, terminated, truncated, info

    def episode_statistics(self, i: int) -> dict:
        """Env ``i``'s statistics of its episode so far (as the single env's)."""
        return self.task.statistics(self._n[i], self._sq_q[i],
                                    self._sq_tau[i] if self.task.tau_ref is not None else None)


def _classes():
    from .gait_run import GaitRunMTGEnv, GaitRunTorqueEnv
    from .gait_track import GaitTrackMTGEnv, GaitTrackTorqueEnv

    return [batched_class(GaitVectorEnv, c, __name__) for c in (GaitTrackTorqueEnv, GaitTrackMTGEnv, GaitRunTorqueEnv,
                                 GaitRunMTGEnv)]


(GaitTrackTorqueVectorEnv, GaitTrackMTGVectorEnv, GaitRunTorqueVectorEnv,
 GaitRunMTGVectorEnv) = _classes()
