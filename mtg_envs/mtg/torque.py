"""MTG torques (thesis eqs. 1, 2, 5, 6) for numpy arrays and CasADi symbols alike.

Sign conventions (tested in ``tests/test_mtg_model.py``):

* Each MTG's torque is signed about the joint's *flexion* axis: a flexor's is >= 0,
  an extensor's <= 0 (for ``a >= 0``).
* A flexor shortens (concentric, ``v < 0``) when the joint flexes, an extensor when it
  extends: ``v = -d * theta_dot / qdot_max`` with ``d = +1`` (flexor) / ``-1`` (extensor).
* Joint torques are returned in the model coordinate ``q`` (OpenSim's conventions):
  ``tau_q = flexion_sign * (tau_flexor + tau_extensor) - beta * qdot`` (eq. 5).
"""

from __future__ import annotations

from dataclasses import dataclass

from .backend import backend_of
from .curves import active_torque_angle, force_velocity, passive_torque_angle, smooth_max0
from .params import MTGArrays


@dataclass(frozen=True)
class MTGOptions:
    """Switches of the MTG model.

    Attributes:
        passive: include the passive element and its damping (eq. 6's fPE term).
        damping: include joint damping ``-beta qdot`` (eqs. 5, 7).
        smooth_fv: use the C2-blended force-velocity curve (for optimisers).
    """

    passive: bool = False
    damping: bool = False
    smooth_fv: bool = False

    def __post_init__(self):
        from ..checks import flag

        for name in ("passive", "damping", "smooth_fv"):
            flag(name, getattr(self, name))  # "False" as a string would switch it on


def per_unit_torque(theta, theta_dot, a, P: MTGArrays, options: MTGOptions = MTGOptions()):
    """Each MTG's torque divided by its ``tau0`` (eq. 6's bracket), dimensionless, >= 0.

    Args:
        theta: flexion angle at each MTG, rad, shape ``(n_mtg,)`` (see :func:`expand`).
        theta_dot: flexion velocity at each MTG, rad/s.
        a: activation of each MTG in [0, 1].
        P: the flattened parameter table.
        options: passive element / smoothing switches (joint damping is not per MTG).
    """
    v = P.lengthening_gain * theta_dot  # normalised lengthening velocity
    unit = a * active_torque_angle(theta, P.h, P.k, P.p) * force_velocity(
        v, smooth=options.smooth_fv)
    if options.passive:
        stretch = -P.direction * theta - P.l0
        fpe = passive_torque_angle(stretch, P.kpe, P.eps0)
        # Passive damping: (1 - beta_PE * shortening velocity) = (1 + beta_PE * v),
        # clipped (smoothly) at zero: beyond 1/beta_PE of shortening speed a passive
        # element goes slack instead of pushing.
        unit = unit + P.has_pe * fpe * smooth_max0(1.0 + P.beta_pe * v)
    return unit


def mtg_torques(theta, theta_dot, a, P: MTGArrays, options: MTGOptions = MTGOptions()):
    """Signed torque of every MTG about its joint's *flexion* axis (eq. 6), N m.

    Same arguments as :func:`per_unit_torque`; flexors give >= 0, extensors <= 0.
    """
    return P.direction * P.tau0 * per_unit_torque(theta, theta_dot, a, P, options)


def expand(q, P: MTGArrays):
    """Per-MTG flexion angle ``theta = flexion_sign * q[joint]`` of per-joint ``q``."""
    return P.flexion_sign * backend_of(q).take(q, P.joint_of.tolist())


def joint_torques(q, qdot, a, P: MTGArrays, options: MTGOptions = MTGOptions()):
    """Net MTG joint torques in model coordinates and the per-MTG torques.

    Args:
        q, qdot: joint coordinates (rad) and velocities (rad/s), one per joint of ``P``,
            in the model's (OpenSim's) sign convention.
        a: activations, shape ``(2 * n_joints,)``, ordered flexor, extensor per joint.

    Returns:
        ``(tau_joint, tau_mtg)``: joint torques about ``q`` (N m, eq. 5) and each MTG's
        torque about ``q`` (``flexion_sign * tau^M``, N m), so that
        ``tau_joint = tau_mtg[0::2] + tau_mtg[1::2] - beta * qdot``.
    """
    unit = per_unit_torque(expand(q, P), expand(qdot, P), a, P, options)
    tau_mtg = P.torque_scale * unit
    tau = tau_mtg[0::2] + tau_mtg[1::2]
    if options.damping:
        tau = tau - P.damping * qdot
    return tau, tau_mtg


def activations_for(q, qdot, tau, P: MTGArrays, options: MTGOptions = MTGOptions()):
    """Activations that make the MTGs produce the joint torques ``tau`` (numpy).

    Per joint, only the MTG pulling in the direction of ``tau`` is activated, by
    ``tau / capacity`` with its capacity the torque at full activation on the state
    ``(q, qdot)`` (passive elements and damping left out), clipped to [0, 1]. A static
    allocation: used for initial guesses and simple controllers, not an optimum.
    """
    import numpy as np

    no_passive = MTGOptions(smooth_fv=options.smooth_fv)
    cap = joint_torques(q, qdot, np.ones(len(P.direction)), P, no_passive)[1]
    want = np.asarray(tau, dtype=float)[P.joint_of]
    same_sign = want * cap > 0
    a = np.where(same_sign, want / np.where(same_sign, cap, 1.0), 0.0)
    return np.clip(a, 0.0, 1.0)
