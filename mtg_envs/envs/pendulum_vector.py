"""The pendulum envs batched: N simulations stepped in C threads behind Gymnasium's vector API.

``gym.make_vec("mtg_envs/PendulumMTG-v1", num_envs=N)`` (the ids' default
``vectorization_mode="vector_entry_point"``) builds a :class:`PendulumVectorEnv`: the
single env's model (for MTGs the one with the ``mtg_envs.mtg`` plugin actuators,
:mod:`mtg_envs.plugin`), N simulations of it in one :class:`mujoco.batch.Batch`, and the
task (draws of start and goal, observation, Table 1's running cost, the goal term) on
all N at once in numpy. The running cost integrates over the physics steps, so an env
step is ``frame_skip`` batch calls of one physics step each (the single env reads the
torques and accelerations after each ``mj_step`` too).

Results are those of N single envs ``gym.make(id, mtg_backend="plugin")`` (for the
torque-driven id the single env as it is) reset with seeds ``seed, seed + 1, ...`` and
stepped with the same actions (tested): observations, rewards, the ``cost_*`` and
``reward_*`` terms, terminations at the horizon and truncations at
``max_episode_steps``. ``reset(options=...)`` applies the options (``preset``,
``q_ini``, ``q_fin``, ``horizon``) to every simulation; an autoreset draws as a reset
without options does. ``info["task"]`` holds every simulation's current ``q_ini``,
``q_fin`` (rad) and ``horizon`` (s); same-step autoreset as the gait vector env
(``final_obs``, ``final_info`` with the ended episode's last step's info and task).
"""

from __future__ import annotations

import numpy as np

from .batched import BatchedVectorEnv, batched_class
from .pendulum import PendulumMTGEnv, PendulumTorqueEnv


