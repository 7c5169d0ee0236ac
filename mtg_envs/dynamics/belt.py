"""Treadmill trials: the belt's speed, from the feet that carry load.

subject01 walks on a treadmill: its pelvis_tx stays near 0.6 m while the loaded foot
moves backwards at about 1.1 m/s. A static floor (MuJoCo's, and the smooth contact's
in the OCP) sees that motion in the belt's frame, ``x' = x + v t``
(:meth:`mtg_envs.data.GaitTrial.in_belt_frame`): a Galilean change of frame, which leaves
the joint angles, the GRF and the ID torques unchanged and keeps the stance foot still.
The envs' reference and the contact-tracking OCP take the speed from here, so both see
the same floor.

A trial whose pelvis travels at more than :data:`OVERGROUND_SPEED` (0.3 m/s) on average
is overground and gets no belt; otherwise ``v`` is minus the median fore-aft velocity of
the feet while they carry more than ``load`` N. (A threshold on the feet's velocity
alone gave overground trials a small spurious belt.)
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.interpolate import make_interp_spline

from .trial_id import dof_order, in_model_coordinates

#: Mean pelvis speed (m/s) above which a trial is overground walking, not treadmill.
OVERGROUND_SPEED = 0.3

#: Default sampling step of the feet's velocity, s (the gait envs' control step).
SAMPLE_DT = 0.01


def belt_speed(cycle, model: mujoco.MjModel, grid=None, feet=("calcn_r", "calcn_l"),
               load=200.0) -> float:
    """The belt speed of a trial window (m/s, > 0 for a belt running backwards; 0.0 for
    overground walking).

    ``grid``: times (s from the window's start) at which the window's coordinates are
    splined (quintic) and the feet's positions computed; default every
    :data:`SAMPLE_DT` over the window.
    """
    cycle = in_model_coordinates(cycle, model)
    cols = dof_order(cycle, model)
    t = cycle.time - cycle.time[0]
    grid = np.arange(0.0, t[-1] + 1e-9, SAMPLE_DT) if grid is None else np.asarray(grid)
    q = make_interp_spline(t, cycle.q[:, cols], k=5)(grid)
    tx = model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "pelvis_tx")]
    if abs(q[-1, tx] - q[0, tx]) / max(grid[-1], 1e-9) > OVERGROUND_SPEED:
        return 0.0
    data = mujoco.MjData(model)
    v = []
    for body in feet:
        if body not in cycle.loads:
            continue
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        x = np.zeros(len(grid))
        for i in range(len(grid)):
            data.qpos[:] = q[i]
            mujoco.mj_kinematics(model, data)
            x[i] = data.xpos[bid, 0]
        fy = np.interp(grid, t, cycle.loads[body].force[:, 1])
        v.extend(np.gradient(x, grid)[fy > load])
    return -float(np.median(v)) if v else 0.0
