"""A gait env's own one-step dynamics as a function of its state, and its linearisation.

The state of a gait env is ``x = (qpos, qvel, activation)`` (the activations only for
MTG envs, the :class:`~mtg_envs.actuation.MTGActuation`'s state); one env step maps
``(x, action)`` to the next ``x`` through everything the env does in ``step``: the MTG
torques, the smooth contact written into MuJoCo's controls before every ``mj_step``,
``frame_skip`` physics steps. MuJoCo's own ``mjd_transitionFD`` cannot see the controls
set outside ``mj_step``, so :func:`linearize` differences the env's step itself
(central differences). Nothing here touches the episode's bookkeeping: the env's step
counter, statistics, reference index and clock (``data.time``) are left as they were.
"""

from __future__ import annotations

import numpy as np


def state_size(env) -> int:
    """``nq + nv + n_mtg`` of a gait env."""
    base = env.unwrapped
    return base.model.nq + base.model.nv + base.n_mtg


def get_state(env) -> np.ndarray:
    """The env's state ``(qpos, qvel, activation)`` (a copy)."""
    base = env.unwrapped
    return np.concatenate([base.data.qpos, base.data.qvel, base.activation])


def set_state(env, x) -> None:
    """Put the env's simulator into state ``x`` (see :func:`get_state`)."""
    base = env.unwrapped
    m, d = base.model, base.data
    x = np.asarray(x, dtype=np.float64)
    if x.shape != (state_size(env),):
        raise ValueError(f"state has shape {x.shape}, the env's is ({state_size(env)},)")
    d.qpos[:] = x[:m.nq]
    d.qvel[:] = x[m.nq:m.nq + m.nv]
    d.act[:] = 0.0
    d.qacc_warmstart[:] = 0.0  # no memory of the previous solve: a pure function of x
    if base.actuation is not None:
        base.actuation.reset(activation=x[m.nq + m.nv:])


def transition(env, x, action) -> np.ndarray:
    """The state one env step after ``x`` under ``action`` (the env's action units)."""
    base = env.unwrapped
    time = base.data.time
    set_state(env, x)
    base._apply(base._validate_action(action))
    base.data.time = time  # the simulator's clock is the episode's, not the probe's
    return get_state(env)


def linearize(env, x, action, eps_x: float = 1e-6, eps_u: float = 1e-6):
    """``(A, B)`` with ``x' - x'_0 ~ A dx + B du`` around ``(x, action)``, by central
    differences of :func:`transition`. An action at a bound of the action space is
    differenced one-sided inward (the env clips outside it)."""
    x = np.asarray(x, dtype=np.float64)
    u = np.asarray(action, dtype=np.float64)
    n, m = x.size, u.size
    base = env.unwrapped
    low, high = base._action_low, base._action_high
    A = np.empty((n, n))
    B = np.empty((n, m))
    for i in range(n):
        dx = np.zeros(n)
        dx[i] = eps_x
        A[:, i] = (transition(env, x + dx, u) - transition(env, x - dx, u)) / (2 * eps_x)
    for j in range(m):
        up = u.copy()
        dn = u.copy()
        up[j] = min(u[j] + eps_u, high[j])
        dn[j] = max(u[j] - eps_u, low[j])
        B[:, j] = (transition(env, x, up) - transition(env, x, dn)) / (up[j] - dn[j])
    return A, B
