"""The pendulum environments: Gymnasium conformance, physics, MTG torques, bad input."""

import math
import gymnasium as gym
import mujoco
import numpy as np
import pytest

import mtg_envs  # noqa: F401  (registers the environments)
from mtg_envs.mtg import PENDULUM

TD, MTG = "mtg_envs/PendulumTorque-v1", "mtg_envs/PendulumMTG-v1"


def test_torque_env_physics_matches_analytic_pendulum():
    """qacc = (tau - m g l sin q) / (m l^2) for the 1 kg, 0.5 m point pendulum."""
    env = gym.make(TD, frame_skip=1).unwrapped
    env.reset(seed=0)
    for tau in (-10.0, -3.0, 0.0, 4.0, 10.0):
        q = float(env.data.qpos[0])
        env.step(np.float32([tau]))
        assert env.data.qacc[0] == pytest.approx((tau - 9.81 * 0.5 * math.sin(q)) / 0.25,
                                                 rel=1e-6)


def independent_mtg(q, qdot, a):
    """Pendulum flexor/extensor torques from the thesis' eqs. 2-4 (Thelen's fV)."""
    out = []
    for d, act in ((1, a[0]), (-1, a[1])):
        fa = max((q + 0.02) ** 2 / (4 * -0.57) + 1.0, 0.0)
        v = -d * qdot / PENDULUM["hinge"].flexor.qdot_max
        fv = 0.0 if v <= -1 else ((1 + v) / (1 - 4 * v) if v <= 0 else
                                  (1 + v * 1.6 / 0.06) / (1 + v / 0.06))
        out.append(d * 10.0 * act * fa * fv)
    return out


@pytest.mark.parametrize("reserve", [False, True])
def test_qfrc_actuator_equals_independent_mtg_formula(reserve):
    env = gym.make(MTG, frame_skip=1, reserve=reserve).unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(100):
        q, qdot = float(env.data.qpos[0]), float(env.data.qvel[0])
        action = env.action_space.sample()
        _, _, term, _, info = env.step(action)
        flex, ext = independent_mtg(q, qdot, action[:2])
        res = float(action[2]) if reserve else 0.0
        # mj_step's forward pass ran on the pre-step state: qfrc_actuator is its torque
        assert env.data.qfrc_actuator[0] == pytest.approx(flex + ext + res, abs=1e-3 * 10 * 0.5)
        assert info["tau_flexor"] >= 0 >= info["tau_extensor"]
        assert info["tau_flexor"] == pytest.approx(flex, abs=1e-2)
        if term:
            env.reset(seed=int(rng.integers(100)))


def test_mtg_torque_recomputed_every_physics_step():
    """frame_skip=10 equals ten frame_skip=1 steps, not one torque held for ten steps."""
    a = gym.make(MTG, frame_skip=10).unwrapped
    b = gym.make(MTG, frame_skip=1).unwrapped
    a.reset(seed=0)
    b.reset(seed=0)
    act = np.float32([0.8, 0.1])
    a.step(act)
    for _ in range(10):
        b.step(act)
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)
    np.testing.assert_array_equal(a.data.qvel, b.data.qvel)
    # holding the first step's torque instead gives a different state
    m = mujoco.MjModel.from_xml_path(a.fullpath)
    d = mujoco.MjData(m)
    d.qpos[:] = a.task["q_ini"]
    d.ctrl[:2] = independent_mtg(d.qpos[0], 0.0, act)
    mujoco.mj_step(m, d, nstep=10)
    assert abs(d.qvel[0] - a.data.qvel[0]) > 1e-6


def test_several_mtg_envs_and_walker2d_in_one_process():
    def run(env_id, n, **kw):
        env = gym.make(env_id, **kw)
        env.reset(seed=1)
        env.action_space.seed(1)
        return env, [env.action_space.sample() for _ in range(n)]

    alone = {}
    for key, (env_id, kw) in {"m1": (MTG, {}), "m2": (MTG, {"reserve": True}),
                              "w": ("Walker2d-v5", {})}.items():
        env, acts = run(env_id, 30, **kw)
        alone[key] = np.array([env.step(a)[0] for a in acts])
    envs = {"m1": run(MTG, 30), "m2": run(MTG, 30, reserve=True), "w": run("Walker2d-v5", 30)}
    together = {k: [] for k in envs}
    for i in range(30):
        for k, (env, acts) in envs.items():
            together[k].append(env.step(acts[i])[0])
    for k in envs:
        np.testing.assert_array_equal(np.array(together[k]), alone[k])


@pytest.mark.parametrize("name, degrees", [("I", (-70, -20)), ("II", (-20, -70)),
                                           ("III", (-70, 70)), ("IV", (-20, 70))])
