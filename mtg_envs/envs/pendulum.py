"""The thesis' predictive pendulum task (section 3.1) as two Gymnasium environments.

``mtg_envs/PendulumTorque-v1``: one motor ``M_z`` in [-10, 10] N m (Table 1, left).
``mtg_envs/PendulumMTG-v1``: a flexor and an extensor MTG (Table 1, right), optionally
with the reserve actuator ``tau_reserve`` in [-10, 10] N m.

Task: start at rest at ``q_ini`` and be at rest at ``q_fin`` when the horizon ends.
The episode *terminates* at the horizon (it is a finite-horizon task: the time left is
part of the observation).

Reward of a step = -(running cost of Table 1 integrated over the step's physics steps)
plus, on the last step only, the goal term
``-goal_weight * ((q - q_fin)**2 + goal_velocity_weight * qdot**2)``
(rad^2 and s^2 rad^2/s^2), standing in for the optimal control problem's end constraint.

Running costs (SI units; the thesis' Table 1):

* torque-driven: ``0.1 tau**2 + 0.01 qddot**2``;
* MTG-driven: ``0.1 tau**2 + a_flexor**2 + a_extensor**2 + tau_reserve**2``, where
  ``tau`` is the net joint torque (flexor + extensor + reserve).

Observation: ``[q, qdot, q_fin, time_left]`` (rad, rad/s, rad, s), followed for the MTG
env with ``activation_dynamics=True`` by the two activations; see
``env.observation_structure``.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from gymnasium import spaces, utils

from ..assets_path import asset_path
from ..mtg import PENDULUM, MTGOptions, MTGSet
from .base import MTGMujocoEnv
from ..checks import flag, interval, real

#: The four simulations of the thesis' Figure 13: (q_ini, q_fin) in degrees.
PRESETS_DEG = {"I": (-70.0, -20.0), "II": (-20.0, -70.0), "III": (-70.0, 70.0),
               "IV": (-20.0, 70.0)}

_OPTION_KEYS = ("preset", "q_ini", "q_fin", "horizon")


def preset(name: str) -> tuple[float, float]:
    """``(q_ini, q_fin)`` in rad of the thesis' simulation ``name`` (``"I"`` ... ``"IV"``)."""
    if not isinstance(name, str):
        raise TypeError(f"preset must be a string, got {type(name).__name__}")
    try:
        q_ini, q_fin = PRESETS_DEG[name]
    except KeyError:
        raise ValueError(f"unknown preset {name!r}; choose one of {sorted(PRESETS_DEG)} "
                         "(the thesis' Figure 13)") from None
    return math.radians(q_ini), math.radians(q_fin)


