"""The plugins' equations: one MTG's torque, velocity slope and activation rate, and one
contact sphere's forces, as CasADi functions of their parameters, built from
:mod:`mtg_envs.mtg` and :mod:`mtg_envs.contact.law` (no second copy).

The plugin's C (:mod:`mtg_envs.plugin.build`) is CasADi's code generation of these
functions; the simulator's :class:`~mtg_envs.actuation.MTGActuation` and the optimiser
evaluate the very same :func:`~mtg_envs.mtg.per_unit_torque` on a whole table.

One MTG, in its joint's model coordinate ``q`` (rad, OpenSim's sign; ``theta =
flexion_sign * q`` is its flexion angle):

* ``mtg_torque(q, qdot, a, p) -> (tau, slope)``: the MTG's torque about ``q`` (N m,
  eq. 6 times ``flexion_sign``) and ``slope = min(dtau/dqdot, 0)`` (N m s/rad), the
  part the plugin hands to its damper for the implicit velocity treatment
  (:mod:`mtg_envs.actuation` explains it);
* ``mtg_torque_smooth``: the same with the C2-blended force-velocity curve;
* ``mtg_activation_rate(u, a, tau_act, tau_deact) -> da/dt`` (1/s);
* ``contact_law(h, v_x, v_z, radius, p) -> (F_x, F_z, s_x, s_z)``: the smooth contact.

``p`` holds :data:`PARAMS` in that order: the plugin reads them from the actuator's
MJCF config attributes of the same names (:mod:`mtg_envs.plugin.mjcf`).
"""

from __future__ import annotations

from types import SimpleNamespace

import casadi as ca

from ..mtg import MTGOptions, activation_rate, per_unit_torque

#: Per-MTG parameters, in the order of the functions' ``p`` input: ``flexion_sign`` (+-1),
#: ``direction`` (+1 flexor, -1 extensor), ``tau0`` (N m), ``qdot_max`` (rad/s),
#: ``h``, ``k``, ``p`` (fA parabola: rad, 1, rad^2), ``has_pe`` (1 with the passive
#: element, else 0), ``l0`` (rad), ``kpe``, ``eps0`` (rad), ``beta_pe``.
PARAMS = ("flexion_sign", "direction", "tau0", "qdot_max", "h", "k", "p", "has_pe", "l0",
          "kpe", "eps0", "beta_pe")

#: Names of the generated C functions.
TORQUE, TORQUE_SMOOTH, RATE = "mtg_torque", "mtg_torque_smooth", "mtg_activation_rate"


def _torque_function(name: str, smooth_fv: bool) -> ca.Function:
    q, qdot, a = ca.SX.sym("q"), ca.SX.sym("qdot"), ca.SX.sym("a")
    p = ca.SX.sym("p", len(PARAMS))
    P = SimpleNamespace(**{key: p[i] for i, key in enumerate(PARAMS)})
    P.lengthening_gain = -P.direction / P.qdot_max  # as MTGArrays derives them
    P.torque_scale = P.flexion_sign * P.direction * P.tau0
    # passive=True: the has_pe parameter switches the passive element per MTG
    options = MTGOptions(passive=True, smooth_fv=smooth_fv)
    tau = P.torque_scale * per_unit_torque(P.flexion_sign * q, P.flexion_sign * qdot, a, P,
                                           options)
    slope = ca.fmin(ca.jacobian(tau, qdot), 0.0)
    return ca.Function(name, [q, qdot, a, p], [tau, slope],
                       ["q", "qdot", "a", "p"], ["tau", "slope"])


def _rate_function() -> ca.Function:
    u, a, t_act, t_deact = (ca.SX.sym(n) for n in ("u", "a", "tau_act", "tau_deact"))
    return ca.Function(RATE, [u, a, t_act, t_deact], [activation_rate(u, a, t_act, t_deact)],
                       ["u", "a", "tau_act", "tau_deact"], ["a_dot"])


def plugin_functions() -> list[ca.Function]:
    """The functions compiled into the plugin library."""
    return [_torque_function(TORQUE, False), _torque_function(TORQUE_SMOOTH, True),
            _rate_function(), _contact_function()]


#: The smooth contact law's parameters, in the order of ``contact_law``'s ``p`` input
#: (:class:`~mtg_envs.contact.law.ContactParameters`' fields; the plugin reads them from
#: the model's ``<numeric name="smooth_contact_<field>">``, as ``read_spheres`` does).
def contact_params() -> tuple:
    from dataclasses import fields

    from ..contact.law import ContactParameters

    return tuple(f.name for f in fields(ContactParameters))


CONTACT = "contact_law"


def _contact_function() -> ca.Function:
    """``(h, v_x, v_z, radius, p) -> (F_x, F_z, s_x, s_z)`` of one sphere: centre height,
    its lowest point's velocity (m, m/s, world), forces (N) and their slopes in their
    own velocities clipped to ``<= 0`` (N s/m), as :func:`mtg_envs.contact.contact_function`."""
    from ..contact.law import sphere_force

    h, vx, vz, radius = (ca.SX.sym(n) for n in ("h", "vx", "vz", "radius"))
    names = contact_params()
    p = ca.SX.sym("p", len(names))
    fx, fz = sphere_force(h, vx, vz, radius, SimpleNamespace(**{n: p[i] for i, n in
                                                                enumerate(names)}))
    sx, sz = ca.fmin(ca.jacobian(fx, vx), 0.0), ca.fmin(ca.jacobian(fz, vz), 0.0)
    return ca.Function(CONTACT, [h, vx, vz, radius, p], [fx, fz, sx, sz],
                       ["h", "vx", "vz", "radius", "p"], ["fx", "fz", "sx", "sz"])
