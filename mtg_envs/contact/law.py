"""The smooth sphere-half-space contact law: one body for numpy and CasADi.

A sphere of radius ``R`` whose centre is at height ``z`` above a flat floor (normal
``+z``) is indented by ``delta = R - z``. Following Simbody's
``SmoothSphereHalfSpaceForce`` (Serrancoli et al. 2019, IEEE TNSRE 27:2159; used by
OpenSim Moco's 2D walking example), with the floor at rest:

* Hertz: ``k = 0.5 E^(2/3)``,
  ``f_H = 4/3 k sqrt(R k) (sqrt(delta^2 + c_f))^(3/2) (1/2 + 1/2 tanh(b_d delta))``;
* Hunt-Crossley: ``f_n = f_H (1 + 3/2 c v_in) (1/2 + 1/2 tanh(b_v (v_in + 2/(3c))))``
  with ``v_in = -v_z`` the velocity into the floor (N, pushing the sphere up);
* friction against the slip ``v_t`` (the tangential velocity of the contact point):
  ``v_s = sqrt(v_t^2 + c_f)``, ``r = v_s / v_tr``,
  ``f_f = f_n (min(r, 1) (mu_d + 2 (mu_s - mu_d) / (1 + r^2)) + mu_v v_s)``, acting
  against ``v_t``: ``F_t = -f_f v_t / v_s``.

One documented difference from Simbody: the force acts at the sphere's lowest point
(centre minus ``R`` along the normal), where Simbody moves it up by half the
indentation. At the lowest point the application point is a fixed offset of a point of
the foot, so MuJoCo applies the same force through a site actuator with a constant gear
(:mod:`mtg_envs.contact.actuation`) and the OCP through the same point in its inverse
dynamics; the two sides then agree to rounding (tested). The difference in moment about
the foot is ``F_t delta / 2`` (under 1 N m at subject01's friction forces).

The functions here see only plane quantities (height, vertical and tangential velocity):
the planar models move in MuJoCo's x-z plane. Units: m, m/s, N.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from ..mtg.backend import backend_of


#: Parameters that must be positive (the others non-negative).
POSITIVE = ("stiffness", "dissipation", "transition_velocity", "hertz_smoothing",
            "hunt_crossley_smoothing")


@dataclass(frozen=True)
class ContactParameters:
    """Parameters of the smooth contact law (Simbody's names; defaults: OpenSim Moco's
    example2DWalking, ``2D_gait.osim``: stiffness 3067776, dissipation 2, friction 0.8 /
    0.8 / 0.5, transition velocity 0.2, smoothing 300 / 50, constant force 1e-5)."""

    stiffness: float = 3067776.0        # E, N/m^2 (plain strain modulus)
    dissipation: float = 2.0            # c, s/m
    static_friction: float = 0.8        # mu_s
    dynamic_friction: float = 0.8       # mu_d
    viscous_friction: float = 0.5       # mu_v, s/m
    transition_velocity: float = 0.2    # v_tr, m/s
    constant_contact_force: float = 1e-5  # c_f (m^2 in the indentation, (m/s)^2 in the slip)
    hertz_smoothing: float = 300.0      # b_d, 1/m
    hunt_crossley_smoothing: float = 50.0  # b_v, s/m

    def __post_init__(self):
        import math

        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise ValueError(f"contact parameter {f.name} must be a finite number, got {v!r}")
            if v < 0 or (v == 0 and f.name in POSITIVE):
                raise ValueError(f"contact parameter {f.name} must be "
                                 f"{'positive' if v == 0 else 'non-negative'}, got {v!r}")

    def as_dict(self) -> dict:
        return asdict(self)


def normal_force(delta, v_in, radius, p: ContactParameters):
    """Hunt-Crossley normal force (N, >= 0 up to the smoothing's tails) of a sphere
    indented by ``delta`` (m) and moving into the floor at ``v_in`` (m/s)."""
    b = backend_of(delta, v_in)
    k = 0.5 * p.stiffness ** (2.0 / 3.0)
    f_hertz = (4.0 / 3.0) * k * (radius * k) ** 0.5 \
        * b.sqrt(delta * delta + p.constant_contact_force) ** 1.5 \
        * (0.5 + 0.5 * b.tanh(p.hertz_smoothing * delta))
    return f_hertz * (1.0 + 1.5 * p.dissipation * v_in) \
        * (0.5 + 0.5 * b.tanh(p.hunt_crossley_smoothing * (v_in + 2.0 / (3.0 * p.dissipation))))


def friction_force(f_n, v_t, p: ContactParameters):
    """Tangential force (N) on the sphere, against the slip velocity ``v_t`` (m/s)."""
    b = backend_of(f_n, v_t)
    v_slip = b.sqrt(v_t * v_t + p.constant_contact_force)
    r = v_slip / p.transition_velocity
    mu = b.fmin(r, 1.0) * (p.dynamic_friction + 2.0 * (p.static_friction - p.dynamic_friction)
                           / (1.0 + r * r)) + p.viscous_friction * v_slip
    return -f_n * mu * v_t / v_slip


def sphere_force(height, v_x, v_z, radius, p: ContactParameters):
    """``(F_x, F_z)`` on a sphere whose centre is ``height`` (m) above the floor and whose
    lowest point moves at ``(v_x, v_z)`` (m/s, world)."""
    f_n = normal_force(radius - height, -v_z, radius, p)
    return friction_force(f_n, v_x, p), f_n
