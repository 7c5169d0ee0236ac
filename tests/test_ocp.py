"""Small, fast versions of the optimal control problems (coarse meshes)."""

import math

import mujoco
import numpy as np
import pytest

from mtg_envs.assets_path import asset_path
from mtg_envs.models import R_WORLD
from mtg_envs.ocp import predict, track
from mtg_envs.ocp.transcription import points, radau_matrices, solve


def test_points_of_the_schemes():
    s, node = points(np.linspace(0, 1, 3), "hermite-simpson")
    np.testing.assert_allclose(s, [0, 0.25, 0.5, 0.75, 1])
    assert node.tolist() == [True, False, True, False, True]
    # Radau degree 3: roots (4 -+ sqrt 6) / 10 and 1 of each interval
    r1, r2 = (4 - math.sqrt(6)) / 10, (4 + math.sqrt(6)) / 10
    s, node = points(np.linspace(0, 1, 3), "radau")
    np.testing.assert_allclose(s, [0, r1 / 2, r2 / 2, 0.5, 0.5 + r1 / 2, 0.5 + r2 / 2, 1])
    assert node.tolist() == [True, False, False, True, False, False, True]
    with pytest.raises(ValueError, match="unknown scheme"):
        points([0, 1], "euler")


@pytest.mark.parametrize("kind", ["TD", "MTG"])
def test_pendulum_converges_and_meets_its_constraints(kind):
    sol = predict(kind, "I", intervals=20)
    assert sol.success, sol.status
    q, v = sol.x[:, 0], sol.x[:, 1]
    assert q[0] == pytest.approx(math.radians(-70)) and q[-1] == pytest.approx(math.radians(-20))
    assert v[0] == pytest.approx(0, abs=1e-9) and v[-1] == pytest.approx(0, abs=1e-9)
    assert np.abs(sol.extra["path_residual"]).max() < 1e-6
    assert np.all(np.abs(q) <= math.pi / 2 + 1e-9)
    # the torque is the pendulum's: tau = m l^2 qddot + m g l sin q
    tau = sol.extra["tau"][:, 0]
    np.testing.assert_allclose(tau, 0.25 * sol.u[:, 0] + 9.81 * 0.5 * np.sin(q), atol=1e-6)
    if kind == "MTG":
        mtg = sol.extra["mtg"]
        assert np.all(mtg[:, 0] >= -1e-9) and np.all(mtg[:, 1] <= 1e-9)  # flexor +, extensor -
    # as the thesis' Figure 17: the optimum swings through positive angles first
    assert q.max() > 0.1


def test_pendulum_mtg_optimum_survives_forward_simulation():
    """The MTG optimum's activations and reserve torque, integrated forwards with an
    adaptive ODE solver from the initial state, reach the final state and give its cost."""
    from scipy.integrate import solve_ivp

    from mtg_envs.mtg import PENDULUM, MTGOptions, joint_torques

    sol = predict("MTG", "I", intervals=50)
    assert sol.success, sol.status
    t, res, a = sol.t, sol.u[:, 1], sol.u[:, 2:4]
    P = PENDULUM.arrays()

    def torque(tt, q, v):
        ai = np.array([np.interp(tt, t, a[:, k]) for k in range(2)])
        tau_mtg, _ = joint_torques(np.array([q]), np.array([v]), ai, P, MTGOptions(smooth_fv=True))
        return float(np.ravel(tau_mtg)[0]) + np.interp(tt, t, res)

    def rhs(tt, y):  # m l^2 qddot = tau - m g l sin q, with m = 1 kg, l = 0.5 m
        return [y[1], (torque(tt, *y) - 9.81 * 0.5 * math.sin(y[0])) / 0.25]

    sim = solve_ivp(rhs, (0.0, sol.T), [math.radians(-70), 0.0], rtol=1e-9, atol=1e-9,
                    dense_output=True)
    assert sim.y[0, -1] == pytest.approx(math.radians(-20), abs=5e-3)
    assert sim.y[1, -1] == pytest.approx(0.0, abs=5e-3)
    tt = np.linspace(0.0, sol.T, 4001)
    q, v = sim.sol(tt)
    tau = np.array([torque(*z) for z in zip(tt, q, v)])
    cost = np.trapezoid(0.1 * tau ** 2 + sum(np.interp(tt, t, a[:, k]) ** 2 for k in range(2))
                        + np.interp(tt, t, res) ** 2, tt)
    assert cost == pytest.approx(sol.cost, rel=0.02)


