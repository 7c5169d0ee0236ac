"""Base class of the MTG environments: Gymnasium's MujocoEnv plus MTG actuation.

:class:`MTGMujocoEnv` adds to :class:`gymnasium.envs.mujoco.MujocoEnv`:

* an optional :class:`~mtg_envs.actuation.MTGActuation`, re-evaluated before every
  physics step (never held over the ``frame_skip`` steps of one env step);
* the ground contact: ``contact="smooth"`` drives the MJCF's contact spheres with the
  smooth contact law shared with the optimal control
  (:class:`~mtg_envs.contact.ContactActuation`, before every physics step) and turns
  MuJoCo's own contact off for them; ``"mujoco"`` leaves MuJoCo's soft contact;
* MTG activations, either equal to the action (``activation_dynamics=False``) or
  driven by it through first-order dynamics integrated at the physics step;
* divergence (a non-finite state after a step, which the implicit integration of the
  MTGs and the contact makes rare) is handled one way in every env: the episode
  terminates, reward 0, the last finite observation, ``info["termination"] =
  "non-finite state"``;
* action validation: a wrong shape or a non-finite value raises ``ValueError``;
  finite values outside the action space are clipped to it (documented behaviour);
* episode order: ``step`` before the first ``reset``, or after a step that ended the
  episode (``terminated``, or ``truncated`` by the env's own time limit), raises
  ``RuntimeError`` (the state would be meaningless), in every environment of the
  library alike. A ``TimeLimit`` wrapper's truncation is invisible to the env.
"""

from __future__ import annotations

import math
import os


import mujoco
import numpy as np
from gymnasium.envs.mujoco import MujocoEnv

from ..actuation import MTGActuation
from ..mtg import MTGOptions, MTGSet


def _headless_gl(render_mode) -> None:
    """Offscreen rendering without a display: MuJoCo's EGL, unless ``MUJOCO_GL`` is set.

    Only when a render is asked for (Gymnasium's renderer reads ``MUJOCO_GL`` when it
    creates its context, at the first render); ``import mtg_envs`` leaves it alone.
    """
    if (render_mode in ("rgb_array", "depth_array", "rgbd_tuple")
            and "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY")):
        os.environ["MUJOCO_GL"] = "egl"


#: The MTG evaluators (``mtg_backend=``).
MTG_BACKENDS = ("auto", "native", "numpy", "plugin")
CONTACT_BACKENDS = ("auto", "plugin", "python")

#: MuJoCo's warnings of a diverged state (it then resets the data to the reference pose).
_INSTABILITY_WARNINGS = [int(mujoco.mjtWarning.mjWARN_BADQPOS),
                         int(mujoco.mjtWarning.mjWARN_BADQVEL),
                         int(mujoco.mjtWarning.mjWARN_BADQACC)]


