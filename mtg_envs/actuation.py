"""MTG actuation of a MuJoCo model: the bridge between the MTG table and an MJCF.

:class:`MTGActuation` binds an :class:`~mtg_envs.mtg.MTGSet` to a compiled model by
name (joint ``J`` is driven by the motors ``J_flexor`` and ``J_extensor`` and the
velocity damper ``J_mtg_damper``), owns the MTGs' activation state, and, before every
``mj_step``, evaluates the MTGs on the current state and writes their actuator controls.

Stiffness and how it is integrated
----------------------------------
An MTG's torque depends steeply on its joint's velocity: fV has slopes 5 and 10 per
unit of normalised velocity at rest and Table 3's ``qdot_max`` is as low as 0.38 rad/s
(lumbar), so ``dtau/dqdot`` reaches thousands of N m s/rad. Held constant over a 2 ms
step (an explicit treatment), ``h * (-dtau/dqdot) / I`` is far above the explicit limit
of 2 at the lumbar and ankles and the joint velocities oscillate from step to step.

So each physics step, every MTG's torque is linearised in its joint velocity about the
current state, ``tau(qdot) ~ tau(qdot_k) + s (qdot - qdot_k)`` with the exact slope
``s = dtau/dqdot <= 0`` (CasADi's derivative of the same expression, or a complex step
of the numpy one). The intercept ``tau(qdot_k) - s qdot_k`` goes to the MTG's motor and
the joint's ``-s_flexor - s_extensor`` to the ``ctrl`` of its damper, a
``<general gaintype="affine" gainprm="0 0 -1">`` actuator whose force is
``-ctrl * qdot``. At the current state the actuator forces add up to the MTG torques
exactly (``qfrc_actuator`` holds them); MuJoCo's ``implicitfast``/``implicit``
integrators take the damper's velocity derivative into the implicit step, so the
velocity update is linearly implicit (Rosenbrock-Euler) in the MTGs: stable for any
step and first-order convergent. The slope lives in ``MjData.ctrl``, not in the model,
so one ``MjModel`` may serve many ``MjData`` (threads, ``mujoco.rollout``); Table 3's
joint damping stays in ``dof_damping`` untouched. ``implicit=False`` writes the plain
torques instead (explicit; only for comparison or for models without dampers).

Why not MuJoCo's gain/bias callbacks: they are slower (docs: design) and global to the
process, acting on every other model in it (Walker2d-v5, other envs, vector-env
workers); this class is local to one model. The same scheme inside ``mj_step``, as a
MuJoCo actuator plugin compiled from the same equations, is :mod:`mtg_envs.plugin`.

Evaluators
----------
Two interchangeable evaluators compute the same equations (:mod:`mtg_envs.mtg`):

* ``"native"``: the CasADi expression of the MTGs, their slopes and the activation
  dynamics, generated as C by CasADi, compiled once (cached) and called through ctypes
  on MjData's own buffers (:mod:`mtg_envs.native`);
* ``"numpy"``: the vectorised numpy evaluation (an order of magnitude slower: numpy's
  per-call overhead; figures in the docs' benchmark).

``backend="auto"`` (default) uses native code when a C compiler works, else numpy
(with a warning); ``MTG_ENVS_BACKEND=numpy`` forces numpy everywhere.

Activation: with ``activation_dynamics`` the excitation ``u`` drives
``da/dt = activation_rate(u, a)`` (explicit Euler at the physics step, clipped to
[0, 1], after the step as MuJoCo integrates ``act``); without, ``a = u``.

Joint damping (eqs. 5, 7) is MuJoCo's own ``dof_damping``, set from the table: MuJoCo
applies ``-beta qdot`` in ``qfrc_passive`` and integrates it implicitly.
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import replace

import casadi as ca
import mujoco
import numpy as np

from .checks import flag
from .mtg import MTGOptions, MTGSet, activation_rate, per_unit_torque
from .mtg.backend import backend_of

BACKEND_ENV = "MTG_ENVS_BACKEND"

#: Integrators that treat actuator velocity derivatives implicitly.
IMPLICIT_INTEGRATORS = tuple(int(getattr(mujoco.mjtIntegrator, name)) for name in
                             ("mjINT_IMPLICIT", "mjINT_IMPLICITFAST", "mjINT_DISCRETE")
                             if hasattr(mujoco.mjtIntegrator, name))


def damper_mjcf(joint: str) -> str:
    """The MJCF element of ``joint``'s MTG velocity damper (force ``-ctrl * qdot``)."""
    return (f'<general name="{joint}_mtg_damper" joint="{joint}" gaintype="affine" '
            'gainprm="0 0 -1" ctrllimited="false"/>')


def _actuator_is(model, aid, joint_id, *, gaintype, gainprm):
    """Joint transmission with unit gear, no dynamics/bias/limits, the given gain."""
    return (int(model.actuator_trntype[aid]) == int(mujoco.mjtTrn.mjTRN_JOINT)
            and model.actuator_trnid[aid, 0] == joint_id
            and model.actuator_gear[aid, 0] == 1.0
            and int(model.actuator_gaintype[aid]) == int(gaintype)
            and np.array_equal(model.actuator_gainprm[aid, :3], gainprm)
            and int(model.actuator_biastype[aid]) == int(mujoco.mjtBias.mjBIAS_NONE)
            and int(model.actuator_dyntype[aid]) == int(mujoco.mjtDyn.mjDYN_NONE)
            and not model.actuator_ctrllimited[aid]
            and not model.actuator_forcelimited[aid])


