"""A gait cycle as a cyclic reference motion on an environment's time grid.

One cycle of a :class:`~mtg_envs.data.GaitTrial` (heel strike to heel strike) is
splined (quintic) and sampled every ``dt``. Played past its end it repeats, with
``pelvis_tx`` carried over by the cycle's forward displacement, so an episode can last
several cycles. The small mismatch between the cycle's first and last pose (a real
trial is not exactly periodic) appears as a step at each wrap.
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.interpolate import make_interp_spline

from ..dynamics.trial_id import dof_order


class CyclicReference:
    """Reference ``q``, ``qdot``, ID torques and foot positions at any env step.

    Args:
        cycle: the gait cycle (a GaitTrial window).
        model: the MJCF model (coordinates are mapped to its dofs by name).
        dt: environment time step, s.
        feet: bodies whose world positions are tracked.
    """

    def __init__(self, cycle, model: mujoco.MjModel, dt: float, feet=("calcn_r", "calcn_l")):
        cols = dof_order(cycle, model)
        t = cycle.time - cycle.time[0]
        self.period = float(t[-1])
        self.n = max(2, int(round(self.period / dt)))
        grid = np.arange(self.n) * dt
        q = make_interp_spline(t, cycle.q[:, cols], k=5)
        qd = make_interp_spline(t, cycle.qdot[:, cols], k=5)
        self.q = q(grid)
        self.qdot = qd(grid)
        self.tau = (None if cycle.id_torques is None else
                    np.column_stack([np.interp(grid, t, cycle.id_torques[:, c]) for c in cols]))
        tx = model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "pelvis_tx")]
        self.tx_index = int(tx)
        self.advance = float(q(self.period)[tx] - q(0.0)[tx])  # m per cycle
        data = mujoco.MjData(model)
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f) for f in feet]
        self.feet = np.zeros((self.n, len(feet), 3))
        for i in range(self.n):
            data.qpos[:] = self.q[i]
            mujoco.mj_kinematics(model, data)
            self.feet[i] = data.xpos[ids]
        self.foot_ids = np.array(ids)

    def index(self, step: int) -> tuple[int, int]:
        """(frame within the cycle, number of completed cycles) of an absolute step."""
        return step % self.n, step // self.n

    def q_at(self, step: int) -> np.ndarray:
        i, k = self.index(step)
        q = self.q[i].copy()
        q[self.tx_index] += k * self.advance
        return q

    def feet_at(self, step: int) -> np.ndarray:
        i, k = self.index(step)
        out = self.feet[i].copy()
        out[:, 0] += k * self.advance
        return out

    def phase(self, step: int) -> float:
        """Gait phase in [0, 1)."""
        return (step % self.n) / self.n