class PendulumVectorEnv(BatchedVectorEnv):
    """N pendulum envs of one kind in one :class:`mujoco.batch.Batch`.

    Args:
        num_envs: number of simulations.
        max_episode_steps: truncation horizon, as the id's TimeLimit (default 100).
        nthread: threads of the batch (default: one per CPU, at most ``num_envs``).
        **kwargs: the single env's constructor kwargs (MTGs: ``mtg_backend`` is the
            plugin's; asking for another raises; no ``render_mode``).
    """

    def __init__(self, num_envs: int = 1, max_episode_steps: int = 100,
                 nthread: int | None = None, **kwargs):
        if kwargs.get("render_mode") is not None:
            raise ValueError("the vector env does not render: use vectorization_mode='sync' "
                             "for render_mode")
        if self.env_class.model_kind == "MTG" and kwargs.setdefault(
                "mtg_backend", "plugin") not in ("plugin", "auto"):
            raise ValueError("the vector env runs the MTG plugin only: mtg_backend must be "
                             f"'plugin', got {kwargs['mtg_backend']!r} (use "
                             "vectorization_mode='sync' for the Python backends)")
        super().__init__(num_envs, max_episode_steps, nthread, kwargs)
        env = self.template
        self._qacc = self.batch.bind("qacc")
        n = self.num_envs
        self._q_ini, self._q_fin = np.zeros(n), np.zeros(n)
        self._horizon, self._steps_left = np.zeros(n), np.zeros(n, int)
        self._episode = dict(env._task)  # the task of reset()'s options, for every env
        self._draw = env._task_range is not None
        self._mtg = env.actuation
        self._excitation = np.zeros((n, 2))  # the MTG actions held over the env step
        if self._mtg is not None:
            m = env.model
            self._mtg_ctrl = m.actuator_ctrladr[self._mtg.actuator_ids]
            self._act_adr = m.actuator_actadr[self._mtg.actuator_ids]
            self._reserve_id = env._reserve_id
        self._obs = None

    # --- reset -----------------------------------------------------------------------
    def _reset_envs(self, ids, seeds=None):
        env, task = self.template, self._episode
        self._reset_batch(ids)
        noise = env._reset_noise_scale
        low, high = env._q_limits
        for k, i in enumerate(ids):  # each env's draws in the single env's order
            rng = self._rng(i, None if seeds is None else seeds[k])
            q_ini, q_fin = task["q_ini"], task["q_fin"]
            if self._draw:
                q_ini, q_fin = (float(v) for v in rng.uniform(*env._task_range, 2))
            qpos, qvel = np.array([q_ini]), np.zeros(1)
            if noise > 0:
                qpos = qpos + rng.uniform(-noise, noise, size=1)
                qvel = qvel + rng.uniform(-noise, noise, size=1)
            self._qpos[i], self._qvel[i] = np.clip(qpos, low, high), qvel
            self._q_ini[i], self._q_fin[i] = q_ini, q_fin
        self._horizon[ids] = task["horizon"]
        self._steps_left[ids] = round(task["horizon"] / env.dt)
        self._elapsed[ids] = 0
        self._ctrl[ids] = 0.0
        if self._mtg is not None:
            self._act[ids] = 0.0
            self._excitation[ids] = 0.0

    def _observe(self, ids=slice(None)):
        env = self.template
        obs = np.column_stack([self._qpos[ids, 0], self._qvel[ids, 0], self._q_fin[ids],
                               self._steps_left[ids] * env.dt])
        if env.observation_structure["activation"]:
            obs = np.hstack([obs, self._act[ids][:, self._act_adr]])
        return obs

    def _task_info(self) -> dict:
        return {"q_ini": self._q_ini.copy(), "q_fin": self._q_fin.copy(),
                "horizon": self._horizon.copy()}

    def reset(self, *, seed=None, options=None):
        """Reset every env; ``seed`` an int (env i gets ``seed + i``) or a list;
        ``options`` as the single env's, for all of them."""
        seeds = self._seeds(seed)
        env = self.template
        self._episode = env._episode_task(options)  # checked before any state changes
        self._draw = (env._task_range is not None
                      and not {"preset", "q_ini", "q_fin"} & set(options or {}))
        self._reset_envs(np.arange(self.num_envs), seeds)
        self._started = True
        self._obs = self._observe()
        return self._obs.copy(), {"task": self._task_info()}

    # --- step ------------------------------------------------------------------------
    def _substeps(self, a):
        """``frame_skip`` physics steps under actions ``a``; the step's cost terms (each
        integrated over the physics steps, as the single env's) and mean torques."""
        env = self.template
        h, k = env.model.opt.timestep, env.frame_skip
        if self._mtg is None:
            self._ctrl[:, 0] = a[:, 0]
            tau, qacc = np.empty((k, self.num_envs)), np.empty((k, self.num_envs))
            for s in range(k):
                self.batch.step(nstep=1)
                tau[s], qacc[s] = self._force[:, 0], self._qacc[:, 0]
            costs = {"torque": h * 0.1 * np.einsum("sn,sn->n", tau, tau),
                     "qacc": h * 0.01 * np.einsum("sn,sn->n", qacc, qacc)}
            return costs, {"tau": tau.mean(axis=0)}
        self._excitation[:] = a[:, :2]
        self._ctrl[:, self._mtg_ctrl] = self._excitation
        self._ctrl[:, self._reserve_id] = a[:, 2] if env._reserve else 0.0
        dynamics = self._mtg.activation_dynamics
        tau = np.empty((k, self.num_envs, 3))   # flexor, extensor, reserve
        act = np.empty((k, self.num_envs, 2))   # the activations each physics step used
        for s in range(k):
            act[s] = self._act[:, self._act_adr] if dynamics else self._excitation
            self.batch.step(nstep=1)
            tau[s, :, :2] = self._mtg.torque_of(self._force)
            tau[s, :, 2] = self._ctrl[:, self._reserve_id]
        net = tau.sum(axis=2)
        costs = {"torque": h * 0.1 * np.einsum("sn,sn->n", net, net),
                 "activation": h * np.einsum("snj,snj->n", act, act),
                 "reserve": h * np.einsum("sn,sn->n", tau[:, :, 2], tau[:, :, 2])}
        mean = tau.mean(axis=0)
        return costs, {"tau": mean.sum(axis=1), "tau_flexor": mean[:, 0],
                       "tau_extensor": mean[:, 1], "tau_reserve": mean[:, 2],
                       "activation": (self._act[:, self._act_adr] if dynamics
                                      else self._excitation).copy()}

    def step(self, actions):
        env = self.template
        a = self._checked_actions(actions)
        warn0 = self._warnings()
        with np.errstate(invalid="ignore", over="ignore"):
            costs, torques = self._substeps(a)
        diverged = self._diverged(warn0)
        self._steps_left -= 1
        self._elapsed += 1
        terminated = (self._steps_left == 0) | diverged
        q, qdot = self._qpos[:, 0], self._qvel[:, 0]
        with np.errstate(invalid="ignore", over="ignore"):
            goal = np.where(terminated & ~diverged, -env._goal_weight * (
                (q - self._q_fin) ** 2 + env._goal_velocity_weight * qdot ** 2), 0.0)
        # a diverged simulation's terms are 0 (no cost of a NaN state can be computed)
        costs = {k: np.where(diverged, 0.0, v) for k, v in costs.items()}
        running = sum(costs.values())
        reward = -running + goal
        info = {**{f"cost_{k}": v for k, v in costs.items()},
                "reward_goal": goal, "reward_running": -running,
                **{k: np.where(diverged.reshape((-1,) + (1,) * (v.ndim - 1)), 0.0, v)
                   for k, v in torques.items()}}
        obs = self._observe()
        obs[diverged] = self._obs[diverged]  # the last finite observation
        truncated = self._elapsed >= self.max_episode_steps
        done = np.flatnonzero(terminated | truncated)
        if len(done):
            task = self._task_info()
            final = []
            for i in done:
                last = {k: v[i] for k, v in info.items()}
                last["task"] = {k: float(v[i]) for k, v in task.items()}
                if diverged[i]:
                    last["termination"] = "non-finite state"
                final.append(last)
            self._autoreset(done, obs, info, final)
        info["task"] = self._task_info()
        self._obs = obs
        return obs.copy(), reward, terminated, truncated, info


PendulumTorqueVectorEnv = batched_class(PendulumVectorEnv, PendulumTorqueEnv, __name__)
PendulumMTGVectorEnv = batched_class(PendulumVectorEnv, PendulumMTGEnv, __name__)