def test_radau_matrices_are_exact_for_polynomials():
    tau, D, w, e = radau_matrices()
    pts = np.r_[0.0, tau]
    for n in range(4):  # the interpolant has degree 3: derivatives exact
        np.testing.assert_allclose(D @ pts ** n, n * tau ** max(n - 1, 0) * (n > 0), atol=1e-12)
    for n in range(5):  # Radau quadrature with 3 points: exact to degree 4
        assert w @ tau ** n == pytest.approx(1.0 / (n + 1), abs=1e-12)
    for n in range(3):  # extrapolation to 0 of a degree-2 polynomial through the roots
        assert e @ tau ** n == pytest.approx(float(n == 0), abs=1e-12)


@pytest.mark.parametrize("kind", ["TD", "MTG"])
def test_pendulum_optimum_does_not_depend_on_the_scheme(kind):
    """Trapezoidal, Hermite-Simpson and Radau optima agree within 5 % in cost and final
    time (Hermite-Simpson and Radau, both higher order, within 0.5 %)."""
    a = predict(kind, "II", scheme="trapezoidal", intervals=40)
    b = predict(kind, "II", scheme="hermite-simpson", intervals=40)
    c = predict(kind, "II", scheme="radau", intervals=20)
    assert a.success and b.success and c.success
    assert a.cost == pytest.approx(b.cost, rel=0.05)
    assert a.T == pytest.approx(b.T, rel=0.05)
    assert c.cost == pytest.approx(b.cost, rel=0.005)
    assert c.T == pytest.approx(b.T, rel=0.005)
    assert np.abs(c.extra["path_residual"]).max() < 1e-6
    assert c.collocated.tolist() == [False] + [True] * (len(c.t) - 1)


@pytest.fixture(scope="module")
def short_window(subject01):
    from mtg_envs.data import subject01_trial

    return subject01_trial().gait_cycle("calcn_r", fraction=0.25)


def _apply_experimental_grf(model, data, window, t):
    """The window's GRF at time ``t`` (from the window start) as MuJoCo body wrenches."""
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    data.xfrc_applied[:] = 0.0
    tt = window.time[0] + t
    for body, load in window.loads.items():
        k = model.body(body).id
        F, P, T = (R_WORLD @ np.array([np.interp(tt, window.time, arr[:, c]) for c in range(3)])
                   for arr in (load.force, load.point, load.torque))
        data.xfrc_applied[k, :3] = F
        data.xfrc_applied[k, 3:] = T + np.cross(P - data.xipos[k], F)


def _simulator_error(model, sol, window, set_torques):
    """Largest relative mismatch between MuJoCo's forward-dynamics accelerations (contacts
    and limits off, the window's GRF applied) and the OCP's qddot at its points."""
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    data = mujoco.MjData(model)
    nq = model.nv
    worst = 0.0
    for i in np.flatnonzero(sol.collocated):
        data.qpos[:], data.qvel[:] = sol.x[i, :nq], sol.x[i, nq:2 * nq]
        qdd = sol.u[i, :nq]
        set_torques(data, i)
        _apply_experimental_grf(model, data, window, sol.t[i])
        mujoco.mj_forward(model, data)
        worst = max(worst, np.abs(data.qacc - qdd).max() / max(1.0, np.abs(qdd).max()))
    return worst


def test_td_tracking_converges_and_is_consistent_with_the_simulator(short_window):
    """The OCP's torques and GRF applied to hat2d.xml reproduce its accelerations."""
    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    res = track(short_window, model, "TD", scheme="hermite-simpson")
    sol = res.solution
    assert sol.success, sol.status
    assert np.abs(sol.extra["path_residual"]).max() < 1e-6
    assert res.mean_q_rmse_deg < 3.0 and res.mean_tau_rmse < 10.0
    nq = model.nv
    joint_dofs = [i for i in range(nq) if model.joint(i).name not in
                  ("pelvis_tx", "pelvis_ty", "pelvis_tilt")]

    def set_torques(data, i):
        data.qfrc_applied[:] = 0.0
        data.qfrc_applied[joint_dofs] = sol.u[i, nq:]

    assert _simulator_error(model, sol, short_window, set_torques) < 1e-6