class MTGMujocoEnv(MujocoEnv):
    """MujocoEnv whose MTG motors get their torque from the MTG model at each mj_step.

    Args:
        xml_file: MJCF path (absolute, or relative to ``assets/``).
        frame_skip: physics steps per environment step.
        observation_space: as for MujocoEnv.
        mtgs: MTG parameter table, or ``None`` for a purely torque-driven model.
        mtg_options: passive element / damping / fV smoothing switches.
        activation_dynamics: if True, the MTG part of the action is an excitation that
            drives the activations through :func:`~mtg_envs.mtg.activation_rate`.
        mtg_backend: MTG evaluator: ``"plugin"``: the MJCF's MTG motors replaced by the
            ``mtg_envs.mtg`` MuJoCo actuator plugin (:mod:`mtg_envs.plugin`), computed
            inside ``mj_step``; ``"native"`` (compiled CasADi C) or ``"numpy"``:
            :class:`~mtg_envs.actuation.MTGActuation`, called from Python before every
            physics step; ``"auto"`` (default): the plugin where it builds
            (:func:`mtg_envs.plugin.build.available`) and the env measures faster with it
            (:attr:`plugin_by_default`), else ``"native"`` where a C compiler works, else
            ``"numpy"``. All give the same torques (tested to 1e-9 N m).
        contact: ``None`` (the model's geoms as MuJoCo sees them), ``"smooth"`` or
            ``"mujoco"`` (see the module docstring; models with contact spheres).
        contact_backend: how the smooth contact is applied: ``"plugin"`` (the
            ``mtg_envs.contact`` MuJoCo plugin, inside ``mj_step``) or ``"python"``
            (:class:`~mtg_envs.contact.ContactActuation` before every physics step);
            ``"auto"``: the plugin where it builds, else ``"python"``. Default: ``"auto"``,
            or ``"python"`` where ``mtg_backend`` asks for the Python MTGs.
        mtg_implicit: integrate the MTGs' velocity dependence implicitly (default; see
            :mod:`mtg_envs.actuation`); ``False`` holds each MTG torque over the physics
            step (explicit: unstable at 2 ms with Table 3's MTGs, for comparisons only).
        physics_timestep: the physics step in s instead of the MJCF's ``<option
            timestep>`` (``None``: the MJCF's); the env step is ``frame_skip`` of them,
            so pass both to refine the physics and keep the env step (e.g. 0.0005 and 20
            for the pendulum's 10 ms).
        **kwargs: forwarded to MujocoEnv (render_mode, width, height, camera_name, ...).
    """

    #: Whether ``mtg_backend="auto"`` picks the MTG plugin: True where ``mtg-envs bench``
    #: measures the env faster with it (the gait envs); the pendulum sets False (its one
    #: MTG pair steps 0.84-0.88x as fast in the plugin as from Python, 2026-12-19).
    plugin_by_default = True

    def __init__(self, xml_file, frame_skip, observation_space, *, mtgs: MTGSet | None = None,
                 mtg_options: MTGOptions = MTGOptions(), activation_dynamics: bool = False,
                 mtg_backend: str = "auto", mtg_implicit: bool = True,
                 contact: str | None = None, contact_backend: str | None = None,
                 physics_timestep: float | None = None, **kwargs):
        if int(frame_skip) != frame_skip or frame_skip < 1:
            raise ValueError(f"frame_skip must be a positive integer, got {frame_skip!r}")
        if physics_timestep is not None and not (
                isinstance(physics_timestep, (int, float)) and not isinstance(physics_timestep, bool)
                and np.isfinite(physics_timestep) and physics_timestep > 0):
            raise ValueError(f"physics_timestep must be a positive number of seconds, got "
                             f"{physics_timestep!r}")
        for key in ("width", "height"):
            value = kwargs.get(key)
            if value is not None and (isinstance(value, bool) or int(value) != value
                                      or value < 1):
                raise ValueError(f"{key} must be a positive integer (pixels), got {value!r}")
        _headless_gl(kwargs.get("render_mode"))
        if mtg_backend not in MTG_BACKENDS:
            raise ValueError(f"mtg_backend must be one of {MTG_BACKENDS}, got {mtg_backend!r}")
        if contact_backend is None:
            contact_backend = "python" if mtg_backend in ("native", "numpy") else "auto"
        if contact_backend not in CONTACT_BACKENDS:
            raise ValueError(f"contact_backend must be one of {CONTACT_BACKENDS}, got "
                             f"{contact_backend!r}")
        # "auto" made concrete: the plugins where they build (asked only where the model
        # uses them); else MTGActuation's own "auto" (native, else numpy) and the Python
        # contact
        mtg_auto = mtg_backend == "auto" and mtgs is not None and self.plugin_by_default
        contact_auto = contact_backend == "auto" and contact == "smooth"
        if mtg_auto or contact_auto:
            from ..plugin.build import available

            plugin = available()
            if mtg_auto and plugin:
                mtg_backend = "plugin"
            if contact_auto:
                contact_backend = "plugin" if plugin else "python"
        self._mtgs = mtgs
        #: the ground the model stands on (``None``, ``"smooth"``, ``"mujoco"``) and, for
        #: the smooth one, where it is computed (``"plugin"`` or ``"python"``)
        self.contact_model = contact
        self.contact_backend = contact_backend if contact == "smooth" else None
        self._plugin = None
        self._contact_plugin = contact == "smooth" and contact_backend == "plugin"
        if (mtgs is not None and mtg_backend == "plugin") or self._contact_plugin:
            self._plugin = dict(mtgs=mtgs if mtg_backend == "plugin" else None,
                                options=mtg_options, implicit=mtg_implicit,
                                activation_dynamics=activation_dynamics,
                                contact=self._contact_plugin)
        MujocoEnv.__init__(self, xml_file, int(frame_skip), observation_space, **kwargs)
        if physics_timestep is not None:  # before anything reads the step (MTGActuation)
            self.model.opt.timestep = float(physics_timestep)
        self._warning_counts = self.data.warning.number
        self.actuation = None
        if self._plugin is not None and self._plugin["mtgs"] is not None:
            from ..plugin.actuation import PluginActuation

            self.actuation = PluginActuation(
                self.model, mtgs, mtg_options, activation_dynamics=activation_dynamics,
                implicit=mtg_implicit)
        elif mtgs is not None:
            self.actuation = MTGActuation(self.model, mtgs, mtg_options,
                                          activation_dynamics=activation_dynamics,
                                          backend=mtg_backend, implicit=mtg_implicit)
        if self.actuation is not None:
            self.actuation.bind(self.data)
        self.n_mtg = 0 if self.actuation is None else self.actuation.n
        self.contact = self._bind_contact(contact, mtg_backend)
        self.metadata = {**self.metadata, "render_fps": int(np.round(1.0 / self.dt))}
        # nothing to do in Python between physics steps: one mj_step call per env step
        self._whole_steps = (self.contact is None
                             and (self.actuation is None or self.actuation.backend == "plugin")
                             and type(self)._after_substep is MTGMujocoEnv._after_substep)
        self._episode_state = "not reset"  # then "running" or "terminated"
        self._unstable = False

    def _bind_contact(self, contact, mtg_backend):
        if contact is None or contact == "mujoco":
            return None
        if contact != "smooth":
            raise ValueError(f"contact must be 'smooth' or 'mujoco', got {contact!r}")
        from ..contact import ContactActuation, read_spheres

        for name in read_spheres(self.model).names:  # MuJoCo's own contact off for them
            gid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, name)
            if gid >= 0:
                self.model.geom_contype[gid] = self.model.geom_conaffinity[gid] = 0
        if self._contact_plugin:
            return None  # the mtg_envs.contact plugin applies it inside mj_step
        act = ContactActuation(self.model, "casadi" if mtg_backend == "numpy" else "auto")
        act.bind(self.data)
        return act

    def _initialize_simulation(self):
        if self._plugin is None:
            return super()._initialize_simulation()
        from ..plugin.actuation import plugin_model

        model = plugin_model(self.fullpath, **self._plugin)
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        return model, mujoco.MjData(model)

    def reset(self, *, seed=None, options=None):
        self._unstable = False
        obs, info = super().reset(seed=seed, options=options)
        self._episode_state = "running"
        self._last_obs = obs
        return obs, info

    # --- divergence: one way in every env ------------------------------------------------
    def _state_is_finite(self) -> bool:
        """False if the last step diverged (MuJoCo's own reset after a NaN included)."""
        # a NaN or inf anywhere makes the sum non-finite (so would finite values near
        # 1e308, far past MuJoCo's own divergence warning at 1e10, which sets _unstable)
        return not self._unstable and math.isfinite(self.data.qpos.sum()
                                                    + self.data.qvel.sum())

    def _diverged(self, info: dict):
        """The step's return when the state became non-finite: terminated, reward 0 (no
        cost of a NaN state can be computed), the last finite observation (a NaN one would
        poison an agent's normalisation), ``info["termination"] = "non-finite state"``."""
        self._record_end(True)
        return self._last_obs.copy(), 0.0, True, False, {**info, "termination": "non-finite state"}

    def _observe(self):
        """The observation after a step (kept for :meth:`_diverged`)."""
        self._last_obs = self._get_obs()
        return self._last_obs

    def _check_can_step(self) -> None:
        """Raise ``RuntimeError`` unless an episode is running."""
        if self._episode_state == "not reset":
            raise RuntimeError("step() was called before reset(): call reset() first")
        if self._episode_state == "ended":
            raise RuntimeError("the episode has ended (terminated or truncated): call "
                               "reset() before stepping again")

    def _record_end(self, ended: bool) -> None:
        """Call with ``terminated or truncated`` after each step."""
        if ended:
            self._episode_state = "ended"

    @property
    def activation(self) -> np.ndarray:
        """MTG activations (state after the last step), in [0, 1]."""
        return self.actuation.activation if self.actuation is not None else np.zeros(0)

    # --- actions -----------------------------------------------------------------------
    def _validate_action(self, action) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64)
        shape = self.action_space.shape
        if a.shape != shape:
            raise ValueError(f"action has shape {a.shape}, expected {shape}")
        if not np.isfinite(a).all():  # (a sum would overflow for large finite values)
            raise ValueError(f"action must be finite, got {a}; a NaN or inf action would "
                             "make the simulation state NaN")
        return np.minimum(np.maximum(a, self._action_low), self._action_high)

    def _set_action_bounds(self):
        """Cache the action space's bounds (call after setting ``action_space``)."""
        self._action_low = self.action_space.low.astype(np.float64)
        self._action_high = self.action_space.high.astype(np.float64)

    # --- simulation --------------------------------------------------------------------
    def _simulate(self, direct_ids, direct_ctrl, excitation=None):
        """Advance ``frame_skip`` physics steps.

        Args:
            direct_ids, direct_ctrl: actuators whose ctrl is given directly (motors,
                reserve actuators) and their values, held over the env step.
            excitation: MTG excitations (or activations, without activation dynamics).
        Calls :meth:`_after_substep` after each ``mj_step`` with the MTG torques used.
        """
        model, data, actuation, contact = self.model, self.data, self.actuation, self.contact
        data.ctrl[direct_ids] = direct_ctrl
        if actuation is not None:
            actuation.set_excitation(excitation)
        unstable = self._instability_count()
        if self._whole_steps:
            mujoco.mj_step(model, data, nstep=self.frame_skip)
        else:
            for _ in range(self.frame_skip):
                if actuation is not None:
                    actuation.apply()
                if contact is not None:
                    contact.apply()
                mujoco.mj_step(model, data)
                self._after_substep(None if actuation is None else actuation.torque)
        # MuJoCo found a NaN/huge qpos, qvel or qacc and reset the state to the model's
        # reference pose, silently but for a warning: the step diverged (checked once per
        # env step; what the sub-steps after the reset did is discarded with the step)
        self._unstable = self._unstable or self._instability_count() != unstable

    def _instability_count(self) -> int:
        n = self._warning_counts  # a live view of data.warning.number
        a, b, c = _INSTABILITY_WARNINGS
        return int(n[a]) + int(n[b]) + int(n[c])

    def _after_substep(self, tau_mtg) -> None:
        """Hook run after each physics step (e.g. to integrate running costs)."""

    def _reset_activation(self, activation=None):
        """MTG activations to ``activation`` (None: zeros) and excitations to zero."""
        if self.actuation is not None:
            self.actuation.reset(activation)