class _PendulumEnv(MTGMujocoEnv):
    """Shared task logic of both pendulum environments (not registered itself).

    Args:
        xml_file: MJCF of the pendulum.
        frame_skip: physics steps (0.002 s each) per env step; default 5, dt = 0.01 s.
        preset: thesis simulation ``"I"``..``"IV"`` giving ``q_ini``/``q_fin``; default I.
        q_ini, q_fin: start and goal angles in rad, overriding the preset.
        horizon: episode duration in s (rounded to whole env steps); default 1.0.
        goal_weight, goal_velocity_weight: weights of the terminal goal term.
        reset_noise_scale: half-width of the uniform noise on the initial q (rad) and
            qdot (rad/s); default 0 (start exactly at rest at q_ini).
        task_range: ``(low, high)`` in rad, or None (default). When given, every reset
            whose options do not set the angles draws ``q_ini`` and ``q_fin``
            uniformly from it (seeded by ``reset(seed=...)``): the goal-conditioned
            task, with ``q_fin`` in the observation. Must lie inside the joint range.
        **kwargs: MujocoEnv options (render_mode, width, height, camera_name, ...).
    """

    metadata = {"render_modes": ["human", "rgb_array", "depth_array", "rgbd_tuple"]}
    task_family = "pendulum"

    def __init__(self, xml_file, frame_skip, preset, q_ini, q_fin, horizon, goal_weight,
                 goal_velocity_weight, reset_noise_scale, task_range, n_extra_obs, mtg_kwargs,
                 kwargs):
        self._task = self._resolve_task(preset, q_ini, q_fin, horizon)
        self._task_range = None if task_range is None else interval("task_range", task_range)
        self._goal_weight = real("goal_weight", goal_weight, low=0)
        self._goal_velocity_weight = real("goal_velocity_weight", goal_velocity_weight, low=0)
        self._reset_noise_scale = real("reset_noise_scale", reset_noise_scale, low=0)
        obs_space = spaces.Box(-np.inf, np.inf, shape=(4 + n_extra_obs,), dtype=np.float64)
        kwargs.setdefault("camera_name", "side")
        kwargs.setdefault("width", 480)
        kwargs.setdefault("height", 480)
        MTGMujocoEnv.__init__(self, asset_path(xml_file), frame_skip, obs_space,
                              **mtg_kwargs, **kwargs)
        low, high = self.model.jnt_range[0]
        self._q_limits = (float(low), float(high))
        self._check_task(self._task)
        if self._task_range is not None and not (low <= self._task_range[0]
                                                 and self._task_range[1] <= high):
            raise ValueError(f"task_range {self._task_range} rad must lie inside the joint "
                             f"range [{low:.4f}, {high:.4f}] rad")
        self.observation_structure = {"qpos": 1, "qvel": 1, "q_fin": 1, "time_left": 1,
                                      "activation": n_extra_obs}
        self._episode = dict(self._task)
        self._draw_task = False
        self._steps_left = 0
        self._costs: dict[str, float] = {}

    # --- task definition -------------------------------------------------------------
    @staticmethod
    def _resolve_task(preset_name, q_ini, q_fin, horizon):
        task_ini, task_fin = preset(preset_name) if preset_name is not None else (None, None)
        task = {
            "q_ini": task_ini if q_ini is None else real("q_ini", q_ini),
            "q_fin": task_fin if q_fin is None else real("q_fin", q_fin),
            "horizon": real("horizon", horizon),
        }
        if task["q_ini"] is None or task["q_fin"] is None:
            raise ValueError("give a preset or both q_ini and q_fin")
        return task

    def _check_task(self, task):
        """Angles inside the joint range, a horizon of at least one step."""
        if task["horizon"] <= 0:
            raise ValueError(f"horizon must be positive (s), got {task['horizon']}")
        low, high = self._q_limits
        for key in ("q_ini", "q_fin"):
            if not low <= task[key] <= high:
                raise ValueError(f"{key} = {task[key]:.4f} rad is outside the joint range "
                                 f"[{low:.4f}, {high:.4f}] rad")
        steps = round(task["horizon"] / self.dt)
        if steps < 1:
            raise ValueError(f"horizon {task['horizon']} s is shorter than one step "
                             f"(dt = {self.dt} s)")

    def _episode_task(self, options):
        if options is None:
            return dict(self._task)
        if not isinstance(options, dict):
            raise TypeError(f"options must be a dict, got {type(options).__name__}")
        unknown = set(options) - set(_OPTION_KEYS)
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; "
                             f"known: {list(_OPTION_KEYS)}")
        base = dict(self._task)
        if "preset" in options:
            base["q_ini"], base["q_fin"] = preset(options["preset"])
        for key in ("q_ini", "q_fin", "horizon"):
            if key in options:
                base[key] = real(key, options[key])
        self._check_task(base)
        return base

    @property
    def time_left(self) -> float:
        """Time to the end of the episode, s (the observation's ``time_left``)."""
        return self._steps_left * self.dt

    @property
    def task_range(self) -> tuple[float, float] | None:
        """The ``(low, high)`` range in rad that resets draw start and goal angles from
        (``None``: the fixed task)."""
        return self._task_range

    @property
    def task(self) -> dict:
        """The current episode's ``q_ini``, ``q_fin`` (rad) and ``horizon`` (s)."""
        return dict(self._episode)

    # --- Gymnasium API ---------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        episode = self._episode_task(options)  # validate before touching any state
        # angles drawn in reset_model, after the seeding, unless the options set them
        self._draw_task = (self._task_range is not None
                           and not {"preset", "q_ini", "q_fin"} & set(options or {}))
        self._episode = episode
        return super().reset(seed=seed)

    def reset_model(self):
        if self._draw_task:
            q_ini, q_fin = self.np_random.uniform(*self._task_range, 2)
            self._episode.update(q_ini=float(q_ini), q_fin=float(q_fin))
        n = self._reset_noise_scale
        qpos = np.array([self._episode["q_ini"]])
        qvel = np.zeros(1)
        if n > 0:
            qpos = qpos + self.np_random.uniform(-n, n, size=1)
            qvel = qvel + self.np_random.uniform(-n, n, size=1)
        qpos = np.clip(qpos, *self._q_limits)
        self.set_state(qpos, qvel)
        self._reset_activation()
        self._steps_left = round(self._episode["horizon"] / self.dt)
        return self._get_obs()

    def _get_reset_info(self):
        return {"task": self.task}

    def _get_obs(self):
        obs = [self.data.qpos[0], self.data.qvel[0], self._episode["q_fin"], self.time_left]
        if self.observation_structure["activation"]:
            obs = np.concatenate([obs, self.activation])
        return np.asarray(obs, dtype=np.float64)

    def step(self, action):
        self._check_can_step()
        action = self._validate_action(action)
        self._costs = {k: 0.0 for k in self._cost_names}
        self._substeps.clear()  # (a diverged step returns before integrating its own)
        self._apply(action)
        self._steps_left -= 1
        terminated = self._steps_left == 0
        q, qdot = float(self.data.qpos[0]), float(self.data.qvel[0])
        if not self._state_is_finite():  # the step's terms are 0, under the usual keys
            return self._diverged({**{f"cost_{k}": 0.0 for k in self._cost_names},
                                   "reward_goal": 0.0, "reward_running": 0.0,
                                   **self._zero_torque_info()})
        self._record_end(terminated)
        goal = 0.0
        if terminated:
            goal = -self._goal_weight * ((q - self._episode["q_fin"]) ** 2
                                         + self._goal_velocity_weight * qdot ** 2)
        torque_info = self._integrate_step()  # cost integrals and mean torques of the step
        running = sum(self._costs.values())
        info = {**{f"cost_{k}": v for k, v in self._costs.items()},
                "reward_goal": goal, "reward_running": -running, **torque_info}
        if self.render_mode == "human":
            self.render()
        return self._observe(), -running + goal, terminated, False, info


