"""The environments' side of the MTG plugin: :class:`PluginActuation`.

With ``mtg_backend="plugin"`` an environment's model is its MTG MJCF rewritten with the
plugin's actuators (:func:`~mtg_envs.plugin.mjcf.plugin_xml`), and MuJoCo computes the
MTGs inside ``mj_step``. This class gives the environment the interface of
:class:`~mtg_envs.actuation.MTGActuation` over that model: excitations go to the plugin
actuators' ``ctrl``, activations live in ``MjData.act`` (with activation dynamics), and
each MTG's torque of a step is its actuator's force plus its damper's.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..checks import flag
from ..mtg import MTGOptions, MTGSet
from .mjcf import plugin_xml


def plugin_model(xml_file: str, mtgs: MTGSet | None = None, options: MTGOptions = MTGOptions(),
                 *, activation_dynamics: bool = False, implicit: bool = True,
                 contact: bool = False) -> mujoco.MjModel:
    """Compile ``xml_file`` with the plugins' actuators in place of its MTG motors (with
    ``mtgs``) and of its contact motors (with ``contact``): see
    :func:`~mtg_envs.plugin.mjcf.plugin_xml`. The library is built and registered first."""
    from .build import last_error, load

    load()
    kwargs = {} if mtgs is None else dict(activation_dynamics=activation_dynamics,
                                          options=options, implicit=implicit)
    xml, assets = plugin_xml(xml_file, mtgs, contact=contact, **kwargs)
    try:
        return mujoco.MjModel.from_xml_string(xml, assets)
    except ValueError as e:
        detail = last_error()
        raise ValueError(f"{xml_file} with the MTG plugin: {detail or e}") from e


class PluginActuation:
    """The MTGs of a plugin model, seen as :class:`~mtg_envs.actuation.MTGActuation`.

    Args:
        model: compiled by :func:`plugin_model` with the same ``mtgs`` and switches.
        mtgs, options, activation_dynamics, implicit: as for ``MTGActuation``.

    :meth:`apply` before every ``mj_step`` only records the activation the step uses;
    after the step :attr:`torque` holds each MTG's torque about its coordinate at the
    step's initial state (N m), as ``MTGActuation.apply`` returns it.
    """

    backend = "plugin"

    def __init__(self, model: mujoco.MjModel, mtgs: MTGSet, options: MTGOptions = MTGOptions(),
                 activation_dynamics: bool = False, implicit: bool = True):
        if options.passive and not mtgs.has_passive:
            raise ValueError(f"passive=True, but the {mtgs.name!r} parameter set has no "
                             "passive elements (no slack angle l0 for any MTG)")
        self.mtgs, self.options = mtgs, options
        self.params = mtgs.arrays()
        self.activation_dynamics = flag("activation_dynamics", activation_dynamics)
        self.implicit = flag("mtg_implicit", implicit)
        self.names = mtgs.mtg_names

        def ids(names):
            out = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in names]
            if min(out) < 0:
                raise ValueError(f"the model lacks the plugin actuators {names}: compile it "
                                 "with mtg_envs.plugin.actuation.plugin_model")
            return np.array(out)

        self.actuator_ids = ids(self.names)
        if np.any(model.actuator_plugin[self.actuator_ids] < 0):
            raise ValueError("the MTG actuators are not mtg_envs.mtg plugin actuators")
        self._damper_ids = ids([f"{n}_damper" for n in self.names]) if implicit else None
        joints = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in mtgs.joint_names]
        #: the MTG joints' dof addresses (table order)
        self.dof_adr = model.jnt_dofadr[joints]
        self._ctrl = model.actuator_ctrladr[self.actuator_ids]
        self._act = model.actuator_actadr[self.actuator_ids]
        if activation_dynamics and np.any(model.actuator_actnum[self.actuator_ids] != 1):
            raise ValueError("activation_dynamics=True needs the plugin actuators' actdim=1")
        if options.damping:  # eqs. 5, 7: MuJoCo's joint damping, as MTGActuation sets it
            model.dof_damping[self.dof_adr] = self.params.damping
        self.excitation = np.zeros(self.n)
        self._static = np.zeros(self.n)  # the activation without activation dynamics
        self._used = np.zeros(self.n)
        self._data = None

    @property
    def n(self) -> int:
        """Number of MTGs (two per joint)."""
        return len(self.actuator_ids)

    def bind(self, data: mujoco.MjData) -> None:
        """Attach to the MjData whose ctrl and act are used."""
        self._data = data

    @property
    def activation(self) -> np.ndarray:
        """Activation state (used by the next step)."""
        if self.activation_dynamics:
            return self._data.act[self._act].copy()
        return self._static.copy()

    @property
    def last_activation(self) -> np.ndarray:
        """Activation used by the last step."""
        return self._used if self.activation_dynamics else self.excitation

    @property
    def torque(self) -> np.ndarray:
        """Each MTG's torque about its coordinate in the last step (N m)."""
        return self.torque_of(self._data.actuator_force)

    def torque_of(self, actuator_force) -> np.ndarray:
        """Each MTG's torque (N m, a new array) from MuJoCo's ``actuator_force`` (``(nu,)``
        of one MjData or ``(nsim, nu)`` of a batch): its actuator's force plus its
        damper's (the implicit velocity term's share)."""
        tau = actuator_force[..., self.actuator_ids]  # (a copy: fancy indexing)
        if self._damper_ids is not None:
            tau += actuator_force[..., self._damper_ids]
        return tau

    @property
    def torque_options(self) -> MTGOptions:
        from dataclasses import replace

        return replace(self.options, damping=False)

    @property
    def velocity_slope(self) -> np.ndarray:
        """Per joint, minus the MTGs' combined ``dtau/dqdot`` at the last step (N m s/rad)."""
        if self._damper_ids is None:
            return np.zeros(len(self.mtgs.joints))
        s = self._data.ctrl[self._damper_ids]
        return s[0::2] + s[1::2]

    def reset(self, activation=None) -> None:
        """Activations to ``activation`` (default 0), excitations to 0."""
        value = 0.0 if activation is None else activation
        if self.activation_dynamics:
            self._data.act[self._act] = value
        self._static[:] = value
        self.excitation[:] = 0.0
        self._data.ctrl[self._ctrl] = 0.0

    def set_excitation(self, u) -> None:
        """Excitations (or activations, without activation dynamics) for the next steps."""
        self.excitation[:] = u
        self._static[:] = u
        self._data.ctrl[self._ctrl] = self.excitation

    def apply(self) -> np.ndarray | None:
        """Before an ``mj_step``: record the activation it uses (the plugin does the rest)."""
        if self.activation_dynamics:
            self._used[:] = self._data.act[self._act]
        return None
