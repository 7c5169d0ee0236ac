"""CasADi inverse dynamics of an MJCF tree, built from the compiled ``mujoco.MjModel``.

Recursive Newton-Euler (Featherstone) with spatial vectors in world coordinates taken
at the world origin, for trees of hinge and slide joints (several per body allowed,
applied in order as MuJoCo does). Everything comes from the model's fields
(``body_pos``, ``body_quat``, ``jnt_axis``, ``jnt_pos``, ``body_ipos``, ``body_iquat``,
``body_inertia``, ``body_mass``, ``opt.gravity``): the MJCF stays the single source of
truth. Joint damping, springs, armature and MuJoCo's own contacts are not included (the gait
models have none): ground reactions enter as external loads, either measured or from
the smooth contact model (:mod:`mtg_envs.contact`). The body kinematics are
:func:`~mtg_envs.dynamics.kinematics.tree_kinematics`.

External loads act on named bodies, each a force ``F`` (N) at a world point ``P`` (m)
plus a free moment ``T`` (N m), all in MuJoCo world coordinates.
"""

from __future__ import annotations

import casadi as ca
import mujoco

from .kinematics import _quat_to_mat, check_tree, tree_kinematics


def _crf(v, f):
    """Spatial force cross product v x* f."""
    return (ca.cross(v[0], f[0]) + ca.cross(v[1], f[1]), ca.cross(v[0], f[1]))


def inverse_dynamics(model: mujoco.MjModel, loaded_bodies=(), expand=True) -> ca.Function:
    """Build ``tau = ID(q, qdot, qddot, F, P, T)`` for ``model``.

    Args:
        model: compiled MJCF with only hinge and slide joints.
        loaded_bodies: names of the bodies that carry each external load (a body may
            carry several); ``F``, ``P``, ``T`` are ``3 x len(loaded_bodies)`` (world
            frame, columns in that order).
        expand: return an SX-expanded function (fast in NLPs).

    Returns:
        A CasADi Function with inputs ``q, qdot, qddot`` (``nv``) and, if any bodies are
        loaded, ``F, P, T``; output ``tau`` (``nv``): the generalized forces that produce
        ``qddot``, i.e. MuJoCo's ``qfrc_inverse`` minus the external loads' ``J^T f``.
    """
    check_tree(model)
    if model.nq != model.nv:
        raise ValueError("inverse_dynamics needs nq == nv")
    load_ids = []
    for name in loaded_bodies:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if bid < 0:
            raise ValueError(f"no body {name!r} in the model")
        load_ids.append(bid)

    nv, nl = model.nv, len(load_ids)
    q, qd, qdd = ca.SX.sym("q", nv), ca.SX.sym("qdot", nv), ca.SX.sym("qddot", nv)
    F, P, T = ca.SX.sym("F", 3, nl), ca.SX.sym("P", 3, nl), ca.SX.sym("T", 3, nl)
    tree = tree_kinematics(model, q, qd, qdd)
    R, x, V, A, S = tree.R, tree.x, tree.V, tree.A, tree.S
    nb = model.nbody
    f = [None] * nb
    for b in range(1, nb):
        xb, Rb, Vb, Ab = x[b], R[b], V[b], A[b]
        # body inertia in world coordinates at the origin
        m = float(model.body_mass[b])
        com = xb + Rb @ ca.DM(model.body_ipos[b])
        RI = Rb @ ca.DM(_quat_to_mat(model.body_iquat[b]))
        Ic = RI @ ca.diag(ca.DM(model.body_inertia[b])) @ RI.T

        def inertia_times(v, m=m, com=com, Ic=Ic):
            lin = m * (v[1] + ca.cross(v[0], com))
            return (Ic @ v[0] + ca.cross(com, lin), lin)

        IA = inertia_times(Ab)
        IV = inertia_times(Vb)
        cf = _crf(Vb, IV)
        fb = (IA[0] + cf[0], IA[1] + cf[1])
        for k in (k for k, lb in enumerate(load_ids) if lb == b):  # every load on b
            fb = (fb[0] - ca.cross(P[:, k], F[:, k]) - T[:, k], fb[1] - F[:, k])
        f[b] = fb

    tau = [None] * nv
    for b in range(nb - 1, 0, -1):
        for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
            dof = int(model.jnt_dofadr[j])
            s = S[dof]
            tau[dof] = ca.dot(s[0], f[b][0]) + ca.dot(s[1], f[b][1])
        p = int(model.body_parentid[b])
        if p > 0:
            f[p] = (f[p][0] + f[b][0], f[p][1] + f[b][1])
    inputs, names = [q, qd, qdd], ["q", "qdot", "qddot"]
    if nl:
        inputs += [F, P, T]
        names += ["F", "P", "T"]
    fun = ca.Function("inverse_dynamics", inputs, [ca.vertcat(*tau)], names, ["tau"])
    return fun.expand() if expand else fun
