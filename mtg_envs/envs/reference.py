"""A gait cycle (or any window) as a reference motion on an environment's time grid.

A window of a :class:`~mtg_envs.data.GaitTrial` is splined (quintic) and sampled every
``dt``. A gait cycle (heel strike to heel strike, ``cyclic=True``) played past its end
repeats, with ``pelvis_tx`` carried over by the cycle's forward displacement, so an
episode can last several cycles; the small mismatch between the cycle's first and last
pose (a real trial is not exactly periodic) appears as a step at each wrap. Any other
window (``cyclic=False``: half a cycle, a stretch without a full cycle) is played once:
:meth:`ended` tells when it is over.

Treadmill trials (subject01) are played in the belt's frame, ``x' = x + v t``, with
the belt speed of :func:`mtg_envs.dynamics.belt.belt_speed` (``ground_speed="auto"``;
0 for overground walking), the speed the contact-tracking OCP uses too.
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.interpolate import make_interp_spline

from ..dynamics.belt import belt_speed
from ..dynamics.trial_id import (check_in_joint_ranges, dof_order, in_model_coordinates,
                                 with_inverse_dynamics)


class CyclicReference:
    """Reference ``q``, ``qdot``, ID torques and foot positions at any env step.

    Args:
        cycle: the gait cycle (a GaitTrial window).
        model: the MJCF model (coordinates are mapped to its dofs by name).
        dt: environment time step, s.
        feet: bodies whose world positions are tracked.
    """

    def __init__(self, cycle, model: mujoco.MjModel, dt: float, feet=("calcn_r", "calcn_l"),
                 ground_speed="auto", load=200.0, cyclic=True):
        self.cyclic = bool(cyclic)
        # the torque reference: the trial's ID file's, or our ID where it has none
        cycle = with_inverse_dynamics(in_model_coordinates(cycle, model), model)
        self.torque_source = cycle.torque_source
        cols = dof_order(cycle, model)
        check_in_joint_ranges(cycle.q[:, cols], cycle.time, model)
        t = cycle.time - cycle.time[0]
        self.period = float(t[-1])
        # a cycle: n frames over the period (the last wraps onto the first); a window:
        # its frames up to and including its end
        self.n = max(2, int(round(self.period / dt)) + (0 if self.cyclic else 1))
        grid = np.arange(self.n) * dt
        q = make_interp_spline(t, cycle.q[:, cols], k=5)
        qd = make_interp_spline(t, cycle.qdot[:, cols], k=5)
        self.q = q(grid)
        self.qdot = qd(grid)
        self.tau = (None if cycle.id_torques is None else
                    np.column_stack([np.interp(grid, t, cycle.id_torques[:, c]) for c in cols]))
        tx = model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "pelvis_tx")]
        self.tx_index = int(tx)
        data = mujoco.MjData(model)
        ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f) for f in feet]
        self.feet = np.zeros((self.n, len(feet), 3))
        for i in range(self.n):
            data.qpos[:] = self.q[i]
            mujoco.mj_kinematics(model, data)
            self.feet[i] = data.xpos[ids]
        self.foot_ids = np.array(ids)
        if ground_speed == "auto":
            ground_speed = belt_speed(cycle, model, grid, feet, load)
        self.overground = float(ground_speed) == 0.0
        self.ground_speed = float(ground_speed)
        # to the belt frame: x' = x + v t
        self.q[:, tx] += self.ground_speed * grid
        self.qdot[:, tx] += self.ground_speed
        self.feet[:, :, 0] += self.ground_speed * grid[:, None]
        self.advance = (float(q(self.period)[tx] - q(0.0)[tx]) + self.ground_speed * self.period
                        if self.cyclic else 0.0)

    def index(self, step: int) -> tuple[int, int]:
        """(frame within the cycle, number of completed cycles) of an absolute step; a
        non-cyclic window stays at its last frame."""
        if not self.cyclic:
            return min(step, self.n - 1), 0
        return step % self.n, step // self.n

    def frame(self, step: int) -> int:
        return self.index(step)[0]

    def ended(self, step: int) -> bool:
        """A non-cyclic window has been played to its end (never for a cycle)."""
        return not self.cyclic and step >= self.n - 1

    def q_at(self, step: int) -> np.ndarray:
        i, k = self.index(step)
        q = self.q[i].copy()
        q[self.tx_index] += k * self.advance
        return q

    def phase(self, step: int) -> float:
        """Gait phase in [0, 1) (for a window: the fraction of it played)."""
        return self.frame(step) / (self.n if self.cyclic else self.n - 1)