def test_mtg_tracking_is_consistent_with_the_simulators_mtgs(short_window):
    """The OCP's states and activations, fed to hat2d_mtg.xml's MTG actuation (the
    simulator's evaluator of the same equations), give the OCP's MTG torques, and with
    the GRF reproduce its accelerations: the optimiser's MTGs are the simulator's."""
    from mtg_envs.actuation import MTGActuation
    from mtg_envs.mtg import HAT2D, MTGOptions

    ocp_model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    res = track(short_window, ocp_model, "MTG", cost="B", scheme="trapezoidal", max_iter=3000)
    sol = res.solution
    assert sol.success, sol.status
    model = mujoco.MjModel.from_xml_path(asset_path("hat2d_mtg.xml"))
    assert model.nv == ocp_model.nv
    act = MTGActuation(model, HAT2D, MTGOptions(smooth_fv=True), backend="numpy")
    nq = model.nv
    worst_torque = 0.0

    def set_torques(data, i):
        nonlocal worst_torque
        act.bind(data)
        data.qfrc_applied[:] = 0.0
        data.ctrl[:] = 0.0
        act.set_excitation(sol.x[i, 2 * nq:])
        tau = act.apply().copy()
        worst_torque = max(worst_torque, np.abs(tau - res.mtg_torques[i]).max())

    assert _simulator_error(model, sol, short_window, set_torques) < 1e-6
    assert worst_torque < 1e-9


def test_radau_tracking_converges_and_extrapolates_the_first_control(short_window):
    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    res = track(short_window, model, "TD", scheme="radau", mesh_intervals=8)
    sol = res.solution
    assert sol.success, sol.status
    # IPOPT's tol 1e-6 applies to the scaled constraints (g_scale 100 N, N m)
    assert np.abs(sol.extra["path_residual"]).max() < 1e-4
    assert len(sol.t) == 8 * 3 + 1 and sol.node.sum() == 9
    e = radau_matrices()[3]
    np.testing.assert_allclose(sol.u[0], e @ sol.u[1:4], atol=1e-8)
    assert res.mean_q_rmse_deg < 3.0 and res.mean_tau_rmse < 10.0


def test_mtg_tracking_converges_on_a_short_window(short_window):
    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    res = track(short_window, model, "MTG", cost="B", scheme="trapezoidal", max_iter=3000)
    sol = res.solution
    assert sol.success, sol.status
    assert np.abs(sol.extra["path_residual"]).max() < 1e-5
    assert np.all(res.activations >= -1e-8) and np.all(res.activations <= 1 + 1e-8)
    # tau = flexor + extensor, and the flexors push in their flexion direction
    mtg = res.mtg_torques
    assert mtg.shape[1] == 14
    knee_r = 2 * 2  # HAT2D order: lumbar, hip_r, knee_r, ...
    assert np.all(mtg[:, knee_r] <= 1e-6)  # knee flexor: negative knee_angle torque


def test_failed_solve_is_reported_not_presented(short_window):
    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    res = track(short_window, model, "TD", scheme="trapezoidal", max_iter=2)
    assert not res.solution.success
    assert "Maximum_Iterations" in res.solution.status


def test_capacity_shortfall_flags_what_the_mtgs_cannot_do(short_window):
    from mtg_envs.ocp.tracking import TrackingData, capacity_shortfall

    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    data = TrackingData(short_window, model)
    base = capacity_shortfall(data)
    assert set(base) == {"lumbar_extension", "hip_flexion_r", "knee_angle_r", "ankle_angle_r",
                         "hip_flexion_l", "knee_angle_l", "ankle_angle_l"}
    data.tau = data.tau * 0.0  # nothing asked: nothing short
    assert all(r["frames_short"] == 0 for r in capacity_shortfall(data).values())
    data.tau = np.full_like(data.tau, 1e4)  # beyond every tau0: short everywhere
    assert all(r["frames_short"] == 1.0 for r in capacity_shortfall(data).values())


def test_mtg_tracking_with_reserve_actuators(short_window):
    """The optional (non-thesis) reserve torques enter tau and the cost."""
    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    res = track(short_window, model, "MTG", scheme="trapezoidal", reserve_weight=1.0,
                max_iter=3000)
    sol = res.solution
    assert sol.success, sol.status
    nq = model.nv
    assert sol.u.shape[1] == nq + 7 + 14 + 7  # qddot, tau, adot, reserves
    reserve = sol.u[:, -7:]
    # tau = MTG joint torques + reserve, joint by joint (HAT2D order -> model order)
    from mtg_envs.mtg import HAT2D

    names = [model.joint(j).name for j in range(model.njnt)]
    joints = [n for n in names if not n.startswith("pelvis")]
    for k, joint in enumerate(HAT2D.joint_names):
        c = joints.index(joint)
        np.testing.assert_allclose(res.tau[:, c], res.mtg_torques[:, 2 * k]
                                   + res.mtg_torques[:, 2 * k + 1] + reserve[:, c], atol=1e-6)


