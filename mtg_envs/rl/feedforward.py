"""Optimal control as a starting point for learning: the OCP's solution as a feedforward.

:func:`ocp_feedforward` solves the tracking OCP (:func:`mtg_envs.ocp.track`) of a gait
environment's own reference cycle and samples its controls at the environment's
reference frames, in the environment's action units: the joint torques over the motors'
peaks (torque-driven) or the MTG excitations that produce the OCP's activations
through the environment's activation dynamics (MTG; exactly, for first-order dynamics:
``u = a + tau * da/dt``, ``tau`` the activation or deactivation time constant).

:class:`FeedforwardResidual` then presents the agent with a residual: the environment
receives ``clip(feedforward[frame] + residual_scale * half_range * action)``, the
agent's action in [-1, 1]. A fresh stable-baselines3 policy outputs about 0, so
training starts from the OCP's behaviour instead of from noise.

The feedforward is derived from the trial's time series: it is computed when needed
(0.3 s for torque-driven, about 10 s for MTG on subject01's cycle), never saved.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces


def tracking_ocp(env, kind: str | None = None, periodic: bool = False,
                 excitation_bounds: bool = False, excitation_margin: float = 0.0,
                 weights=None):
    """The tracking OCP (cost B, trapezoidal) of a gait env's own reference cycle on its
    own model and ground: with the env's smooth contact (``contact="smooth"``) the OCP's
    contact is the same law (``grf="contact"``, the contact-consistent optimum); with
    MuJoCo's contact, the measured GRF prescribed (the thesis' problem). ``kind``
    defaults to the env's; MTG tracking uses the env's MTG table (a fitted one is not
    Table 3), or Table 3 beside a torque-driven env. ``excitation_bounds``,
    ``excitation_margin``: MTG only, :func:`mtg_envs.ocp.tracking.build`. ``weights``: the
    cost's weights instead of cost B's (MTG) or Table 4's (TD), :func:`mtg_envs.ocp.track`
    (subject02's running: cost B's ``0.01 qddot^2`` and torque tracking pull its MTG
    nominal 15 deg from the cycle; Table 6's cost A without qddot, ``(1, 0.1, 0.001, 0)``,
    10 deg, and a TVLQR that runs: docs: your own data)."""
    from ..ocp import track

    base = env.unwrapped
    kind = kind or ("MTG" if base.n_mtg else "TD")
    kwargs = ({"mtg_params": ocp_mtg_table(env), "excitation_bounds": excitation_bounds,
               "excitation_margin": excitation_margin} if kind == "MTG" else {})
    return track(base.cycle, base.model, kind, cost="B", scheme="trapezoidal",
                 grf=ocp_grf(env), periodic=periodic, weights=weights, **kwargs)


def ocp_grf(env) -> str:
    """The ``grf`` of a gait env's tracking OCP: ``"contact"`` beside the smooth contact."""
    return "contact" if env.unwrapped.contact_model == "smooth" else "prescribed"


def ocp_mtg_table(env):
    """The MTG table of a gait env's MTG tracking OCP (see :func:`tracking_ocp`)."""
    from ..mtg import HAT2D

    base = env.unwrapped
    return base.actuation.mtgs if base.n_mtg else HAT2D


def ocp_feedforward(env) -> np.ndarray:
    """``(steps_per_cycle, n_actions)`` feedforward actions of a gait env (see module doc)."""
    base = env.unwrapped
    result = tracking_ocp(env)
    if not result.solution.success:
        raise RuntimeError(f"the feedforward's tracking OCP failed: {result.solution.status}")
    return ocp_actions(env, result, np.arange(base.steps_per_cycle) * base.dt)


def ocp_actions(env, result, grid) -> np.ndarray:
    """The OCP's controls at the times ``grid`` (s) in the env's action units (see the
    module doc), clipped to the action space; zeros for the assist's residuals."""
    base = env.unwrapped
    t = result.time
    if base.n_mtg:
        act = base.actuation
        a = result.activations  # HAT2D MTG order, the env's action order
        adot = np.gradient(a, t, axis=0)
        tau = np.where(adot > 0, act.mtgs.tau_act, act.mtgs.tau_deact)
        u = np.clip(a + tau * adot, 0.0, 1.0) if act.activation_dynamics else a
        table = np.column_stack([np.interp(grid, t, u[:, k]) for k in range(u.shape[1])])
    else:
        from ..envs.gait_track import JOINTS

        cols = [result.joint_names.index(j) for j in JOINTS]
        tau = result.tau[:, cols] / base.peak_torque
        table = np.column_stack([np.interp(grid, t, tau[:, k]) for k in range(len(cols))])
    n_act = base.action_space.shape[0]
    if table.shape[1] < n_act:  # the assist residuals: no feedforward (the OCP has none)
        table = np.hstack([table, np.zeros((len(grid), n_act - table.shape[1]))])
    low, high = base.action_space.low, base.action_space.high
    return np.clip(table, low, high)


def ocp_nominal(env, result):
    """The OCP's solution on the env's step grid: states ``(N, nq + nv + n_mtg)`` at
    ``k dt`` (the layout of :func:`mtg_envs.control.linearize.get_state`) and actions
    ``(N, n_actions)`` at ``(k + 1/2) dt``, the middle of the step that holds them."""
    base = env.unwrapped
    m = base.model
    names = [m.joint(j).name for j in range(m.njnt)]
    if list(result.coordinate_names) != names:
        raise ValueError(f"the OCP's coordinates {result.coordinate_names} are not the env "
                         f"model's {names}")
    grid = np.arange(base.steps_per_cycle) * base.dt
    states = result.solution.x[:, :2 * m.nv]
    if base.n_mtg:
        states = np.hstack([states, result.activations])
    x = np.column_stack([np.interp(grid, result.time, states[:, k])
                         for k in range(states.shape[1])])
    return x, ocp_actions(env, result, grid + 0.5 * base.dt)


class FeedforwardResidual(gym.ActionWrapper):
    """Actions in [-1, 1] as residuals on a feedforward indexed by the reference frame.

    Args:
        env: a gait environment (``reference_index`` gives the frame).
        table: ``(steps_per_cycle, n_actions)`` feedforward in the env's action units.
        residual_scale: the residual's reach as a fraction of each action's half range.
    """

    def __init__(self, env, table, residual_scale: float):
        super().__init__(env)
        base = env.unwrapped
        table = np.asarray(table, dtype=np.float64)
        if table.shape != (base.steps_per_cycle, base.action_space.shape[0]):
            raise ValueError(f"feedforward table has shape {table.shape}, the env needs "
                             f"{(base.steps_per_cycle, base.action_space.shape[0])}")
        if not 0 < residual_scale <= 2:
            raise ValueError(f"residual_scale must be in (0, 2], got {residual_scale}")
        self.table = table
        self._low = base.action_space.low.astype(np.float64)
        self._high = base.action_space.high.astype(np.float64)
        self._reach = residual_scale * (self._high - self._low) / 2
        self.action_space = spaces.Box(-1.0, 1.0, shape=base.action_space.shape,
                                       dtype=np.float32)

    def action(self, action):
        a = np.asarray(action, dtype=np.float64)
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite, got {a}")
        ff = self.table[self.env.unwrapped.reference_index]
        return np.clip(ff + self._reach * np.clip(a, -1.0, 1.0), self._low, self._high)
