"""MTG torques: the thesis' equations, parameter tables, signs, numpy == CasADi."""

import itertools
import math

import casadi as ca
import numpy as np
import pytest

from mtg_envs.mtg import HAT2D, PENDULUM, MTGOptions, expand, joint_torques, mtg_torques
from mtg_envs.mtg.curves import SMOOTH_EPS

OPTIONS = [MTGOptions(passive=p, damping=d, smooth_fv=s)
           for p, d, s in itertools.product([False, True], repeat=3)]


def thesis_mtg(theta, theta_dot, a, m, direction, passive):
    """Eq. 6 for one MTG, written independently with ``math`` (hard clips, no smoothing).

    Returns the torque about the flexion axis; direction +1 flexor, -1 extensor.
    """
    fa = max((theta - m.h) ** 2 / (4 * m.p) + m.k, 0.0)
    v = -direction * theta_dot / m.qdot_max
    if v <= -1:
        fv = 0.0
    elif v <= 0:
        fv = (1 + v) / (1 - v / 0.25)
    else:
        fv = (1 + v * 1.6 / 0.06) / (1 + v / 0.06)
    unit = a * fa * fv
    if passive and m.l0 is not None:
        stretch = -direction * theta - m.l0
        fpe = max((math.exp(m.kpe * stretch / m.eps0) - 1) / (math.exp(m.kpe) - 1), 0.0)
        unit += fpe * max(1 + m.beta_pe * v, 0.0)
    return direction * m.tau0 * unit


def random_state(rng, mtgs, n=1):
    nj = len(mtgs.joints)
    return (rng.uniform(-1.2, 1.2, (n, nj)), rng.uniform(-8, 8, (n, nj)),
            rng.uniform(0, 1, (n, 2 * nj)))


@pytest.mark.parametrize("mtgs", [PENDULUM, HAT2D], ids=lambda s: s.name)
@pytest.mark.parametrize("passive", [False, True])
def test_matches_independent_thesis_formula(mtgs, passive):
    if passive and not mtgs.has_passive:
        pytest.skip("no passive elements in this set")
    rng = np.random.default_rng(0)
    P = mtgs.arrays()
    for q, qd, a in zip(*random_state(rng, mtgs, 50)):
        _, tau_mtg = joint_torques(q, qd, a, P, MTGOptions(passive=passive))
        for j, joint in enumerate(mtgs.joints):
            th, thd = joint.flexion_sign * q[j], joint.flexion_sign * qd[j]
            for k, (m, d) in enumerate(((joint.flexor, 1), (joint.extensor, -1))):
                want = joint.flexion_sign * thesis_mtg(th, thd, a[2 * j + k], m, d, passive)
                # the smooth clips (SMOOTH_EPS) differ from the hard ones near zero only
                assert tau_mtg[2 * j + k] == pytest.approx(want, rel=1e-6, abs=SMOOTH_EPS * m.tau0)