def test_scaling_does_not_change_the_optimum():
    from mtg_envs.ocp import pendulum as pend
    from mtg_envs.ocp.transcription import solve

    # simulation III: every initial guess finds the same optimum (no local optima)
    plain = solve(pend.build("TD", -1.2217, 1.2217, 20))
    problem = pend.build("TD", -1.2217, 1.2217, 20)
    problem.x_scale, problem.u_scale, problem.g_scale = [2.0, 5.0], [50.0, 10.0], [10.0]
    scaled = solve(problem)
    assert plain.success and scaled.success
    assert scaled.cost == pytest.approx(plain.cost, rel=1e-6)
    np.testing.assert_allclose(scaled.x, plain.x, atol=1e-5)


@pytest.mark.parametrize("kwargs, message", [
    ({"intervals": 0}, "intervals must be a positive integer"),
    ({"intervals": -5}, "intervals must be a positive integer"),
    ({"starts": []}, "at least one"),
    ({"kind": "XX"}, "kind must be one of"),
    ({"scheme": "euler"}, "scheme must be one of"),
    ({"linear_solver": "ma57"}, "linear_solver must be one of"),
    ({"final_time": 10.0}, r"final_time must be in \[0.2, 4\], got 10"),
    ({"q_fin": 2.0}, r"q_fin must be in \[-1.5708, 1.5708\], got 2"),
    ({"tol": 0}, r"tol must be in \(0, inf\)"),
])
def test_pendulum_arguments_are_checked_before_solving(kwargs, message):
    kw = {"kind": "TD", **kwargs}
    kind = kw.pop("kind")
    with pytest.raises(ValueError, match=message):
        predict(kind, "I", **kw)


def test_degenerate_problems_are_refused_not_solved():
    from mtg_envs.ocp.pendulum import build

    p = build("TD", -1.2, -0.3, intervals=3)
    for bad_mesh, message in (([0, 0.5, 0.3, 1], "increase strictly"), ([0, 1.0][:1], "2 nodes"),
                              ([0.1, 0.5, 1.0], "from 0 to 1")):
        p.mesh = np.asarray(bad_mesh, float)
        with pytest.raises(ValueError, match=message):
            solve(p)
    p = build("TD", -1.2, -0.3, intervals=3)
    p.x_bounds = ([0.0, -100], [-1.0, 100])
    with pytest.raises(ValueError, match="lower bound 0 > upper bound -1 at index 0"):
        solve(p)
    p = build("TD", -1.2, -0.3, intervals=3)
    p.u_bounds = ([-1, -1, -1], [1, 1, 1])
    with pytest.raises(ValueError, match="u_bounds lower bound has shape"):
        solve(p)
    p = build("TD", -1.2, -0.3, intervals=3)
    p.x_initial = [3.0, 0.0]
    with pytest.raises(ValueError, match=r"x_initial\[0\] = 3 is outside the state bounds"):
        solve(p)
    # scales and guesses (CasADi said "lb <= ub", or numpy a reshape error)
    for field, value, message in (
            ("x_scale", [0.0, 1.0], "x_scale must be 2 finite positive"),
            ("x_scale", [np.nan, 1.0], "x_scale must be 2 finite positive"),
            ("x_scale", [1.0, 1.0, 1.0], "x_scale must be 2 finite positive"),
            ("u_scale", [-1.0, 1.0], "u_scale must be 2 finite positive"),
            ("x_guess", lambda s: [0.0, 0.0, 0.0], r"x_guess\(0\) must be 2 finite values"),
            ("u_guess", lambda s: [np.nan, 0.0], r"u_guess\(0\) must be 2 finite values"),
    ):
        p = build("TD", -1.2, -0.3, intervals=3)
        setattr(p, field, value)
        with pytest.raises(ValueError, match=message):
            solve(p)


def test_tracking_arguments_are_checked(short_window):
    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    for kwargs, message in (({"cost": "E"}, "cost must be one of"),
                            ({"mesh_intervals": 0}, "mesh_intervals must be"),
                            ({"reserve_weight": -1, "kind": "MTG"}, "reserve_weight must be"),
                            ({"weights": (1, 2)}, "3 numbers"),
                            ({"linear_solver": "ma97"}, "linear_solver must be one of")):
        kw = {"kind": "TD", **kwargs}
        with pytest.raises(ValueError, match=message):
            track(short_window, model, kw.pop("kind"), **kw)


