"""The characteristic curves of a muscle torque generator (thesis eqs. 3, 4, 8).

Every function here works elementwise on numpy arrays *and* on CasADi symbols
(see :mod:`mtg_envs.mtg.backend`); there is no second copy for the optimiser.

Conventions
-----------
* ``theta`` is the joint's anatomical flexion angle in rad (positive = flexion).
* ``v`` is the MTG's *normalised lengthening* velocity, ``v = -d * theta_dot / qdot_max``
  with ``d = +1`` for a flexor and ``-1`` for an extensor: ``v < 0`` is concentric
  (shortening), ``v > 0`` eccentric (lengthening), ``v = -1`` the maximum shortening speed.
* ``stretch`` is how far the MTG's passive element is stretched past its slack angle, rad.
"""

from __future__ import annotations


from .backend import backend_of

#: Sharpness of the smooth clip at zero, dimensionless (same units as the curve).
#: ``smooth_max0(x)`` is within ``eps/2`` of ``max(x, 0)`` at ``x = 0`` and within
#: ``eps**2 / (4|x|)`` elsewhere, is strictly positive and infinitely differentiable.
SMOOTH_EPS = 1e-3

#: Force-velocity shape factors (thesis section 3.1.1; Thelen 2003 with Af = kCE1,
#: Flen = fmax, kCE2 = (fmax - 1) kCE1 / (2 (1 + kCE1)) = 0.06).
KCE1 = 0.25
KCE2 = 0.06
FMAX = 1.6

#: Half-width of the velocity window over which :func:`force_velocity` with
#: ``smooth=True`` blends the concentric and eccentric branches (normalised velocity).
FV_BLEND = 0.02


def smooth_max0(x, eps: float = SMOOTH_EPS):
    """Smooth ``max(x, 0)``: ``(x + sqrt(x**2 + eps**2)) / 2``."""
    b = backend_of(x)
    return 0.5 * (x + b.sqrt(x * x + eps * eps))


def active_torque_angle(theta, h, k, p, eps: float = SMOOTH_EPS):
    """Active torque-angle curve fA (thesis eq. 3), clipped smoothly at zero.

    Eq. 3, ``q**2/(4p) - h q/(2p) + (h**2 + 4pk)/(4p)``, is the parabola
    ``(theta - h)**2 / (4p) + k`` with vertex ``(h, k)``; ``p < 0`` (rad^2) makes it concave.
    It turns negative more than ``2 sqrt(-p k)`` from the vertex, where a muscle can
    only produce zero active torque, so it is passed through :func:`smooth_max0`.
    """
    d = theta - h
    return smooth_max0(d * d * (0.25 / p) + k, eps)


def _fv_concentric(v, kce1):
    return (1.0 + v) / (1.0 - v * (1.0 / kce1))


def _fv_eccentric(v, kce2, fmax):
    return (1.0 + v * (fmax / kce2)) / (1.0 + v * (1.0 / kce2))


def force_velocity(v, kce1: float = KCE1, kce2: float = KCE2, fmax: float = FMAX,
                   smooth: bool = False):
    """Torque-velocity curve fV of the normalised lengthening velocity ``v``.

    The thesis' eq. 4 is printed with ``(1 + v)/(1 - kCE1)`` on the concentric side,
    which is 1.333 at ``v = 0`` while the eccentric side gives 1: a jump in torque at
    rest. Its source is Thelen (2003), whose concentric branch is
    ``(1 + v) / (1 - v / kCE1)``; that continuous form is used here:

    * ``v <= -1``: 0 (faster than the maximum shortening speed),
    * ``-1 < v <= 0``: ``(1 + v) / (1 - v / kCE1)``,
    * ``v > 0``: ``(1 + v fmax / kCE2) / (1 + v / kCE2)``, rising to ``fmax`` as v grows.

    It is continuous but only C0: the slope is ``5`` from the left and
    ``(fmax - 1)/kCE2 = 10`` from the right of ``v = 0``. With ``smooth=True`` the two
    branches are blended by a quintic smoothstep over ``|v| < FV_BLEND`` (C2) and the
    clip at ``v = -1`` becomes :func:`smooth_max0`; it equals the exact curve outside
    the window (up to the ``SMOOTH_EPS`` clip) and differs from it by less than
    ``0.01`` inside (tested). Use it in gradient-based optimisers.
    """
    b = backend_of(v)
    if not smooth:
        # Both branches equal 1 at v = 0, so evaluating each on its own half-line and
        # adding them less 1 selects the right one without a branch (and without
        # dividing by zero where the other branch is singular).
        conc = b.fmax(_fv_concentric(b.fmin(v, 0.0), kce1), 0.0)
        return conc + _fv_eccentric(b.fmax(v, 0.0), kce2, fmax) - 1.0
    w = FV_BLEND
    # Within the window each branch is evaluated a little past zero: both are smooth there.
    conc = smooth_max0(_fv_concentric(b.fmin(v, w), kce1))
    ecc = _fv_eccentric(b.fmax(v, -w), kce2, fmax)
    t = b.fmin(b.fmax((v + w) * (0.5 / w), 0.0), 1.0)
    s = t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
    return conc + s * (ecc - conc)


def passive_torque_angle(stretch, kpe, eps0, eps: float = SMOOTH_EPS):
    """Passive torque-angle curve fPE (thesis eq. 8 in Thelen's 2003 form).

    Printed as ``(exp((kPE q - l0)/eps0) - 1) / (exp(kPE) - 1)``, which is zero at
    ``q = l0 / kPE``, not at the slack angle ``l0``. Thelen (2003)'s passive curve, the
    cited source, is ``(exp(kPE (l - 1) / eps0) - 1) / (exp(kPE) - 1)``: zero at slack,
    one at a strain of ``eps0``. With angles, ``l - 1`` becomes ``stretch = phi - l0``.
    Below slack the curve would be slightly negative; a muscle cannot push, so it is
    clipped with :func:`smooth_max0`.
    """
    b = backend_of(stretch, kpe)  # kpe is symbolic in the plugin's per-MTG function
    return smooth_max0((b.exp(kpe * stretch / eps0) - 1.0) / b.expm1(kpe), eps)


def activation_rate(u, a, tau_act, tau_deact):
    """First-order activation dynamics ``da/dt = (u - a) / tau``, 1/s.

    ``tau = tau_act`` while the excitation ``u`` exceeds the activation ``a``
    (activating), else ``tau_deact`` (deactivating): the switching first-order model of
    Winters (1995). De Groote et al. (2016) use a smooth variant (a tanh blend of the two
    rates and ``(0.5 + 1.5 a)`` factors); only their time constants (15 ms, 60 ms) are
    taken from there, as the defaults.
    """
    b = backend_of(u, a)
    return b.where(u > a, (u - a) / tau_act, (u - a) / tau_deact)
