"""MTG actuation of a MuJoCo model: the bridge between the MTG table and an MJCF.

:class:`MTGActuation` binds an :class:`~mtg_envs.mtg.MTGSet` to a compiled model by
name (joint ``J`` is driven by the motors ``J_flexor`` and ``J_extensor``) and, before
every ``mj_step``, evaluates the vectorised numpy MTG on the current state and writes
each MTG torque to its motor's ``ctrl``. With MuJoCo's single-stage integrators
(Euler, implicitfast) this is exactly an actuator whose force is a function of
``(act, qpos, qvel)``, as user gain/bias callbacks would give, but:

* it is about 1.5x faster (measured on a 14-MTG biped: 30k vs 19.5k steps/s);
* it is local to one ``MjModel``/``MjData`` pair: MuJoCo's callbacks are global to the
  process and would act on every other model in it (Walker2d-v5, other envs, vector
  env workers) and would have to be installed in every worker.

Joint damping (eqs. 5, 7) is MuJoCo's own ``dof_damping``, set from the table: MuJoCo
applies ``-beta qdot`` in ``qfrc_passive`` and Euler integrates it implicitly.

A native (C plugin) implementation can replace this class behind the same two
methods, :meth:`torques` and :meth:`apply`.
"""

from __future__ import annotations

from dataclasses import replace

import mujoco
import numpy as np

from .mtg import MTGOptions, MTGSet, per_unit_torque


class MTGActuation:
    """Evaluate a model's MTGs on the current state and drive their motors.

    Args:
        model: the compiled MJCF; must hold, for every joint of ``mtgs``, a 1-DoF joint
            of that name and two motors ``<joint>_flexor`` / ``<joint>_extensor`` with
            unit gear and no control limits on it.
        mtgs: parameter table (e.g. :data:`mtg_envs.mtg.PENDULUM`).
        options: passive element, joint damping, fV smoothing switches.
    """

    def __init__(self, model: mujoco.MjModel, mtgs: MTGSet, options: MTGOptions = MTGOptions()):
        if options.passive and not mtgs.has_passive:
            raise ValueError(f"passive=True, but the {mtgs.name!r} parameter set has no "
                             "passive elements (no slack angle l0 for any MTG)")
        self.mtgs = mtgs
        self.options = options
        self.params = mtgs.arrays()
        # Damping is applied by MuJoCo (dof_damping), not in the per-MTG torques.
        self._torque_options = replace(options, damping=False)
        self.qpos_adr, self.dof_adr = self._bind_joints(model)
        self.actuator_ids = self._bind_actuators(model)
        self._mtg_qpos = self.qpos_adr[self.params.joint_of]
        self._mtg_dof = self.dof_adr[self.params.joint_of]
        self.names = mtgs.mtg_names
        if options.damping:
            model.dof_damping[self.dof_adr] = self.params.damping

    def _bind_joints(self, model):
        qpos, dof = [], []
        for name in self.mtgs.joint_names:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise ValueError(f"MTG joint {name!r} is not in the model; its joints are "
                                 f"{[model.joint(i).name for i in range(model.njnt)]}")
            if int(model.jnt_type[jid]) not in (int(mujoco.mjtJoint.mjJNT_HINGE),
                                                int(mujoco.mjtJoint.mjJNT_SLIDE)):
                raise ValueError(f"MTG joint {name!r} must be a hinge or slide joint")
            qpos.append(model.jnt_qposadr[jid])
            dof.append(model.jnt_dofadr[jid])
        return np.array(qpos), np.array(dof)

    def _bind_actuators(self, model):
        ids = []
        for name, joint in zip(self.mtgs.mtg_names,
                               np.repeat(self.mtgs.joint_names, 2)):
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
            if aid < 0:
                raise ValueError(f"the model has no actuator {name!r}: an MTG-driven MJCF needs "
                                 f"a motor '<joint>_flexor' and '<joint>_extensor' per joint")
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
            ok = (int(model.actuator_trntype[aid]) == int(mujoco.mjtTrn.mjTRN_JOINT)
                  and model.actuator_trnid[aid, 0] == jid
                  and model.actuator_gear[aid, 0] == 1.0
                  and int(model.actuator_gaintype[aid]) == int(mujoco.mjtGain.mjGAIN_FIXED)
                  and model.actuator_gainprm[aid, 0] == 1.0
                  and int(model.actuator_biastype[aid]) == int(mujoco.mjtBias.mjBIAS_NONE)
                  and int(model.actuator_dyntype[aid]) == int(mujoco.mjtDyn.mjDYN_NONE)
                  and not model.actuator_ctrllimited[aid]
                  and not model.actuator_forcelimited[aid])
            if not ok:
                raise ValueError(f"actuator {name!r} must be <motor joint={joint!r} gear='1' "
                                 "ctrllimited='false'/> (its ctrl is the MTG torque in N m)")
            ids.append(aid)
        return np.array(ids)

    @property
    def n(self) -> int:
        """Number of MTGs (two per joint)."""
        return len(self.actuator_ids)

    def torques(self, data: mujoco.MjData, activation: np.ndarray):
        """Per-MTG torques about each joint's model coordinate on the current state, N m."""
        # joint_torques() without the per-joint gather: index each MTG's joint directly.
        P = self.params
        theta = data.qpos[self._mtg_qpos] * P.flexion_sign
        theta_dot = data.qvel[self._mtg_dof] * P.flexion_sign
        return P.torque_scale * per_unit_torque(theta, theta_dot, activation, P,
                                                self._torque_options)

    def apply(self, data: mujoco.MjData, activation: np.ndarray) -> np.ndarray:
        """Write the MTG torques of the current state to ``data.ctrl``; return them."""
        tau = self.torques(data, activation)
        data.ctrl[self.actuator_ids] = tau
        return tau
