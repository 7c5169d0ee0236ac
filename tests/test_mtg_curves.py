"""The MTG curves against hand-computed values of the thesis' equations 3, 4 and 8."""

import math

import casadi as ca
import numpy as np
import pytest

from mtg_envs.mtg import (active_torque_angle, activation_rate, force_velocity,
                          passive_torque_angle, smooth_max0)
from mtg_envs.mtg.curves import FV_BLEND, SMOOTH_EPS

H, K, P = -0.02, 1.0, -0.57  # pendulum, thesis section 3.1.1


def eq3_polynomial(q, h, k, p):
    """Thesis eq. 3 exactly as printed."""
    return q**2 / (4 * p) - h / (2 * p) * q + (h**2 + 4 * p * k) / (4 * p)


def test_fa_is_eq3_clipped_at_zero():
    q = np.linspace(-2.5, 2.5, 1001)
    raw = eq3_polynomial(q, H, K, P)
    fa = active_torque_angle(q, H, K, P)
    assert np.all(fa > 0)
    assert np.max(np.abs(fa - np.maximum(raw, 0))) <= SMOOTH_EPS / 2 + 1e-15
    assert active_torque_angle(np.array([H]), H, K, P)[0] == pytest.approx(1.0, abs=1e-6)
    # zeros of the parabola at h +- 2 sqrt(-p k): the clip gives eps/2 there
    z = H + 2 * math.sqrt(-P * K)
    assert active_torque_angle(np.array([z]), H, K, P)[0] == pytest.approx(SMOOTH_EPS / 2)
    assert eq3_polynomial(0.5, H, K, P) == pytest.approx((0.5 - H) ** 2 / (4 * P) + K)


def test_smooth_max0_bounds():
    x = np.linspace(-3, 3, 601)
    y = smooth_max0(x)
    assert np.all(y > 0) and np.all(y >= np.maximum(x, 0))
    assert np.max(y - np.maximum(x, 0)) == pytest.approx(SMOOTH_EPS / 2)


@pytest.mark.parametrize("v, expected", [
    (-2.0, 0.0),                     # faster than qdot_max: no force
    (-1.0, 0.0),
    (-0.5, 0.5 / (1 + 0.5 / 0.25)),  # (1 + v) / (1 - v / kCE1) = 1/6
    (0.0, 1.0),
    (0.5, (1 + 0.5 * 1.6 / 0.06) / (1 + 0.5 / 0.06)),
    (1e6, 1.6),                      # eccentric plateau fmax
])
def test_fv_hand_values(v, expected):
    assert force_velocity(np.array([v]))[0] == pytest.approx(expected, rel=1e-6, abs=1e-12)


def test_fv_is_continuous_at_zero_unlike_printed_eq4():
    left = force_velocity(np.array([-1e-10]))[0]
    right = force_velocity(np.array([1e-10]))[0]
    assert left == pytest.approx(1.0, abs=1e-8) and right == pytest.approx(1.0, abs=1e-8)
    printed_concentric_at_0 = (1 + 0.0) / (1 - 0.25)  # eq. 4 as printed
    assert printed_concentric_at_0 == pytest.approx(4 / 3)  # the jump we do not reproduce
    # one-sided slopes: 1/kCE1 + 1 = 5 (concentric), (fmax - 1)/kCE2 = 10 (eccentric)
    h = 1e-7
    assert (1.0 - force_velocity(np.array([-h]))[0]) / h == pytest.approx(5.0, rel=1e-5)
    assert (force_velocity(np.array([h]))[0] - 1.0) / h == pytest.approx(10.0, rel=1e-5)


def test_smooth_fv_matches_outside_window_and_is_c1():
    v = np.linspace(-0.9, 3.0, 4001)
    exact, smooth = force_velocity(v), force_velocity(v, smooth=True)
    outside = np.abs(v) > FV_BLEND
    # outside the window only the smooth clip at v = -1 differs: by eps^2 / (4 fV)
    bound = SMOOTH_EPS**2 / (4 * np.maximum(exact, 1e-3))
    assert np.all(np.abs(exact - smooth)[outside] <= bound[outside] + 1e-12)
    assert np.max(np.abs(exact - smooth)) < 0.01
    # C1: the CasADi derivative of the smooth curve is continuous across the window
    x = ca.SX.sym("v")
    dfdv = ca.Function("d", [x], [ca.jacobian(force_velocity(x, smooth=True), x)])
    for v0 in (-FV_BLEND, 0.0, FV_BLEND):
        lo, hi = float(dfdv(v0 - 1e-9)), float(dfdv(v0 + 1e-9))
        assert lo == pytest.approx(hi, rel=1e-5)
    # while the exact curve's derivative jumps from 5 to 10 at 0
    dexact = ca.Function("d", [x], [ca.jacobian(force_velocity(x), x)])
    assert float(dexact(-1e-9)) == pytest.approx(5.0, rel=1e-6)
    assert float(dexact(1e-9)) == pytest.approx(10.0, rel=1e-6)


def test_fpe_thelen_form():
    kpe, eps0 = 3.0, 0.5
    s = np.array([-0.5, 0.0, 0.25, 0.5])
    f = passive_torque_angle(s, kpe, eps0)
    assert f[0] == pytest.approx(0.0, abs=SMOOTH_EPS)       # slack: no passive torque
    assert f[1] == pytest.approx(SMOOTH_EPS / 2, abs=1e-9)  # zero at slack, smoothly clipped
    assert f[2] == pytest.approx((math.exp(1.5) - 1) / (math.exp(3) - 1), rel=1e-5)
    assert f[3] == pytest.approx(1.0, rel=1e-6)             # one at a strain of eps0


def test_activation_rate_time_constants():
    assert activation_rate(1.0, 0.0, 0.015, 0.06) == pytest.approx(1 / 0.015)
    assert activation_rate(0.0, 1.0, 0.015, 0.06) == pytest.approx(-1 / 0.06)
    assert activation_rate(0.4, 0.4, 0.015, 0.06) == 0.0
