"""Base class of the MTG environments: Gymnasium's MujocoEnv plus MTG actuation.

:class:`MTGMujocoEnv` adds to :class:`gymnasium.envs.mujoco.MujocoEnv`:

* an optional :class:`~mtg_envs.actuation.MTGActuation`, re-evaluated before every
  physics step (never held over the ``frame_skip`` steps of one env step);
* MTG activations, either equal to the action (``activation_dynamics=False``) or
  driven by it through first-order dynamics integrated at the physics step;
* action validation: a wrong shape or a non-finite value raises ``ValueError``;
  finite values outside the action space are clipped to it (documented behaviour).
"""

from __future__ import annotations

import mujoco
import numpy as np
from gymnasium.envs.mujoco import MujocoEnv

from ..actuation import MTGActuation
from ..mtg import MTGOptions, MTGSet, activation_rate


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
        **kwargs: forwarded to MujocoEnv (render_mode, width, height, camera_name, ...).
    """

    def __init__(self, xml_file, frame_skip, observation_space, *, mtgs: MTGSet | None = None,
                 mtg_options: MTGOptions = MTGOptions(), activation_dynamics: bool = False,
                 **kwargs):
        if int(frame_skip) != frame_skip or frame_skip < 1:
            raise ValueError(f"frame_skip must be a positive integer, got {frame_skip!r}")
        self._mtgs = mtgs
        self._mtg_options = mtg_options
        self.activation_dynamics = bool(activation_dynamics)
        MujocoEnv.__init__(self, xml_file, int(frame_skip), observation_space, **kwargs)
        self.actuation = MTGActuation(self.model, mtgs, mtg_options) if mtgs is not None else None
        self.n_mtg = 0 if self.actuation is None else self.actuation.n
        self.activation = np.zeros(self.n_mtg)
        self.metadata = {**self.metadata, "render_fps": int(np.round(1.0 / self.dt))}

    # --- actions -----------------------------------------------------------------------
    def _validate_action(self, action) -> np.ndarray:
        a = np.asarray(action, dtype=np.float64)
        shape = self.action_space.shape
        if a.shape != shape:
            raise ValueError(f"action has shape {a.shape}, expected {shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a}; a NaN or inf action would "
                             "make the simulation state NaN")
        return np.clip(a, self.action_space.low, self.action_space.high)

    # --- simulation --------------------------------------------------------------------
    def _simulate(self, direct_ids, direct_ctrl, excitation=None):
        """Advance ``frame_skip`` physics steps.

        Args:
            direct_ids, direct_ctrl: actuators whose ctrl is given directly (motors,
                reserve actuators) and their values, held over the env step.
            excitation: MTG excitations (or activations, without activation dynamics).
        Calls :meth:`_after_substep` after each ``mj_step`` with the MTG torques used.
        """
        model, data = self.model, self.data
        data.ctrl[direct_ids] = direct_ctrl
        if self.actuation is not None and not self.activation_dynamics:
            self.activation = np.asarray(excitation, dtype=float).copy()
        tau_mtg = None
        dt = model.opt.timestep
        for _ in range(self.frame_skip):
            if self.actuation is not None:
                tau_mtg = self.actuation.apply(data, self.activation)
            mujoco.mj_step(model, data)
            self._after_substep(tau_mtg)
            if self.actuation is not None and self.activation_dynamics:
                rate = activation_rate(excitation, self.activation,
                                       self._mtgs.tau_act, self._mtgs.tau_deact)
                self.activation = np.clip(self.activation + dt * rate, 0.0, 1.0)

    def _after_substep(self, tau_mtg) -> None:
        """Hook run after each physics step (e.g. to integrate running costs)."""

    def _reset_activation(self):
        self.activation = np.zeros(self.n_mtg)