class MTGActuation:
    """Evaluate a model's MTGs on the current state and drive their actuators.

    Args:
        model: the compiled MJCF; must hold, for every joint of ``mtgs``, a 1-DoF joint
            of that name, two motors ``<joint>_flexor`` / ``<joint>_extensor`` with unit
            gear and no control limits, and (with ``implicit``) a velocity damper
            ``<general name="<joint>_mtg_damper" joint="<joint>" gaintype="affine"
            gainprm="0 0 -1" ctrllimited="false"/>``; with ``implicit`` the integrator
            must be ``implicitfast`` or ``implicit``.
        mtgs: parameter table (e.g. :data:`mtg_envs.mtg.PENDULUM`).
        options: passive element, joint damping, fV smoothing switches.
        activation_dynamics: excitations drive first-order activation dynamics.
        backend: ``"auto"``, ``"native"`` or ``"numpy"`` (see the module docstring).
        implicit: integrate the MTGs' velocity dependence implicitly through the dampers
            (default; see the module docstring). ``False`` holds each torque constant
            over the physics step (explicit: unstable at 2 ms with Table 3's MTGs).

    Use: :meth:`bind` to an ``MjData`` (once), :meth:`set_excitation` once per env
    step, :meth:`apply` before every ``mj_step``, :meth:`reset` at episode start. Both
    evaluators run :meth:`_step`, the numpy one directly, the native one as C generated
    from its CasADi expression.
    """

    def __init__(self, model: mujoco.MjModel, mtgs: MTGSet, options: MTGOptions = MTGOptions(),
                 activation_dynamics: bool = False, backend: str = "auto",
                 implicit: bool = True):
        if options.passive and not mtgs.has_passive:
            raise ValueError(f"passive=True, but the {mtgs.name!r} parameter set has no "
                             "passive elements (no slack angle l0 for any MTG)")
        if backend not in ("auto", "native", "numpy"):
            raise ValueError(f"backend must be 'auto', 'native' or 'numpy', got {backend!r}")
        self.implicit = flag("mtg_implicit", implicit)
        if self.implicit and int(model.opt.integrator) not in IMPLICIT_INTEGRATORS:
            name = mujoco.mjtIntegrator(int(model.opt.integrator)).name[6:]
            raise ValueError(
                f"implicit MTG actuation needs MuJoCo's implicitfast or implicit integrator "
                f"(the model uses {name}): set <option integrator=\"implicitfast\"/> in the "
                "MJCF, or pass implicit=False to hold the torques explicitly (unstable with "
                "stiff MTGs at millisecond steps)")
        self.mtgs = mtgs
        self.options = options
        self.params = mtgs.arrays()
        self.activation_dynamics = flag("activation_dynamics", activation_dynamics)
        self.dt = float(model.opt.timestep)
        # Damping is applied by MuJoCo (dof_damping), not in the per-MTG torques.
        self._torque_options = replace(options, damping=False)
        self.qpos_adr, self.dof_adr = self._bind_joints(model)
        self.actuator_ids = self._bind_motors(model)
        self.damper_ids = self._bind_dampers(model)
        self.names = mtgs.mtg_names
        self._qpos_idx = self.qpos_adr[self.params.joint_of].tolist()  # per MTG
        self._dof_idx = self.dof_adr[self.params.joint_of].tolist()
        if options.damping:
            model.dof_damping[self.dof_adr] = self.params.damping
        self._nq, self._nv = model.nq, model.nv
        n = self.n
        self.excitation = np.zeros(n)
        self.torque = np.zeros(n)
        self._ctrl_ids = np.concatenate([self.actuator_ids, self.damper_ids])
        self._ctrl = np.zeros(len(self._ctrl_ids))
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

    def _bind_motors(self, model):
        ids = []
        for name, joint in zip(self.mtgs.mtg_names, np.repeat(self.mtgs.joint_names, 2)):
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
            if aid < 0:
                raise ValueError(f"the model has no actuator {name!r}: an MTG-driven MJCF needs "
                                 f"a motor '<joint>_flexor' and '<joint>_extensor' per joint")
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
            if not _actuator_is(model, aid, jid, gaintype=mujoco.mjtGain.mjGAIN_FIXED,
                                gainprm=(1.0, 0.0, 0.0)):
                raise ValueError(f"actuator {name!r} must be <motor joint={joint!r} gear='1' "
                                 "ctrllimited='false'/> (its ctrl is the MTG torque in N m)")
            ids.append(aid)
        return np.array(ids)

    def _bind_dampers(self, model):
        """The joints' ``<joint>_mtg_damper`` actuators (required with ``implicit``)."""
        ids = []
        for joint in self.mtgs.joint_names:
            name = f"{joint}_mtg_damper"
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
            fix = damper_mjcf(joint)
            if aid < 0:
                if not self.implicit:
                    continue
                raise ValueError(f"the model has no actuator {name!r}: implicit MTG actuation "
                                 f"needs a velocity damper per joint, {fix} (or implicit=False)")
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
            if not _actuator_is(model, aid, jid, gaintype=mujoco.mjtGain.mjGAIN_AFFINE,
                                gainprm=(0.0, 0.0, -1.0)):
                raise ValueError(f"actuator {name!r} must be {fix} (force = -ctrl * qdot, "
                                 "ctrl the MTGs' velocity slope in N m s/rad)")
            ids.append(aid)
        if ids and len(ids) != len(self.mtgs.joints):
            raise ValueError("MTG dampers must exist for all MTG joints or for none")
        return np.array(ids, dtype=int)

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
        """MTG torques, actuator controls and the next activation.

        Returns ``(tau, ctrl, next_act)``: each MTG's torque about its model coordinate
        at this state (N m), the controls of the MTG motors then the dampers (see the
        module docstring), and the activation after the physics step. One body for both
        evaluators: called with numpy arrays (the numpy backend) and with CasADi symbols
        (the expression that is compiled for the native backend).
        """
        b = backend_of(qpos, act, u)
        P = self.params
        a = act if self.activation_dynamics else u
        theta = b.take(qpos, self._qpos_idx) * P.flexion_sign

        def torque(velocity):  # per-MTG torque about q as a function of qvel
            theta_dot = b.take(velocity, self._dof_idx) * P.flexion_sign
            return P.torque_scale * per_unit_torque(theta, theta_dot, a, P,
                                                    self._torque_options)

        if self.implicit:
            # Each MTG depends on one dof's velocity, so the derivative along ones is its
            # own slope; fV and the passive damping rise with lengthening, so it is <= 0
            # (the clip only guards the invariant the damper needs: ctrl >= 0).
            tau, slope = b.directional_derivative(torque, qvel)
            slope = b.fmin(slope, 0.0)
            ctrl = b.concat([tau - slope * b.take(qvel, self._dof_idx),
                             -(slope[0::2] + slope[1::2])])
        else:
            tau = torque(qvel)
            ctrl = b.concat([tau, 0.0 * tau[0::2]]) if len(self.damper_ids) else tau
        if not self.activation_dynamics:
            return tau, ctrl, u
        rate = activation_rate(u, act, self.mtgs.tau_act, self.mtgs.tau_deact)
        return tau, ctrl, b.fmin(b.fmax(act + self.dt * rate, 0.0), 1.0)

    def _step_function(self) -> ca.Function:
        """CasADi function (qpos, qvel, act, u) -> (tau per MTG, ctrl, next act)."""
        qpos, qvel = ca.SX.sym("qpos", self._nq), ca.SX.sym("qvel", self._nv)
        act, u = ca.SX.sym("act", self.n), ca.SX.sym("u", self.n)
        kind = "implicit" if self.implicit else "explicit"
        # CasADi (and C) names: letters, digits, single underscores. The numbers are in the
        # generated source, whose hash keys the cached library, so names may coincide.
        label = re.sub(r"[^A-Za-z0-9]+", "_", self.mtgs.name).strip("_") or "table"
        return ca.Function(f"mtg_step_{label}_{kind}", [qpos, qvel, act, u],
                           list(self._step(qpos, qvel, act, u)))

    def _build_native(self, data):
        from .native import NativeFunction

        fun = self._step_function()
        # two bindings, alternating which activation buffer is current
        return [NativeFunction(fun, [data.qpos, data.qvel, self._act[k], self.excitation],
                               [self.torque, self._ctrl, self._act[1 - k]]) for k in (0, 1)]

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

    @property
    def torque_options(self) -> MTGOptions:
        """The options of the per-MTG torques (joint damping is MuJoCo's dof_damping)."""
        return self._torque_options

    @property
    def velocity_slope(self) -> np.ndarray:
        """Per joint, minus the MTGs' combined ``dtau/dqdot`` at the last :meth:`apply`
        (N m s/rad, >= 0): the damping handed to the implicit integrator (zeros when
        ``implicit=False``)."""
        return self._ctrl[self.n:] if len(self.damper_ids) else np.zeros(len(self.mtgs.joints))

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
        """Write the controls for the bound MjData's state, advance the activation.

        Returns each MTG's torque about its coordinate at this state (N m; a buffer
        overwritten by the next call). The motors' ``ctrl`` holds the linearisation's
        intercepts, not these torques (module docstring); ``qfrc_actuator`` sums them.
        """
        data = self._data
        if data is None:
            raise RuntimeError("MTGActuation.apply needs bind(data) first")
        if self._native is not None:
            self._native[0]()
            self._native.reverse()
        else:
            tau, ctrl, nxt = self._step(data.qpos, data.qvel, self._act[0], self.excitation)
            self.torque[:] = tau
            self._ctrl[:] = ctrl
            self._act[1][:] = nxt
        data.ctrl[self._ctrl_ids] = self._ctrl
        self._act.reverse()  # the next activation becomes current
        return self.torque