def test_presets_are_figure_13(name, degrees):
    env = gym.make(TD, preset=name).unwrapped
    obs, info = env.reset(seed=0)
    assert obs[0] == pytest.approx(math.radians(degrees[0]))
    assert obs[2] == pytest.approx(math.radians(degrees[1]))
    obs, info = env.reset(options={"preset": "III"})
    assert info["task"]["q_fin"] == pytest.approx(math.radians(70))


def test_reset_options_and_horizon():
    env = gym.make(TD).unwrapped
    env.reset(seed=0, options={"q_ini": 0.1, "q_fin": -0.2, "horizon": 0.05})
    assert env.task == {"q_ini": 0.1, "q_fin": -0.2, "horizon": 0.05}
    steps = 0
    while True:
        steps += 1
        _, r, term, trunc, info = env.step(np.float32([0.0]))
        if term:
            break
        assert info["reward_goal"] == 0.0
    assert steps == 5 and not trunc
    assert info["reward_goal"] == pytest.approx(
        -100.0 * ((env.data.qpos[0] + 0.2) ** 2 + 0.1 * env.data.qvel[0] ** 2))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.float32([0.0]))
    env.reset()  # options last one episode only
    assert env.task["q_ini"] == pytest.approx(math.radians(-70))


def test_reward_is_table1_running_cost_plus_goal():
    env = gym.make(MTG, reserve=True, frame_skip=1).unwrapped
    env.reset(seed=0)
    a = np.float32([0.5, 0.2, 3.0])
    _, r, _, _, info = env.step(a)
    tau = info["tau"]
    h = env.model.opt.timestep
    assert info["cost_torque"] == pytest.approx(h * 0.1 * tau**2)
    assert info["cost_activation"] == pytest.approx(h * (0.5**2 + 0.2**2), rel=1e-6)
    assert info["cost_reserve"] == pytest.approx(h * 9.0)
    assert r == pytest.approx(info["reward_running"] + info["reward_goal"])
    assert info["reward_running"] == pytest.approx(
        -(info["cost_torque"] + info["cost_activation"] + info["cost_reserve"]))


def test_reserve_limit_bounds_the_reserve_in_the_action_space_and_the_simulation():
    """``reserve_limit``: the reserve's action bound and the actuator's ctrlrange (an
    action beyond it is clipped, and costs as clipped); refused without the reserve."""
    env = gym.make(MTG, reserve=True, reserve_limit=0.5, frame_skip=1).unwrapped
    assert env.reserve_limit == 0.5 and env.action_space.high[2] == np.float32(0.5)
    assert gym.make(MTG, reserve=True).unwrapped.reserve_limit == 10.0  # the MJCF's
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.float32([0.0, 0.0, 3.0]))
    assert info["tau_reserve"] == pytest.approx(0.5)
    assert info["cost_reserve"] == pytest.approx(env.model.opt.timestep * 0.25)
    with pytest.raises(ValueError, match="reserve_limit bounds the reserve actuator: it "
                                         "needs reserve=True"):
        gym.make(MTG, reserve_limit=1.0)
    with pytest.raises(ValueError, match=r"reserve_limit must be in \(0, inf\)"):
        gym.make(MTG, reserve=True, reserve_limit=0.0)


def test_activation_dynamics():
    env = gym.make(MTG, activation_dynamics=True, frame_skip=1).unwrapped
    obs, _ = env.reset(seed=0)
    assert env.observation_structure["activation"] == 2 and obs.shape == (6,)
    np.testing.assert_array_equal(obs[4:], 0.0)
    obs, *_ = env.step(np.float32([1.0, 0.0]))
    h = env.model.opt.timestep
    assert obs[4] == pytest.approx(h / PENDULUM.tau_act) and obs[5] == 0.0
    for _ in range(200):
        obs, *_ = env.step(np.float32([1.0, 0.0]))
    assert obs[4] == pytest.approx(1.0, abs=1e-6)


def test_damping_is_eq7_in_qfrc_passive():
    env = gym.make(MTG, damping=True, frame_skip=1).unwrapped
    env.reset(seed=0)
    for _ in range(20):
        env.step(np.float32([0.0, 0.0]))
    beta = PENDULUM["hinge"].damping
    mujoco.mj_forward(env.model, env.data)
    assert env.data.qfrc_passive[0] == pytest.approx(-beta * env.data.qvel[0])
    assert beta == pytest.approx(0.2 * 20 / 20)


@pytest.mark.parametrize("env_id", [TD, MTG])
def test_bad_actions(env_id):
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    n = env.action_space.shape[0]
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(n, np.nan, dtype=np.float32))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(n, np.inf, dtype=np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(n + 1, dtype=np.float32))
    assert np.all(np.isfinite(env.data.qpos))
    # out of range is clipped to the action space (documented)
    twin = gym.make(env_id).unwrapped
    twin.reset(seed=0)
    o1 = env.step(np.full(n, 50.0, dtype=np.float32))[0]
    o2 = twin.step(env.action_space.high)[0]
    np.testing.assert_array_equal(o1, o2)


