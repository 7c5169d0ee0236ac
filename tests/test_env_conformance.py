"""The checks Gymnasium runs on its MuJoCo envs, for every registered mtg_envs environment."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import mtg_envs  # noqa: F401  (registers the environments)

PEND_TD, PEND_MTG = "mtg_envs/PendulumTorque-v1", "mtg_envs/PendulumMTG-v1"
GAIT_TD, GAIT_MTG = "mtg_envs/GaitTrackTorque-v1", "mtg_envs/GaitTrackMTG-v1"
VARIANTS = {
    "pend-td": (PEND_TD, {}),
    "pend-mtg": (PEND_MTG, {}),
    "pend-mtg-reserve": (PEND_MTG, {"reserve": True}),
    "pend-mtg-actdyn": (PEND_MTG, {"activation_dynamics": True, "reserve": True}),
    "pend-mtg-damping": (PEND_MTG, {"damping": True, "smooth_fv": True}),
    "gait-td": (GAIT_TD, {}),
    "gait-td-assist": (GAIT_TD, {"assist": True}),
    "gait-mtg": (GAIT_MTG, {}),
    "gait-mtg-assist-direct": (GAIT_MTG, {"assist": True, "activation_dynamics": False,
                                          "damping": True}),
}
GAIT = {k for k in VARIANTS if k.startswith("gait")}


@pytest.fixture(params=list(VARIANTS))
def variant(request):
    if request.param in GAIT:
        request.getfixturevalue("subject01")  # gait envs need the data
    return VARIANTS[request.param]


def rollout(env, seed, n=60, options=None):
    obs, _ = env.reset(seed=seed, options=options)
    env.action_space.seed(seed)
    out = [obs]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        out.append(np.append(obs, r))
        if term or trunc:
            obs, _ = env.reset()
            out.append(obs)
    return np.concatenate(out)


def test_gymnasium_check_env(variant):
    env_id, kwargs = variant
    env = gym.make(env_id, **kwargs)
    gym_check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_sb3_check_env(variant):
    from stable_baselines3.common.env_checker import check_env

    env_id, kwargs = variant
    env = gym.make(env_id, **kwargs)
    check_env(env.unwrapped, warn=True)
    env.close()


def test_same_seed_same_rollout(variant):
    env_id, kwargs = variant
    kwargs = {"reset_noise_scale": 0.05, **kwargs}
    a = rollout(gym.make(env_id, **kwargs), seed=7)
    b = rollout(gym.make(env_id, **kwargs), seed=7)
    c = rollout(gym.make(env_id, **kwargs), seed=8)
    np.testing.assert_array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_pickle_round_trip(variant):
    env_id, kwargs = variant
    env = gym.make(env_id, **kwargs).unwrapped
    clone = pickle.loads(pickle.dumps(env))
    np.testing.assert_array_equal(rollout(env, 3, n=40), rollout(clone, 3, n=40))


def test_reset_state_and_observation_structure(variant):
    env_id, kwargs = variant
    env = gym.make(env_id, **kwargs).unwrapped
    obs, info = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape and obs.dtype == np.float64
    assert sum(env.observation_structure.values()) - \
        env.observation_structure.get("skipped_qpos", 0) == obs.size
    assert np.all(np.isfinite(obs)) and isinstance(info, dict)
    assert env.data.time == 0.0
    # reset after stepping returns to a fresh state
    for _ in range(5):
        if env.step(env.action_space.sample())[2]:
            break
    obs2, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs, obs2)


@pytest.mark.parametrize("frame_skip", [1, 3])
def test_frame_skip_sets_dt(variant, frame_skip):
    env_id, kwargs = variant
    env = gym.make(env_id, frame_skip=frame_skip, **kwargs).unwrapped
    env.reset(seed=0)
    env.step(env.action_space.sample())
    assert env.dt == pytest.approx(frame_skip * env.model.opt.timestep)
    assert env.data.time == pytest.approx(env.dt)
    assert env.metadata["render_fps"] == round(1 / env.dt)


def test_rgb_array_render_headless(variant):
    env_id, kwargs = variant
    env = gym.make(env_id, render_mode="rgb_array", width=160, height=120, **kwargs)
    env.reset(seed=0)
    img = env.render()
    env.close()
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert img.std() > 5  # a scene, not a blank frame


def test_async_vector_env_matches_sync(variant):
    env_id, kwargs = variant
    sync = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync", **kwargs)
    asyn = gym.make_vec(env_id, num_envs=2, vectorization_mode="async", **kwargs)
    try:
        o1, _ = sync.reset(seed=5)
        o2, _ = asyn.reset(seed=5)
        np.testing.assert_array_equal(o1, o2)
        sync.action_space.seed(5)
        for _ in range(15):
            act = sync.action_space.sample()
            r1, r2 = sync.step(act), asyn.step(act)
            np.testing.assert_array_equal(r1[0], r2[0])
            np.testing.assert_array_equal(r1[1], r2[1])
    finally:
        sync.close()
        asyn.close()


def test_sb3_make_vec_env(variant):
    from stable_baselines3.common.env_util import make_vec_env

    env_id, kwargs = variant
    venv = make_vec_env(env_id, n_envs=2, seed=0, env_kwargs=kwargs)
    obs = first = venv.reset()
    assert obs.shape == (2,) + venv.observation_space.shape and np.isfinite(obs).all()
    for _ in range(5):
        obs, reward, done, infos = venv.step(np.array([venv.action_space.sample()
                                                       for _ in range(2)]))
        assert obs.shape[0] == 2 and reward.shape == (2,) and np.isfinite(reward).all()
        assert len(infos) == 2
    # the same seed, the same first observations (make_vec_env seeds env k with seed + k)
    again = make_vec_env(env_id, n_envs=2, seed=0, env_kwargs=kwargs)
    np.testing.assert_array_equal(again.reset(), first)
    venv.close()
    again.close()


@pytest.mark.parametrize("env_id", [PEND_TD, PEND_MTG, GAIT_TD, GAIT_MTG])
def test_nan_action_raises(env_id, request):
    if env_id.startswith("mtg_envs/Gait"):
        request.getfixturevalue("subject01")
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    n = env.action_space.shape[0]
    qpos = env.data.qpos.copy()
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(n, np.nan, dtype=np.float32))
    for bad in (np.inf, -np.inf, np.nan):
        action = np.zeros(n)
        action[-1] = bad
        with pytest.raises(ValueError, match="finite"):
            env.step(action)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(n + 1, dtype=np.float32))
    np.testing.assert_array_equal(env.data.qpos, qpos)  # untouched


@pytest.mark.parametrize("env_id", [PEND_TD, PEND_MTG, GAIT_TD, GAIT_MTG])
def test_huge_finite_actions_are_clipped_not_rejected(env_id, request):
    """1e308 in two components overflows the sum; it is still finite, hence clipped."""
    if env_id.startswith("mtg_envs/Gait"):
        request.getfixturevalue("subject01")
    env = gym.make(env_id).unwrapped
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, dtype=np.float64)
    action[:2] = 1e308
    env.step(action)
    assert np.all(np.isfinite(env.data.qpos))


@pytest.mark.parametrize("env_id", [PEND_TD, PEND_MTG, GAIT_TD, GAIT_MTG])
def test_every_env_refuses_to_step_before_reset_and_after_termination(env_id, request):
    """Both families alike: a raw env steps only inside an episode (documented in base.py)."""
    if env_id.startswith("mtg_envs/Gait"):
        request.getfixturevalue("subject01")
    env = gym.make(env_id).unwrapped
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    with pytest.raises(RuntimeError, match="before reset"):
        env.step(zero)
    env.reset(seed=0)
    terminated = False
    for _ in range(2000):  # pendulum: the horizon; gait: the model falls without torques
        terminated = env.step(env.action_space.sample())[2]
        if terminated:
            break
    assert terminated
    qpos = env.data.qpos.copy()
    with pytest.raises(RuntimeError, match="ended .terminated or truncated.: call reset"):
        env.step(zero)
    np.testing.assert_array_equal(env.data.qpos, qpos)
    env.reset(seed=1)
    env.step(zero)  # a new episode steps again


def test_divergence_ends_the_episode_the_same_way_in_every_env(variant):
    """A NaN state: MuJoCo resets the data to the reference pose with only a warning, so
    the episode went on from there (the pendulum raised only if NaN survived the step).
    Every env now terminates: reward 0, the last finite observation, the reason in info."""
    env_id, kwargs = variant
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    obs, _, _, _, usual = env.step(env.action_space.low)
    env.unwrapped.data.qvel[0] = np.nan
    out, reward, terminated, truncated, info = env.step(env.action_space.low)
    assert terminated and not truncated and reward == 0.0
    assert info["termination"] == "non-finite state"
    # the step's info has a finite step's keys (its reward terms 0), so that a logger or
    # wrapper reading them does not fail on the one step that diverged
    assert set(info) - {"termination"} == set(usual) - {"termination"}
    terms = [k for k in info if k.startswith(("reward_", "cost_"))]
    assert terms and all(info[k] == 0.0 for k in terms)
    np.testing.assert_array_equal(out, obs)
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(env.action_space.low)
    out, _ = env.reset(seed=1)
    assert np.isfinite(out).all()
