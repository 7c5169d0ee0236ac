"""MTG actuation of a MuJoCo model: the bridge between the MTG table and an MJCF.

:class:`MTGActuation` binds an :class:`~mtg_envs.mtg.MTGSet` to a compiled model by
name (joint ``J`` is driven by the motors ``J_flexor`` and ``J_extensor``), owns the
MTGs' activation state, and, before every ``mj_step``, evaluates the MTGs on the
current state and writes each torque to its motor's ``ctrl``. With MuJoCo's
single-stage integrators (Euler, implicitfast) this is exactly an actuator whose force
is a function of ``(act, qpos, qvel)``, as user gain/bias callbacks would give, but:

* it is faster (measured on a 14-MTG biped: numpy 30k vs callbacks 19.5k steps/s);
* it is local to one ``MjModel``/``MjData`` pair: MuJoCo's callbacks are global to the
  process and would act on every other model in it (Walker2d-v5, other envs, vector
  env workers) and would have to be installed in every worker.

Two interchangeable evaluators compute the same equations (:mod:`mtg_envs.mtg`):

* ``"native"``: the CasADi expression of the MTGs and activation dynamics, generated
  as C by CasADi, compiled once (cached) and called through ctypes on MjData's own
  buffers (:mod:`mtg_envs.native`): about 2 us per call for 14 MTGs;
* ``"numpy"``: the vectorised numpy evaluation (about 22 us per call, numpy's per-call
  overhead).

``backend="auto"`` (default) uses native code when a C compiler works, else numpy
(with a warning); ``MTG_ENVS_BACKEND=numpy`` forces numpy everywhere.

Activation: with ``activation_dynamics`` the excitation ``u`` drives
``da/dt = activation_rate(u, a)`` (explicit Euler at the physics step, clipped to
[0, 1], after the step as MuJoCo integrates ``act``); without, ``a = u``.

Joint damping (eqs. 5, 7) is MuJoCo's own ``dof_damping``, set from the table: MuJoCo
applies ``-beta qdot`` in ``qfrc_passive`` and Euler integrates it implicitly.
"""

from __future__ import annotations

import os
import warnings
from dataclasses import replace

import casadi as ca
import mujoco
import numpy as np

from .mtg import MTGOptions, MTGSet, activation_rate, per_unit_torque
from .mtg.backend import backend_of

BACKEND_ENV = "MTG_ENVS_BACKEND"


