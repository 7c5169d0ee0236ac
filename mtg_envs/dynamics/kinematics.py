"""Symbolic kinematics of an MJCF tree of hinge and slide joints (CasADi).

:func:`tree_kinematics` walks the compiled ``MjModel`` from the root as MuJoCo does
(several joints per body applied in order) and gives every body's world rotation and
origin, its spatial velocity and (optionally) acceleration as ``(angular, linear)``
pairs in world coordinates taken at the world origin (Featherstone's convention: the
linear part is the velocity of the body-fixed point at the origin), and each dof's
motion subspace. The inverse dynamics (:mod:`.rnea`) and the contact kinematics
(:func:`point_kinematics`) are both built on it, so they see the same bodies.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import mujoco
import numpy as np


def _quat_to_mat(q):
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(q, dtype=float))
    return m.reshape(3, 3)


def _rodrigues(axis, angle):
    """Rotation by ``angle`` (symbolic) about the unit ``axis`` (symbolic 3-vector)."""
    K = ca.skew(axis)
    return ca.SX.eye(3) + ca.sin(angle) * K + (1 - ca.cos(angle)) * (K @ K)


def _crm(v, m):
    """Spatial motion cross product v x m, vectors as (angular, linear) pairs."""
    return (ca.cross(v[0], m[0]), ca.cross(v[0], m[1]) + ca.cross(v[1], m[0]))


@dataclass
class Tree:
    """Per body (index = MuJoCo body id): ``R`` world rotation, ``x`` world origin,
    ``V``/``A`` spatial velocity/acceleration; ``S``: dof -> motion subspace."""

    R: list
    x: list
    V: list
    A: list
    S: dict


def check_tree(model: mujoco.MjModel) -> None:
    """``ValueError`` unless every joint is a hinge or a slide (``nq == nv``)."""
    bad = [model.joint(j).name for j in range(model.njnt)
           if int(model.jnt_type[j]) not in (int(mujoco.mjtJoint.mjJNT_HINGE),
                                             int(mujoco.mjtJoint.mjJNT_SLIDE))]
    if bad:
        raise ValueError(f"the symbolic dynamics support hinge and slide joints only; "
                         f"{bad} are not")


def tree_kinematics(model: mujoco.MjModel, q, qd, qdd=None) -> Tree:
    """Kinematics of every body for symbolic ``q, qd`` (and ``qdd``; gravity enters as a
    base acceleration ``-g`` there, as the RNEA needs). Without ``qdd`` ``A`` is empty."""
    check_tree(model)
    zero = ca.SX.zeros(3)
    nb = model.nbody
    R = [ca.SX.eye(3)] * nb
    x = [zero] * nb
    V = [(zero, zero)] * nb
    A = [(zero, -ca.DM(model.opt.gravity))] * nb if qdd is not None else []
    S = {}
    for b in range(1, nb):
        p = int(model.body_parentid[b])
        Rb = R[p] @ ca.DM(_quat_to_mat(model.body_quat[b]))
        xb = x[p] + R[p] @ ca.DM(model.body_pos[b])
        Vb = V[p]
        Ab = A[p] if qdd is not None else None
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            dof = int(model.jnt_dofadr[j])
            angle = q[dof] - float(model.qpos0[int(model.jnt_qposadr[j])])
            axis = Rb @ ca.DM(model.jnt_axis[j])
            if int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE):
                anchor = xb + Rb @ ca.DM(model.jnt_pos[j])
                Rj = _rodrigues(axis, angle)
                Rb = Rj @ Rb
                xb = anchor + Rj @ (xb - anchor)
                s = (axis, ca.cross(anchor, axis))
            else:
                xb = xb + axis * angle
                s = (zero, axis)
            S[dof] = s
            Vb = (Vb[0] + s[0] * qd[dof], Vb[1] + s[1] * qd[dof])
            if qdd is not None:
                c = _crm(Vb, s)
                Ab = (Ab[0] + s[0] * qdd[dof] + c[0] * qd[dof],
                      Ab[1] + s[1] * qdd[dof] + c[1] * qd[dof])
        R[b], x[b], V[b] = Rb, xb, Vb
        if qdd is not None:
            A[b] = Ab
    return Tree(R, x, V, A, S)


def point_kinematics(tree: Tree, body: int, local):
    """World position and velocity of the point ``local`` (body frame, m) of ``body``."""
    pos = tree.x[body] + tree.R[body] @ ca.DM(np.asarray(local, float))
    return pos, point_velocity(tree, body, pos)


def point_velocity(tree: Tree, body: int, world_point):
    """World velocity of the point of ``body`` that is at ``world_point`` now."""
    w, v0 = tree.V[body]
    return v0 + ca.cross(w, world_point)