class PendulumTorqueEnv(_PendulumEnv, utils.EzPickle):
    """Torque-driven pendulum: the action is the joint torque M_z in [-10, 10] N m.

    Running cost (Table 1): ``0.1 tau**2 + 0.01 qddot**2``; ``info`` has
    ``cost_torque``, ``cost_qacc`` (each integrated over the step), ``reward_goal``,
    ``reward_running`` and ``tau`` (mean joint torque over the step, N m).
    See :class:`_PendulumEnv` for the keyword arguments.
    """

    model_kind = "TD"

    _cost_names = ("torque", "qacc")

    def __init__(self, xml_file="pendulum.xml", frame_skip=5, preset="I", q_ini=None,
                 q_fin=None, horizon=1.0, goal_weight=100.0, goal_velocity_weight=0.1,
                 reset_noise_scale=0.0, task_range=None, **kwargs):
        utils.EzPickle.__init__(self, xml_file, frame_skip, preset, q_ini, q_fin, horizon,
                                goal_weight, goal_velocity_weight, reset_noise_scale,
                                task_range, **kwargs)
        _PendulumEnv.__init__(self, xml_file, frame_skip, preset, q_ini, q_fin, horizon,
                              goal_weight, goal_velocity_weight, reset_noise_scale,
                              task_range, 0, {}, kwargs)
        if self.model.nu != 1:
            raise ValueError(f"{xml_file}: the torque-driven pendulum needs exactly one "
                             f"actuator, found {self.model.nu}")
        self._motor = np.array([0])
        self._substeps = []

    def _set_action_space(self):
        low, high = self.model.actuator_ctrlrange[0]
        self.action_space = spaces.Box(np.float32([low]), np.float32([high]), dtype=np.float32)
        self._set_action_bounds()
        return self.action_space

    def _apply(self, action):
        self._simulate(self._motor, action)

    def _after_substep(self, tau_mtg):
        self._substeps.append((self.data.actuator_force[0], self.data.qacc[0]))

    def _integrate_step(self):
        # Integrate Table 1's running cost over the physics steps of this env step.
        h = self.model.opt.timestep
        tau, qacc = np.array(self._substeps).T
        self._substeps.clear()
        self._costs["torque"] = h * 0.1 * float(tau @ tau)
        self._costs["qacc"] = h * 0.01 * float(qacc @ qacc)
        return {"tau": float(tau.mean())}

    def _zero_torque_info(self):
        return {"tau": 0.0}


