"""The model-based controllers (mtg_envs.control): the periodic Riccati solution, the
env's own linearisation, the box-constrained action, and TVLQR walking in the env."""

import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

import mtg_envs  # noqa: F401  (registers the envs)
from mtg_envs.control import CycleLQR, get_state, linearize, periodic_lqr, set_state, transition
from mtg_envs.control.tvlqr import box_projection


def test_periodic_lqr_of_a_constant_system_is_the_stationary_dare_solution():
    rng = np.random.default_rng(0)
    n, m, N = 4, 2, 7
    A = np.eye(n) + 0.1 * rng.normal(size=(n, n))  # open-loop unstable in general
    B = rng.normal(size=(n, m))
    Q, R = np.diag([1.0, 2.0, 0.5, 3.0]), np.diag([0.3, 0.7])
    K, P, H, sweeps = periodic_lqr(np.repeat(A[None], N, 0), np.repeat(B[None], N, 0), Q, R)
    P_dare = scipy.linalg.solve_discrete_are(A, B, Q, R)
    K_dare = np.linalg.solve(R + B.T @ P_dare @ B, B.T @ P_dare @ A)
    np.testing.assert_allclose(P[0], P_dare, rtol=1e-6)
    np.testing.assert_allclose(K[3], K_dare, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(H[0], R + B.T @ P_dare @ B, rtol=1e-6)
    assert np.abs(np.linalg.eigvals(A - B @ K[0])).max() < 1.0


def test_periodic_lqr_stabilises_a_periodic_system_unstable_at_every_step():
    rng = np.random.default_rng(1)
    N, n, m = 5, 3, 1
    A = np.array([np.eye(n) * 1.2 + 0.2 * rng.normal(size=(n, n)) for _ in range(N)])
    B = rng.normal(size=(N, n, m))
    K, P, H, _ = periodic_lqr(A, B, np.eye(n), np.eye(m))
    M = np.eye(n)
    for k in range(N):
        M = (A[k] - B[k] @ K[k]) @ M
    assert np.abs(np.linalg.eigvals(M)).max() < 1.0  # the monodromy of the closed loop
    # the Riccati equation holds at every step, the last leading to the first
    for k in range(N):
        Pn = P[(k + 1) % N]
        Kk = np.linalg.solve(np.eye(m) + B[k].T @ Pn @ B[k], B[k].T @ Pn @ A[k])
        np.testing.assert_allclose(K[k], Kk, rtol=1e-6, atol=1e-9)


def test_box_projection_is_the_constrained_quadratic_minimum():
    rng = np.random.default_rng(2)
    for _ in range(20):
        L = rng.normal(size=(6, 6))
        H = L @ L.T + 0.1 * np.eye(6)
        u = rng.normal(size=6) * 2.0
        low, high = -np.ones(6), np.ones(6)
        v = box_projection(u, H, low, high)
        ref = scipy.optimize.minimize(lambda z: (z - u) @ H @ (z - u), np.zeros(6),
                                      jac=lambda z: 2 * H @ (z - u), bounds=[(-1, 1)] * 6,
                                      method="L-BFGS-B", options={"ftol": 1e-14, "gtol": 1e-12})
        f = lambda z: (z - u) @ H @ (z - u)  # noqa: E731
        assert np.all(v >= low) and np.all(v <= high)
        assert f(v) <= f(ref.x) + 1e-7 * max(1.0, f(ref.x))
    inside = np.array([0.2, -0.5, 0.9, 0.0, 0.1, -0.3])
    assert box_projection(inside, np.eye(6), low, high) is inside


@pytest.fixture(scope="module")
def td_env(subject01):
    env = gym.make("mtg_envs/GaitTrackTorque-v1", reset_noise_scale=0.0)
    env.reset(seed=0, options={"phase": 0.3})
    return env


def test_the_linearisation_predicts_the_env_step_and_leaves_the_episode_alone(td_env):
    base = td_env.unwrapped
    x0 = get_state(td_env)
    step_index, clock = base._step_index, base.data.time
    u = np.full(7, 0.05)
    A, B = linearize(td_env, x0, u)
    nxt = transition(td_env, x0, u)
    rng = np.random.default_rng(3)
    dx, du = 1e-5 * rng.normal(size=x0.size), 1e-4 * rng.normal(size=7)
    exact = transition(td_env, x0 + dx, u + du) - nxt
    linear = A @ dx + B @ du
    assert np.linalg.norm(exact - linear) < 0.02 * np.linalg.norm(exact)
    # the same state, the same step (no memory in the simulator between calls)
    np.testing.assert_array_equal(transition(td_env, x0, u), nxt)
    assert base._step_index == step_index and base.data.time == clock
    set_state(td_env, x0)
    np.testing.assert_array_equal(get_state(td_env), x0)
    with pytest.raises(ValueError, match="state has shape"):
        set_state(td_env, x0[:-1])


def test_tvlqr_walks_in_the_env_where_the_optimums_controls_alone_fall(td_env):
    ctrl = CycleLQR.from_ocp(td_env, tolerance={"angle": np.radians(5), "angular_rate": 2.0})
    assert ctrl.result.success and ctrl.stats["frames"] == td_env.unwrapped.steps_per_cycle

    def walk(policy, steps):
        td_env.reset(seed=5, options={"phase": 0.3})
        for n in range(steps):
            _, _, terminated, truncated, info = td_env.step(policy())
            if terminated or truncated:
                return n + 1, info
        return steps, None

    open_loop, _ = walk(lambda: ctrl.nominal()[1], 400)
    closed_loop, _ = walk(ctrl, 400)
    assert open_loop < 150          # the feedforward alone topples the model
    assert closed_loop == 400       # feedback walks on (more than 2.5 gait cycles)
    with pytest.raises(ValueError, match="one row per reference frame"):
        CycleLQR(td_env, ctrl.x_nom[:-1], ctrl.u_nom)


def test_control_gait_job_writes_its_results(tmp_path, subject01):
    from mtg_envs.jobs.control_gait import run_control_gait

    out = run_control_gait(str(tmp_path), "TD", episodes=1, seed=1000, plot=False)
    saved = __import__("json").loads((tmp_path / "results.json").read_text())
    assert saved["model"] == "TD" and saved["env"] == "mtg_envs/GaitTrackTorque-v1"
    assert saved["seeds"] == [1000] and len(saved["per_episode"]) == 1
    assert saved["full_fraction"] == out["full_fraction"] == 1.0
    assert saved["mean_joint_rmse_deg_full"] < 3.0
    assert 0 < saved["open_loop_within_5deg_s"]["mean"] < 1.0


def test_the_tvlqrs_nominal_takes_the_ocp_weights_it_is_given(td_env):
    """``ocp_weights`` reach the tracking OCP behind the nominal: Table 4's own weights give
    the default nominal, ten times the torque weight a nominal nearer the data's torques;
    with a solved result given they would be ignored, so they are refused."""
    from mtg_envs.ocp.tracking import TD_WEIGHTS

    default = CycleLQR.from_ocp(td_env)
    same = CycleLQR.from_ocp(td_env, ocp_weights=TD_WEIGHTS)
    w_tau = (TD_WEIGHTS[0], 10 * TD_WEIGHTS[1], TD_WEIGHTS[2])
    torque_heavy = CycleLQR.from_ocp(td_env, ocp_weights=w_tau)
    np.testing.assert_allclose(same.x_nom, default.x_nom, atol=1e-9)
    tau_err = [np.mean(list(c.result.tau_rmse.values())) for c in (default, torque_heavy)]
    assert tau_err[1] < 0.9 * tau_err[0], tau_err
    with pytest.raises(ValueError, match="the result given was solved with its own"):
        CycleLQR.from_ocp(td_env, result=default.result, ocp_weights=TD_WEIGHTS)