@pytest.mark.parametrize("mtgs", [PENDULUM, HAT2D], ids=lambda s: s.name)
@pytest.mark.parametrize("options", OPTIONS, ids=str)
def test_numpy_and_casadi_agree(mtgs, options):
    nj = len(mtgs.joints)
    P = mtgs.arrays()
    q, qd, a = ca.SX.sym("q", nj), ca.SX.sym("qd", nj), ca.SX.sym("a", 2 * nj)
    f = ca.Function("f", [q, qd, a], list(joint_torques(q, qd, a, P, options)))
    rng = np.random.default_rng(1)
    for x in zip(*random_state(rng, mtgs, 30)):
        tau_np, mtg_np = joint_torques(*x, P, options)
        tau_ca, mtg_ca = (np.asarray(r).ravel() for r in f(*x))
        np.testing.assert_allclose(tau_ca, tau_np, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(mtg_ca, mtg_np, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("options", [MTGOptions(smooth_fv=True),
                                     MTGOptions(passive=True, damping=True, smooth_fv=True)],
                         ids=str)
def test_casadi_gradients_match_finite_differences(options):
    nj = len(HAT2D.joints)
    P = HAT2D.arrays()
    x = ca.SX.sym("x", 4 * nj)
    q, qd, a = x[:nj], x[nj:2 * nj], x[2 * nj:]
    tau = joint_torques(q, qd, a, P, options)[0]
    jac = ca.Function("J", [x], [ca.jacobian(tau, x)])
    rng = np.random.default_rng(2)
    for _ in range(10):
        x0 = np.concatenate([v.ravel() for v in random_state(rng, HAT2D)])
        J = np.asarray(jac(x0))
        h = 1e-6
        fd = np.empty_like(J)
        for i in range(x0.size):
            e = np.zeros_like(x0)
            e[i] = h
            tp = joint_torques(*np.split(x0 + e, [nj, 2 * nj]), P, options)[0]
            tm = joint_torques(*np.split(x0 - e, [nj, 2 * nj]), P, options)[0]
            fd[:, i] = (tp - tm) / (2 * h)
        np.testing.assert_allclose(J, fd, rtol=1e-5, atol=1e-4 * np.abs(J).max())


def test_flexor_positive_extensor_negative_about_flexion():
    rng = np.random.default_rng(3)
    for mtgs in (PENDULUM, HAT2D):
        P = mtgs.arrays()
        for q, qd, a in zip(*random_state(rng, mtgs, 100)):
            t = mtg_torques(expand(q, P), expand(qd, P), a, P, MTGOptions(passive=True)
                            if mtgs.has_passive else MTGOptions())
            assert np.all(t[0::2] >= 0) and np.all(t[1::2] <= 0)


@pytest.mark.parametrize("joint, flexor_sign_about_q", [
    ("hip_flexion_r", +1), ("knee_angle_r", -1), ("ankle_angle_l", +1),
    ("lumbar_extension", -1)])
def test_opensim_coordinate_signs(joint, flexor_sign_about_q):
    """Knee flexion is negative knee_angle; lumbar_extension is positive in extension."""
    P = HAT2D.arrays()
    j = HAT2D.joint_names.index(joint)
    jm = HAT2D[joint]
    q = np.zeros(7)
    q[j] = jm.flexion_sign * jm.flexor.h  # at the fA vertex
    a = np.zeros(14)
    a[2 * j] = 1.0  # flexor only
    tau = joint_torques(q, np.zeros(7), a, P)[0]
    assert np.sign(tau[j]) == flexor_sign_about_q
    assert abs(tau[j]) == pytest.approx(jm.flexor.tau0, rel=1e-5)  # fA = fV = 1


def test_flexor_is_concentric_when_joint_flexes():
    P = HAT2D.arrays()
    j = HAT2D.joint_names.index("knee_angle_r")
    a = np.zeros(14)
    a[2 * j] = 1.0
    q = np.zeros(7)
    q[j] = -1.0  # 57 deg of knee flexion
    flexing, extending = np.zeros(7), np.zeros(7)
    flexing[j], extending[j] = -2.0, 2.0  # knee_angle decreasing = flexing
    iso = abs(joint_torques(q, np.zeros(7), a, P)[0][j])
    conc = abs(joint_torques(q, flexing, a, P)[0][j])
    ecc = abs(joint_torques(q, extending, a, P)[0][j])
    assert conc < iso < ecc


def test_table3_values_and_eq7_damping():
    knee = HAT2D["knee_angle_l"]
    assert (knee.extensor.tau0, knee.flexor.tau0) == (285.6, 98.60)
    assert (knee.extensor.qdot_max, knee.flexor.qdot_max) == (16.60, 22.40)
    assert knee.damping == pytest.approx(0.2 * (285.6 + 98.6) / (16.6 + 22.4))
    lumbar = HAT2D["lumbar_extension"]
    assert (lumbar.extensor.tau0, lumbar.flexor.tau0, lumbar.flexor.h) == (275.1, 211.7, 0.210)
    assert HAT2D["ankle_angle_r"].extensor.l0 == -0.10
    assert all(j.flexor.l0 is None for j in HAT2D.joints)
    assert len(HAT2D.mtg_names) == 14
    pend = PENDULUM["hinge"]
    assert (pend.flexor.tau0, pend.flexor.h, pend.flexor.k, pend.flexor.p) == (10, -0.02, 1, -0.57)
    with pytest.raises(KeyError, match="known joints"):
        HAT2D["elbow"]


def test_joint_damping_term():
    P = HAT2D.arrays()
    qd = np.linspace(-2, 2, 7)
    a = np.zeros(14)
    q = np.zeros(7)
    with_d = joint_torques(q, qd, a, P, MTGOptions(damping=True))[0]
    without = joint_torques(q, qd, a, P)[0]
    np.testing.assert_allclose(with_d - without, -P.damping * qd)


def test_activations_for_reproduce_reachable_torques():
    from mtg_envs.mtg import activations_for

    P = HAT2D.arrays()
    rng = np.random.default_rng(4)
    for q, qd, _ in zip(*random_state(rng, HAT2D, 20)):
        cap = joint_torques(q, qd, np.ones(14), P)[1]
        frac = rng.uniform(-0.9, 0.9, 7)
        # a torque each joint can reach: a fraction of the flexor's or extensor's capacity
        tau = np.where(frac > 0, frac * cap[0::2], -frac * cap[1::2])
        a = activations_for(q, qd, tau, P)
        assert np.all((a[0::2] == 0) | (a[1::2] == 0))  # one MTG per joint
        np.testing.assert_allclose(joint_torques(q, qd, a, P)[0], tau, atol=1e-9)


def test_every_table3_number_is_the_thesis():
    """All of Table 3 (thesis section 3.2.1), pinned: per joint, extensor then flexor."""
    from mtg_envs.mtg import HAT2D

    table3 = {  # tau0 (N m) ext, flex; qdot_max (rad/s) ext, flex; h, k, p, kPE, eps0, l0
        "lumbar_extension": (275.1, 211.7, 0.38, 0.65, 0.210, 1, -0.173, 3, 0.5, 0.19),
        "hip": (175.7, 157.3, 12.00, 12.40, 0.720, 1, -0.380, 3, 0.5, 0.70),
        "knee": (285.6, 98.60, 16.60, 22.40, 1.042, 1, -0.270, 3, 0.5, 1.40),
        "ankle": (127.6, 44.30, 8.00, 10.70, -0.275, 1, -0.089, 3, 0.5, -0.10),
    }
    for j in HAT2D.joints:
        key = j.joint if j.joint == "lumbar_extension" else j.joint.split("_")[0]
        t0e, t0f, qde, qdf, h, k, p, kpe, eps0, l0 = table3[key]
        e, f = j.extensor, j.flexor
        assert (e.tau0, f.tau0, e.qdot_max, f.qdot_max) == (t0e, t0f, qde, qdf), j.joint
        for m in (e, f):
            assert (m.h, m.k, m.p, m.kpe, m.eps0, m.beta_pe) == (h, k, p, kpe, eps0, 0.1)
        assert e.l0 == l0 and f.l0 is None  # the slack angle is the extensors' (README)
        assert j.eta == 0.2
        assert j.damping == pytest.approx(0.2 * (t0e + t0f) / (qde + qdf))  # eq. 7


def test_parameter_tables_are_files_that_round_trip(tmp_path):
    import json
    from dataclasses import replace

    from mtg_envs.mtg import HAT2D, load_table, save_table

    assert load_table("hat2d") == HAT2D and load_table(HAT2D) is HAT2D
    knee = HAT2D["knee_angle_r"]
    stronger = replace(HAT2D, joints=tuple(
        replace(j, flexor=replace(j.flexor, tau0=150.0)) if j.joint == "knee_angle_r" else j
        for j in HAT2D.joints), name="fitted")
    path = save_table(stronger, tmp_path / "fitted.json", provenance={"tau0": "a test"})
    doc = json.loads(open(path).read())
    assert doc["units"]["tau0"] == "N m" and doc["provenance"]["tau0"] == "a test"
    back = load_table(path)
    assert back == stronger and back["knee_angle_r"].flexor.tau0 == 150.0
    assert back["knee_angle_r"].extensor == knee.extensor
    doc["joints"][0]["flexor"]["strength"] = 1
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"bad.json: not a valid MTG parameter table.*strength"):
        load_table(tmp_path / "bad.json")
    with pytest.raises(FileNotFoundError, match="neither a file nor one of the bundled"):
        load_table("table7")


def test_envs_take_a_table_file(tmp_path):
    import gymnasium as gym

    import mtg_envs  # noqa: F401
    from mtg_envs.mtg import PENDULUM, save_table

    path = save_table(PENDULUM, tmp_path / "p.json")
    env = gym.make("mtg_envs/PendulumMTG-v1", mtg_params=path).unwrapped
    assert env.actuation.mtgs == PENDULUM


def test_a_table_of_any_name_runs_natively(tmp_path):
    """Table names become C function names: 'hat2d-outside-cycle' used to fail CasADi's
    name check and silently fall back to numpy."""
    import dataclasses
    import warnings

    import gymnasium as gym

    import mtg_envs  # noqa: F401
    from mtg_envs.mtg import PENDULUM, save_table

    path = save_table(dataclasses.replace(PENDULUM, name="my fit-2 (a.b)"), tmp_path / "p.json")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        env = gym.make("mtg_envs/PendulumMTG-v1", mtg_params=path).unwrapped
        env.reset(seed=0)
        env.step(env.action_space.sample())
    assert env.actuation.mtgs.name == "my fit-2 (a.b)"