class PendulumMTGEnv(_PendulumEnv, utils.EzPickle):
    """MTG-driven pendulum: flexor and extensor activations in [0, 1] (+ reserve).

    Extra keyword arguments (besides those of :class:`_PendulumEnv`):
        reserve: add ``tau_reserve`` in [-10, 10] N m as a third action; default False.
        reserve_limit: the reserve's bound in N m (``tau_reserve`` in
            ``[-reserve_limit, reserve_limit]``; the actuator's ctrlrange and the action
            space); default None: the MJCF's (10 N m). Needs ``reserve=True``.
        activation_dynamics: actions are excitations driving first-order activation
            dynamics (tau_act 15 ms, tau_deact 60 ms); default False (action = activation).
        passive, damping, smooth_fv: MTG switches (:class:`~mtg_envs.mtg.MTGOptions`);
            the pendulum's parameter set has no passive element.
        mtg_params: the MTG table (an MTGSet, a bundled name or a table file's path);
            default :data:`mtg_envs.mtg.PENDULUM`.
        mtg_backend: ``"auto"`` (compiled CasADi C where a C compiler works, else numpy:
            the pendulum steps faster so than in the plugin), ``"plugin"``, ``"native"``,
            ``"numpy"``.
        mtg_implicit: implicit integration of the MTGs' velocity dependence (default True;
            :mod:`mtg_envs.actuation`).

    Running cost (Table 1): ``0.1 tau**2 + sum(a**2) + tau_reserve**2``; ``info`` has
    ``cost_torque``, ``cost_activation``, ``cost_reserve``, ``reward_goal``,
    ``reward_running`` and the step means (N m) of ``tau`` (net), ``tau_flexor``,
    ``tau_extensor`` and ``tau_reserve``.
    """

    plugin_by_default = False  # measured slower in the plugin: MTGMujocoEnv.plugin_by_default

    model_kind = "MTG"

    _cost_names = ("torque", "activation", "reserve")

    def __init__(self, xml_file="pendulum_mtg.xml", frame_skip=5, preset="I", q_ini=None,
                 q_fin=None, horizon=1.0, goal_weight=100.0, goal_velocity_weight=0.1,
                 reset_noise_scale=0.0, task_range=None, reserve=False,
                 activation_dynamics=False, passive=False, damping=False, smooth_fv=False,
                 mtg_params: MTGSet = PENDULUM, mtg_backend="auto", mtg_implicit=True,
                 reserve_limit=None, **kwargs):
        utils.EzPickle.__init__(self, xml_file, frame_skip, preset, q_ini, q_fin, horizon,
                                goal_weight, goal_velocity_weight, reset_noise_scale,
                                task_range, reserve, activation_dynamics, passive, damping,
                                smooth_fv, mtg_params, mtg_backend, mtg_implicit,
                                reserve_limit, **kwargs)
        from ..mtg import load_table

        self._reserve = flag("reserve", reserve)
        mtg_kwargs = dict(mtgs=load_table(mtg_params),
                          mtg_options=MTGOptions(passive=passive, damping=damping,
                                                 smooth_fv=smooth_fv),
                          activation_dynamics=activation_dynamics, mtg_backend=mtg_backend,
                          mtg_implicit=mtg_implicit)
        n_act_obs = 2 if activation_dynamics else 0
        _PendulumEnv.__init__(self, xml_file, frame_skip, preset, q_ini, q_fin, horizon,
                              goal_weight, goal_velocity_weight, reset_noise_scale,
                              task_range, n_act_obs, mtg_kwargs, kwargs)
        self._reserve_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_ACTUATOR,
                                             "hinge_reserve")
        if self._reserve_id < 0:
            raise ValueError(f"{xml_file}: no actuator 'hinge_reserve'")
        if reserve_limit is not None:
            limit = real("reserve_limit", reserve_limit, low=0, low_open=True)
            if not self._reserve:
                raise ValueError("reserve_limit bounds the reserve actuator: it needs "
                                 "reserve=True")
            self.model.actuator_ctrlrange[self._reserve_id] = (-limit, limit)
            self.model.actuator_ctrllimited[self._reserve_id] = 1
        self._substeps = []
        self._set_action_space()

    def _set_action_space(self):
        low, high = [0.0, 0.0], [1.0, 1.0]
        if getattr(self, "_reserve_id", -1) >= 0 and self._reserve:
            r_low, r_high = self.model.actuator_ctrlrange[self._reserve_id]
            low.append(r_low)
            high.append(r_high)
        self.action_space = spaces.Box(np.float32(low), np.float32(high), dtype=np.float32)
        self._set_action_bounds()
        return self.action_space

    @property
    def reserve_limit(self) -> float | None:
        """The reserve's bound in N m (``None`` without the reserve)."""
        if not self._reserve:
            return None
        return float(self.model.actuator_ctrlrange[self._reserve_id, 1])

    def _apply(self, action):
        reserve = action[2] if self._reserve else 0.0
        self._simulate(np.array([self._reserve_id]), np.array([reserve]), action[:2])

    def _after_substep(self, tau_mtg):
        # the MTG torques at the step's state and the (clipped) reserve, N m
        self._substeps.append(tau_mtg.tolist() + [self.data.ctrl[self._reserve_id]]
                              + self.actuation.last_activation.tolist())

    def _integrate_step(self):
        # Integrate Table 1's running cost over the physics steps of this env step.
        h = self.model.opt.timestep
        x = np.array(self._substeps)
        self._substeps.clear()
        flexor, extensor, reserve = x[:, 0], x[:, 1], x[:, 2]
        tau = flexor + extensor + reserve  # net joint torque, N m
        self._costs["torque"] = h * 0.1 * float(tau @ tau)
        self._costs["activation"] = h * float(np.sum(x[:, 3:] ** 2))
        self._costs["reserve"] = h * float(reserve @ reserve)
        flexor, extensor, reserve = x[:, :3].mean(axis=0)
        return {"tau": float(flexor + extensor + reserve), "tau_flexor": float(flexor),
                "tau_extensor": float(extensor), "tau_reserve": float(reserve),
                "activation": self.activation.copy()}

    def _zero_torque_info(self):
        return {"tau": 0.0, "tau_flexor": 0.0, "tau_extensor": 0.0, "tau_reserve": 0.0,
                "activation": np.zeros_like(self.activation)}
