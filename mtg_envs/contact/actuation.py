"""The smooth contact applied in MuJoCo, integrated implicitly like the MTGs.

Each contact sphere ``S`` of the MJCF has a site ``S`` at its centre and four actuators
with site transmission relative to the world-fixed site ``contact_frame``:

* ``S_contact_z`` (gear ``0 0 1 0 0 0``) and ``S_contact_z_damper``: the normal force,
  along world z through the centre (the same line as through the lowest point);
* ``S_contact_x`` (gear ``1 0 0 0 -R 0``) and ``S_contact_x_damper``: the friction
  force along world x at the point ``R`` below the centre, the sphere's lowest point.
  The actuator's velocity is that point's x velocity, the slip of the law.

The dampers are ``<general gaintype="affine" gainprm="0 0 -1">`` (force ``-ctrl *
velocity``). Before every ``mj_step`` :class:`ContactActuation` evaluates
:func:`~mtg_envs.contact.spheres.contact_function` on the current ``qpos, qvel`` and
writes its controls: the law linearised in each direction's own velocity, intercept to
the motor and minus the slope to the damper. The actuator forces then add up to the
law's forces at the current state exactly, and ``implicitfast`` takes the dampers'
velocity derivatives into its implicit step, so the contact's stiff damping (Hunt-
Crossley ``1.5 c f_H``, about 1 kN s/m in stance, and the friction's ``mu f_n / v_tr``,
about 3 kN s/m) does not limit the time step. The normal-to-friction coupling and the
elastic (position) part stay explicit.

With ``contact="smooth"`` the envs switch MuJoCo's own contact off for the spheres
(``contype = conaffinity = 0``): MuJoCo then sees no contacts at all, and the spheres
act only through these actuators. The evaluator is the CasADi function compiled to C
(:mod:`mtg_envs.native`), or, without a compiler, CasADi's own virtual machine.
"""

from __future__ import annotations

import os
import warnings

import mujoco
import numpy as np

from ..actuation import BACKEND_ENV, IMPLICIT_INTEGRATORS
from .spheres import ContactSpheres, contact_function, read_spheres

FRAME_SITE = "contact_frame"


def actuator_names(sphere: str) -> tuple:
    """Normal motor, tangential motor, normal damper, tangential damper of ``sphere``."""
    return (f"{sphere}_contact_z", f"{sphere}_contact_x", f"{sphere}_contact_z_damper",
            f"{sphere}_contact_x_damper")


def contact_actuators_mjcf(sphere: str, radius: float) -> list:
    """The MJCF lines of ``sphere``'s four contact actuators (see the module docstring)."""
    z, x, zd, xd = actuator_names(sphere)
    common = f'site="{sphere}" refsite="{FRAME_SITE}" ctrllimited="false"'
    gx = f"1 0 0 0 {-radius:g} 0"
    damper = 'gaintype="affine" gainprm="0 0 -1"'
    return [f'<motor name="{z}" {common} gear="0 0 1 0 0 0"/>',
            f'<motor name="{x}" {common} gear="{gx}"/>',
            f'<general name="{zd}" {common} gear="0 0 1 0 0 0" {damper}/>',
            f'<general name="{xd}" {common} gear="{gx}" {damper}/>']


class ContactActuation:
    """Drive a model's contact actuators from the smooth contact law.

    Args:
        model: compiled MJCF with contact spheres (:func:`~.spheres.read_spheres`) and
            their actuators (:func:`contact_actuators_mjcf`); integrator ``implicitfast``
            or ``implicit``.
        backend: ``"auto"`` (compiled C when a compiler works, else CasADi's VM, with a
            warning), ``"native"`` or ``"casadi"``. ``MTG_ENVS_BACKEND=numpy`` selects
            the uncompiled path too.

    Use: :meth:`bind` to an ``MjData``, then :meth:`apply` before every ``mj_step``;
    :attr:`force` holds the forces on the spheres at the last call (N, world, ``(n, 3)``).
    """

    def __init__(self, model: mujoco.MjModel, backend: str = "auto"):
        if backend not in ("auto", "native", "casadi"):
            raise ValueError(f"backend must be 'auto', 'native' or 'casadi', got {backend!r}")
        if int(model.opt.integrator) not in IMPLICIT_INTEGRATORS:
            raise ValueError("the smooth contact needs MuJoCo's implicitfast or implicit "
                             "integrator (its damping is integrated implicitly)")
        self.spheres: ContactSpheres = read_spheres(model)
        motors, dampers = [], []
        for n, r in zip(self.spheres.names, self.spheres.radii):
            ids = []
            for aname in actuator_names(n):
                aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, aname)
                if aid < 0:
                    raise ValueError(f"contact sphere {n!r} has no actuator {aname!r}; its four "
                                     f"actuators are: {' '.join(contact_actuators_mjcf(n, r))}")
                ids.append(aid)
            gears = ((0, 0, 1, 0, 0, 0), (1, 0, 0, 0, -r, 0)) * 2
            for aid, gear in zip(ids, gears):
                if int(model.actuator_trntype[aid]) != int(mujoco.mjtTrn.mjTRN_SITE) \
                        or model.actuator_trnid[aid, 0] != mujoco.mj_name2id(
                            model, mujoco.mjtObj.mjOBJ_SITE, n) \
                        or not np.allclose(model.actuator_gear[aid], gear):
                    raise ValueError(f"actuator {model.actuator(aid).name!r} must act through "
                                     f"site {n!r} with gear {gear}")
            motors += ids[:2]
            dampers += ids[2:]
        self._ctrl_ids = np.array(motors + dampers)  # the order of contact_function's ctrl
        self.function = contact_function(model, self.spheres)
        self.n = self.spheres.n
        self.F = np.zeros(3 * self.n)      # column-major 3 x n, as CasADi writes it
        self.P = np.zeros(3 * self.n)
        self._ctrl = np.zeros(4 * self.n)
        self.backend = "casadi" if os.environ.get(BACKEND_ENV) == "numpy" else backend
        self._data = None
        self._native = None

    @property
    def force(self) -> np.ndarray:
        """Forces on the spheres at the last :meth:`apply`, ``(n, 3)`` N, world frame."""
        return self.F.reshape(self.n, 3)

    @property
    def point(self) -> np.ndarray:
        """Their application points (the spheres' lowest points), ``(n, 3)`` m."""
        return self.P.reshape(self.n, 3)

    def bind(self, data: mujoco.MjData) -> None:
        self._data = data
        self._native = None
        if self.backend in ("auto", "native"):
            try:
                from ..native import NativeFunction

                self._native = NativeFunction(self.function, [data.qpos, data.qvel],
                                              [self.F, self.P, self._ctrl])
            except Exception as e:
                if self.backend == "native":
                    raise
                warnings.warn(f"mtg_envs: compiled contact unavailable ({e}); using CasADi's "
                              "virtual machine (slower, same results)", RuntimeWarning,
                              stacklevel=2)
                self.backend = "casadi"

    def apply(self) -> None:
        """Write the contact actuators' controls for the bound MjData's current state."""
        d = self._data
        if d is None:
            raise RuntimeError("ContactActuation.apply needs bind(data) first")
        if self._native is not None:
            self._native()
        else:
            F, P, ctrl = self.function(d.qpos, d.qvel)
            self.F[:] = np.asarray(F).ravel(order="F")
            self.P[:] = np.asarray(P).ravel(order="F")
            self._ctrl[:] = np.asarray(ctrl).ravel()
        d.ctrl[self._ctrl_ids] = self._ctrl