class MTGActuation:
    """Evaluate a model's MTGs on the current state and drive their motors.

    Args:
        model: the compiled MJCF; must hold, for every joint of ``mtgs``, a 1-DoF joint
            of that name and two motors ``<joint>_flexor`` / ``<joint>_extensor`` with
            unit gear and no control limits on it.
        mtgs: parameter table (e.g. :data:`mtg_envs.mtg.PENDULUM`).
        options: passive element, joint damping, fV smoothing switches.
        activation_dynamics: excitations drive first-order activation dynamics.
        backend: ``"auto"``, ``"native"`` or ``"numpy"`` (see the module docstring).

    Use: :meth:`bind` to an ``MjData`` (once), :meth:`set_excitation` once per env
    step, :meth:`apply` before every ``mj_step``, :meth:`reset` at episode start. Both
    evaluators run :meth:`_step`, the numpy one directly, the native one as C generated
    from its CasADi expression.
    """

    def __init__(self, model: mujoco.MjModel, mtgs: MTGSet, options: MTGOptions = MTGOptions(),
                 activation_dynamics: bool = False, backend: str = "auto"):
        if options.passive and not mtgs.has_passive:
            raise ValueError(f"passive=True, but the {mtgs.name!r} parameter set has no "
                             "passive elements (no slack angle l0 for any MTG)")
        if backend not in ("auto", "native", "numpy"):
            raise ValueError(f"backend must be 'auto', 'native' or 'numpy', got {backend!r}")
        self.mtgs = mtgs
        self.options = options
        self.params = mtgs.arrays()
        self.activation_dynamics = bool(activation_dynamics)
        self.dt = float(model.opt.timestep)
        # Damping is applied by MuJoCo (dof_damping), not in the per-MTG torques.
        self._torque_options = replace(options, damping=False)
        self.qpos_adr, self.dof_adr = self._bind_joints(model)
        self.actuator_ids = self._bind_actuators(model)
        self.names = mtgs.mtg_names
        self._qpos_idx = self.qpos_adr[self.params.joint_of].tolist()  # per MTG
        self._dof_idx = self.dof_adr[self.params.joint_of].tolist()
        if options.damping:
            model.dof_damping[self.dof_adr] = self.params.damping
        self._nq, self._nv = model.nq, model.nv
        n = self.n
        self.excitation = np.zeros(n)
        self.torque = np.zeros(n)
        self._act = [np.zeros(n), np.zeros(n)]  # current, next (swapped after each apply)
        self._data = None
        self._native = None
        if os.environ.get(BACKEND_ENV) == "numpy":
            backend = "numpy"
        self.backend = backend

    # --- binding --------------------------------------------------------------------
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
        for name, joint in zip(self.mtgs.mtg_names, np.repeat(self.mtgs.joint_names, 2)):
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

    def bind(self, data: mujoco.MjData) -> None:
        """Attach to the MjData whose state is read and whose ctrl is written."""
        self._data = data
        self._native = None
        if self.backend in ("auto", "native"):
            try:
                self._native = self._build_native(data)
            except Exception as e:  # compiler missing or failing
                if self.backend == "native":
                    raise
                warnings.warn(f"mtg_envs: native MTG evaluation unavailable ({e}); using "
                              "numpy (slower, same results)", RuntimeWarning, stacklevel=2)
                self.backend = "numpy"

    def _step(self, qpos, qvel, act, u):
        """MTG torques about the model coordinates and the next activation.

        One body for both evaluators: called with numpy arrays (the numpy backend) and
        with CasADi symbols (the expression that is compiled for the native backend).
        """
        b = backend_of(qpos, act, u)
        P = self.params
        a = act if self.activation_dynamics else u
        theta = b.take(qpos, self._qpos_idx) * P.flexion_sign
        theta_dot = b.take(qvel, self._dof_idx) * P.flexion_sign
        tau = P.torque_scale * per_unit_torque(theta, theta_dot, a, P, self._torque_options)
        if not self.activation_dynamics:
            return tau, u
        rate = activation_rate(u, act, self.mtgs.tau_act, self.mtgs.tau_deact)
        return tau, b.fmin(b.fmax(act + self.dt * rate, 0.0), 1.0)

    def _step_function(self) -> ca.Function:
        """CasADi function (qpos, qvel, act, u) -> (tau per MTG, next act)."""
        qpos, qvel = ca.SX.sym("qpos", self._nq), ca.SX.sym("qvel", self._nv)
        act, u = ca.SX.sym("act", self.n), ca.SX.sym("u", self.n)
        return ca.Function("mtg_step_" + self.mtgs.name, [qpos, qvel, act, u],
                           list(self._step(qpos, qvel, act, u)))

    def _build_native(self, data):
        from .native import NativeFunction

        fun = self._step_function()
        # two bindings, alternating which activation buffer is current
        return [NativeFunction(fun, [data.qpos, data.qvel, self._act[k], self.excitation],
                               [self.torque, self._act[1 - k]]) for k in (0, 1)]

    # --- state ----------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of MTGs (two per joint)."""
        return len(self.actuator_ids)

    @property
    def activation(self) -> np.ndarray:
        """Activation state (used by the next :meth:`apply`)."""
        return self._act[0]

    @property
    def last_activation(self) -> np.ndarray:
        """Activation used by the last :meth:`apply`."""
        return self._act[1] if self.activation_dynamics else self.excitation

    def reset(self, activation=None) -> None:
        for buf in self._act:
            buf[:] = 0.0 if activation is None else activation
        self.excitation[:] = 0.0

    def set_excitation(self, u) -> None:
        """Excitations (or activations, without activation dynamics) for the next steps."""
        self.excitation[:] = u
        if not self.activation_dynamics:
            self._act[0][:] = u

    # --- evaluation -------------------------------------------------------------------
    def apply(self) -> np.ndarray:
        """Write the MTG torques of the bound MjData's state to ``ctrl``, advance the
        activation. Returns the torques (N m, a buffer overwritten by the next call)."""
        data = self._data
        if data is None:
            raise RuntimeError("MTGActuation.apply needs bind(data) first")
        if self._native is not None:
            self._native[0]()
            self._native.reverse()
        else:
            tau, nxt = self._step(data.qpos, data.qvel, self._act[0], self.excitation)
            self.torque[:] = tau
            self._act[1][:] = nxt
        data.ctrl[self.actuator_ids] = self.torque
        self._act.reverse()  # the next activation becomes current
        return self.torque