def test_bad_configuration_errors():
    with pytest.raises(ValueError, match="unknown preset 'V'"):
        gym.make(TD, preset="V")
    env = gym.make(TD).unwrapped
    with pytest.raises(ValueError, match="unknown preset"):
        env.reset(options={"preset": "x"})
    with pytest.raises(TypeError, match="q_fin must be a real number"):
        env.reset(options={"q_fin": "20"})
    with pytest.raises(TypeError, match="real number"):
        env.reset(options={"horizon": True})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"q_final": 1.0})
    with pytest.raises(TypeError, match="options must be a dict"):
        env.reset(options=[1])
    with pytest.raises(ValueError, match="outside the joint range"):
        env.reset(options={"q_ini": 2.0})
    with pytest.raises(ValueError, match="horizon must be positive"):
        gym.make(TD, horizon=-1)
    with pytest.raises(ValueError, match="no passive elements"):
        gym.make(MTG, passive=True)
    with pytest.raises(FileNotFoundError, match="bundled assets"):
        gym.make(TD, xml_file="nope.xml")
    with pytest.raises(ValueError, match="frame_skip"):
        gym.make(TD, frame_skip=0)


def test_xml_file_and_frame_skip_kwargs(tmp_path):
    from mtg_envs.assets_path import asset_path

    env = gym.make(TD, xml_file=asset_path("pendulum.xml"), frame_skip=2).unwrapped
    assert env.dt == pytest.approx(2 * env.model.opt.timestep)
    assert env.metadata["render_fps"] == round(1 / env.dt)
    # a user's own copy of the model, with a heavier bob, is honoured
    body = open(asset_path("pendulum_body.xml")).read().replace('mass="1"', 'mass="2"')
    (tmp_path / "pendulum_body.xml").write_text(body)
    (tmp_path / "heavy.xml").write_text(open(asset_path("pendulum.xml")).read())
    heavy = gym.make(TD, xml_file=str(tmp_path / "heavy.xml")).unwrapped
    assert heavy.model.body_mass[1] == 2.0


def test_registered_time_limit_is_the_default_horizon():
    """max_episode_steps (100) is the 1 s horizon where the task terminates itself."""
    for env_id in ("mtg_envs/PendulumTorque-v1", "mtg_envs/PendulumMTG-v1"):
        env = gym.make(env_id)
        assert env.spec.max_episode_steps == round(1.0 / env.unwrapped.dt) == 100
        env.reset(seed=0)
        for n in range(1, 101):
            _, _, terminated, truncated, _ = env.step(env.action_space.sample() * 0)
            if terminated:
                break
        assert n == 100 and terminated


def test_import_sets_no_gl_backend_and_bad_sizes_fail_at_make():
    """``import mtg_envs`` leaves MUJOCO_GL alone (an offscreen render_mode chooses EGL
    without a display); a non-positive width fails at gym.make, not at the first render."""
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    code = ("import os, mtg_envs, gymnasium as gym; assert 'MUJOCO_GL' not in os.environ; "
            "gym.make('mtg_envs/PendulumTorque-v1'); assert 'MUJOCO_GL' not in os.environ; "
            "gym.make('mtg_envs/PendulumTorque-v1', render_mode='rgb_array'); "
            "print(os.environ['MUJOCO_GL'])")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == "egl"
    for bad in (-1, 0, 2.5, True):
        with pytest.raises(ValueError, match="width must be a positive integer"):
            gym.make(TD, render_mode="rgb_array", width=bad)


def test_an_id_naming_its_module_makes_the_env_without_importing_mtg_envs():
    """What docs/environments.md offers for Gymnasium's "Namespace mtg_envs not found"."""
    import subprocess
    import sys

    code = ("import sys, gymnasium as gym\n"
            "try:\n    gym.make('mtg_envs/PendulumTorque-v1')\n"
            "except gym.error.NamespaceNotFound as e:\n    print('not found:', e)\n"
            "assert 'mtg_envs' not in sys.modules\n"
            "env = gym.make('mtg_envs:mtg_envs/PendulumTorque-v1')\n"
            "print(env.spec.id, env.spec.max_episode_steps)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    assert out[0].startswith("not found: Namespace mtg_envs not found")
    assert out[1] == "mtg_envs/PendulumTorque-v1 100"


@pytest.mark.parametrize("env_id, kwargs", [
    ("mtg_envs/PendulumMTG-v1", {"reserve": "False"}),  # a string is truthy: 3 actions
    ("mtg_envs/PendulumMTG-v1", {"passive": "no"}),
    ("mtg_envs/PendulumMTG-v1", {"activation_dynamics": 1}),
    ("mtg_envs/PendulumMTG-v1", {"mtg_implicit": "True"}),
])
def test_switches_must_be_booleans(env_id, kwargs):
    name = next(iter(kwargs))
    with pytest.raises(TypeError, match=f"{name} must be True or False"):
        gym.make(env_id, **kwargs)