def test_a_failed_tracking_solve_says_so(short_window):
    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    res = track(short_window, model, "MTG", scheme="trapezoidal", max_iter=3)
    assert not res.success and "Maximum_Iterations" in res.status
    assert res.summary()["success"] is False


@pytest.fixture(scope="module")
def full_cycle(subject01):
    from mtg_envs.data import subject01_trial

    return subject01_trial().gait_cycle("calcn_r")


@pytest.mark.parametrize("kind, q_deg, tau_nm, iterations", [
    ("TD", 0.3107, 2.2181, 9), ("MTG", 3.8971, 5.3659, 160)])
def test_full_cycle_tracking_regression(full_cycle, kind, q_deg, tau_nm, iterations):
    """The full cycle's figures of the README (trapezoidal, one interval per frame, cost
    B): a change of the model, the data pipeline or the transcription moves them."""
    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    res = track(full_cycle, model, kind, cost="B", scheme="trapezoidal", max_iter=3000)
    assert res.success
    assert res.mean_q_rmse_deg == pytest.approx(q_deg, abs=0.01)
    assert res.mean_tau_rmse == pytest.approx(tau_nm, abs=0.02)
    assert abs(res.solution.iterations - iterations) <= max(2, 0.15 * iterations)


def test_a_reference_outside_the_joint_ranges_is_refused(short_window):
    from dataclasses import replace

    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    q = short_window.q.copy()
    k = short_window.column("knee_angle_r")
    q[:, k] = -q[:, k]  # a 3D model's knee, positive in flexion, fed in as it is
    with pytest.raises(ValueError, match="knee_angle_r leaves the model's joint range"):
        track(replace(short_window, q=q), model, "TD")


def test_tracking_reports_the_pelvis_and_meshes_by_duration(short_window):
    from mtg_envs.ocp.tracking import MESH_DENSITY

    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    res = track(short_window, model, "TD")
    T = short_window.time[-1] - short_window.time[0]
    assert res.solution.node.sum() - 1 == round(T * MESH_DENSITY)
    assert set(res.pelvis_rmse_m) == {"pelvis_tx", "pelvis_ty"}
    assert 0 <= res.pelvis_rmse_m["pelvis_ty"] < 0.05 and res.pelvis_tilt_rmse_deg < 3


def test_excitation_bounds_keep_the_activation_rates_reachable(short_window):
    """With ``excitation_bounds`` the optimum's activation rates are ones first-order
    activation dynamics (excitations in [0, 1]) can follow; the thesis' problem (rates
    bounded by 50 1/s only) decays faster than the 60 ms deactivation allows."""
    from mtg_envs.mtg import HAT2D

    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))

    def rates(res):
        a = res.activations
        adot = res.solution.u[:, model.nv + 7:model.nv + 7 + 14]
        return a, adot

    plain = track(short_window, model, "MTG", cost="B", scheme="trapezoidal", max_iter=3000)
    bounded = track(short_window, model, "MTG", cost="B", scheme="trapezoidal", max_iter=3000,
                    excitation_bounds=True)
    assert plain.success and bounded.success
    for res, reachable in ((plain, False), (bounded, True)):
        a, adot = rates(res)
        u_rise = a + HAT2D.tau_act * adot    # the excitation a rise needs
        u_fall = a + HAT2D.tau_deact * adot  # the excitation a decay needs
        ok = (u_rise <= 1 + 1e-6) & (u_fall >= -1e-6)
        assert ok.all() == reachable
    # a margin m narrows the excitations to [m, 1 - m]; the plain bounds' optimum leaves it
    margined = track(short_window, model, "MTG", cost="B", scheme="trapezoidal", max_iter=3000,
                     excitation_bounds=True, excitation_margin=0.1)
    assert margined.success
    for res, within in ((bounded, False), (margined, True)):
        a, adot = rates(res)
        inside = ((a + HAT2D.tau_act * adot <= 0.9 + 1e-6)
                  & (a + HAT2D.tau_deact * adot >= 0.1 - 1e-6))
        assert inside.all() == within
    with pytest.raises(ValueError, match="MTG tracking only"):
        track(short_window, model, "TD", excitation_bounds=True)
    with pytest.raises(ValueError, match="needs excitation_bounds"):
        track(short_window, model, "MTG", excitation_margin=0.1)
    with pytest.raises(ValueError, match="excitation_margin"):
        track(short_window, model, "MTG", excitation_bounds=True, excitation_margin=0.5)
