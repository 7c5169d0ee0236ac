"""The contact spheres and parameters of an MJCF model, and their CasADi contact function.

The MJCF is the model: it names the spheres and holds the law's parameters in
``<custom>``::

    <text name="smooth_contact_spheres" data="heel_r toe_r heel_l toe_l"/>
    <numeric name="smooth_contact_stiffness" data="3067776"/>   (one per parameter of
                                                                 ContactParameters)

Each name is a sphere ``<site>`` (its radius and centre in its body; MuJoCo applies the
force through it, see :mod:`.actuation`). A ``<geom>`` of the same name, if any, is the
sphere of MuJoCo's own contact (``contact="mujoco"``), which the smooth contact switches
off. The floor is the plane ``z = 0`` with normal ``+z``.

:func:`contact_function` composes the sphere kinematics
(:func:`~mtg_envs.dynamics.kinematics.point_kinematics`) with the law
(:mod:`.law`): ``(q, qdot) -> F, P, ctrl`` in world coordinates. The OCP calls it
symbolically; the simulator calls the same function compiled to C.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import mujoco
import numpy as np

from .law import ContactParameters, sphere_force

SPHERES_TEXT = "smooth_contact_spheres"
PARAM_PREFIX = "smooth_contact_"


@dataclass(frozen=True)
class ContactSpheres:
    """The model's contact spheres: names, body ids, body names, centres in the body
    frame (m), radii (m), and the shared law parameters."""

    names: tuple
    body_ids: tuple
    body_names: tuple
    centres: np.ndarray   # (n, 3)
    radii: np.ndarray     # (n,)
    params: ContactParameters

    @property
    def n(self) -> int:
        return len(self.names)



def has_smooth_contact(model: mujoco.MjModel) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, SPHERES_TEXT) >= 0


def _custom_text(model, name):
    tid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TEXT, name)
    adr, size = model.text_adr[tid], model.text_size[tid]
    return bytes(model.text_data[adr:adr + size - 1]).decode()


def read_spheres(model: mujoco.MjModel) -> ContactSpheres:
    """The contact spheres declared in the MJCF; ``ValueError`` naming what is missing."""
    if not has_smooth_contact(model):
        raise ValueError(f"the model declares no contact spheres: it needs <custom><text "
                         f"name=\"{SPHERES_TEXT}\" data=\"<sphere geom names>\"/></custom> "
                         "(the gait models written by `mtg-envs convert-osim` have it)")
    names = tuple(_custom_text(model, SPHERES_TEXT).split())
    if not names:
        raise ValueError(f"<text name=\"{SPHERES_TEXT}\"> names no sphere")
    bodies, centres, radii = [], [], []
    for n in names:
        sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, n)
        if sid < 0 or int(model.site_type[sid]) != int(mujoco.mjtGeom.mjGEOM_SPHERE):
            raise ValueError(f"contact sphere {n!r} needs a <site name={n!r} type=\"sphere\" "
                             "size=\"<radius>\"> at its centre, in its body")
        bodies.append(int(model.site_bodyid[sid]))
        centres.append(model.site_pos[sid].copy())
        radii.append(float(model.site_size[sid, 0]))
    values = {}
    for field in ContactParameters.__dataclass_fields__:
        nid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, PARAM_PREFIX + field)
        if nid >= 0:
            values[field] = float(model.numeric_data[model.numeric_adr[nid]])
    fid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    if fid >= 0 and (abs(model.geom_pos[fid, 2]) > 1e-12
                     or not np.allclose(model.geom_quat[fid], (1, 0, 0, 0))):
        raise ValueError("the smooth contact's floor is the plane z = 0: the 'floor' geom must "
                         "sit at z = 0 without rotation")
    return ContactSpheres(names, tuple(bodies), tuple(model.body(b).name for b in bodies),
                          np.array(centres), np.array(radii), ContactParameters(**values))


def _law_function(radius, params) -> ca.Function:
    """``(height, v_x, v_z) -> (F_x, F_z, dF_x/dv_x, dF_z/dv_z)`` of one sphere."""
    h, vx, vz = ca.SX.sym("h"), ca.SX.sym("vx"), ca.SX.sym("vz")
    fx, fz = sphere_force(h, vx, vz, radius, params)
    return ca.Function("law", [h, vx, vz], [fx, fz, ca.jacobian(fx, vx), ca.jacobian(fz, vz)])


def contact_function(model: mujoco.MjModel, spheres: ContactSpheres | None = None,
                     name="smooth_contact") -> ca.Function:
    """``(q, qdot) -> (F, P, ctrl)`` of the model's spheres.

    * ``F`` (3 x n): force on each sphere's body, N, world frame (y = 0: planar);
    * ``P`` (3 x n): its application point, the sphere's lowest point, m;
    * ``ctrl`` (4 n): the contact actuators' controls (:mod:`.actuation`): per sphere
      the normal and tangential motors' intercepts ``F - s v``, then their dampers'
      ``-s``, with ``s`` the force's slope in its own velocity clipped to ``<= 0``.
    """
    spheres = spheres or read_spheres(model)
    from ..dynamics.kinematics import point_kinematics, point_velocity, tree_kinematics

    q, qd = ca.SX.sym("q", model.nv), ca.SX.sym("qdot", model.nv)
    tree = tree_kinematics(model, q, qd)
    F, P, motors, dampers = [], [], [], []
    for b, c, r in zip(spheres.body_ids, spheres.centres, spheres.radii):
        centre, _ = point_kinematics(tree, b, c)
        low = centre - ca.DM([0.0, 0.0, r])
        v = point_velocity(tree, b, low)  # of the foot's point that is lowest now
        fx, fz, sx, sz = _law_function(float(r), spheres.params)(centre[2], v[0], v[2])
        sx, sz = ca.fmin(sx, 0.0), ca.fmin(sz, 0.0)
        F.append(ca.vertcat(fx, 0.0, fz))
        P.append(low)
        motors += [fz - sz * v[2], fx - sx * v[0]]
        dampers += [-sz, -sx]
    fun = ca.Function(name, [q, qd], [ca.horzcat(*F), ca.horzcat(*P),
                                      ca.vertcat(*motors, *dampers)],
                      ["q", "qdot"], ["F", "P", "ctrl"])
    return fun.expand()

