"""The batched pendulum envs (mtg_envs.envs.pendulum_vector) against N single envs."""

import gymnasium as gym
import numpy as np
import pytest

import mtg_envs  # noqa: F401

TD, MTG = "mtg_envs/PendulumTorque-v1", "mtg_envs/PendulumMTG-v1"


def _single(env_id, **kwargs):
    backend = {"mtg_backend": "plugin"} if env_id == MTG else {}
    return gym.make(env_id, **backend, **kwargs)


@pytest.mark.parametrize("env_id, kwargs", [
    (TD, {"horizon": 0.15}),
    (TD, {"task_range": (-1.2, 1.2), "reset_noise_scale": 0.05, "horizon": 0.2,
          "max_episode_steps": 13}),
    (MTG, {"reserve": True, "smooth_fv": True, "task_range": (-1.2, 1.2), "horizon": 0.2}),
    (MTG, {"activation_dynamics": True, "preset": "III", "horizon": 0.12}),
], ids=["td", "td-goal-noise-truncated", "mtg-reserve-goal", "mtg-activation-dynamics"])
def test_same_episodes_as_single_envs(env_id, kwargs):
    n = 3
    venv = gym.make_vec(env_id, num_envs=n, **kwargs)
    envs = [_single(env_id, **kwargs) for _ in range(n)]
    obs, info = venv.reset(seed=7)
    for i, env in enumerate(envs):
        o, inf = env.reset(seed=7 + i)
        np.testing.assert_array_equal(obs[i], o)
        assert {k: v[i] for k, v in info["task"].items()} == inf["task"]
    rng = np.random.default_rng(0)
    space = venv.single_action_space
    ends = 0
    for _ in range(45):
        a = rng.uniform(space.low, space.high, (n,) + space.shape).astype(np.float32)
        obs, reward, terminated, truncated, info = venv.step(a)
        for i, env in enumerate(envs):
            o, r, te, tr, inf = env.step(a[i])
            assert (terminated[i], truncated[i]) == (te, tr)
            assert reward[i] == pytest.approx(r, rel=1e-12, abs=1e-13)
            for key, value in inf.items():
                got = info["final_info"][i][key] if te or tr else info[key][i]
                np.testing.assert_allclose(got, value, rtol=1e-12, atol=1e-13, err_msg=key)
            if te or tr:
                ends += 1
                assert info["_final_obs"][i]
                np.testing.assert_array_equal(info["final_obs"][i], o)
                assert info["final_info"][i]["task"] == env.unwrapped.task
                o, inf = env.reset()
                assert {k: v[i] for k, v in info["task"].items()} == inf["task"]
            np.testing.assert_array_equal(obs[i], o)
    assert ends >= 2 * n  # autoreset exercised, twice per env
    venv.close()


def test_reset_options_apply_to_every_env_and_bad_use_is_refused():
    venv = gym.make_vec(TD, num_envs=2, task_range=(-1.0, 1.0))
    with pytest.raises(RuntimeError, match="before reset"):
        venv.step(np.zeros((2, 1)))
    obs, info = venv.reset(seed=0, options={"preset": "II"})
    np.testing.assert_allclose(info["task"]["q_fin"], np.radians(-70.0))
    with pytest.raises(ValueError, match="unknown reset option"):
        venv.reset(options={"goal": 1.0})
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((3, 1)))
    with pytest.raises(ValueError, match=r"envs \[1\] got NaN"):
        venv.step(np.array([[0.0], [np.nan]]))
    with pytest.raises(ValueError, match="2 seeds"):
        venv.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="plugin only"):
        gym.make_vec(MTG, num_envs=2, mtg_backend="numpy")
    with pytest.raises(ValueError, match="does not render"):
        gym.make_vec(TD, num_envs=2, render_mode="rgb_array")
    venv.close()


def test_thread_count_changes_nothing():
    runs = []
    for nthread in (1, 2):
        venv = gym.make_vec(MTG, num_envs=4, nthread=nthread, reserve=True,
                            task_range=(-1.2, 1.2))
        obs, _ = venv.reset(seed=3)
        rewards = []
        for k in range(30):
            a = np.full((4, 3), 0.3) * np.array([1.0, 0.5, 2.0]) * (k % 3)
            obs, r, *_ = venv.step(a)
            rewards.append(r)
        runs.append((obs, np.array(rewards)))
        venv.close()
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])


def test_sb3_on_the_batched_pendulum_equals_dummy_vec_env():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from mtg_envs.rl.vector import BatchVecEnv

    kwargs = {"task_range": (-1.0, 1.0), "horizon": 0.1}
    venv = BatchVecEnv(gym.make_vec(TD, num_envs=2, **kwargs), rescale=True)
    dummy = DummyVecEnv([lambda: gym.wrappers.RescaleAction(_single(TD, **kwargs), -1.0, 1.0)
                         for _ in range(2)])
    for v in (venv, dummy):
        v.seed(5)
    np.testing.assert_array_equal(venv.reset(), dummy.reset())
    rng = np.random.default_rng(1)
    for _ in range(25):
        a = rng.uniform(-1, 1, (2, 1)).astype(np.float32)
        obs, reward, done, infos = venv.step(a)
        obs_d, reward_d, done_d, infos_d = dummy.step(a)
        # RescaleAction maps in float32, BatchVecEnv in float64: float32's rounding apart
        np.testing.assert_allclose(obs, obs_d, rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(reward, reward_d, rtol=1e-5)
        np.testing.assert_array_equal(done, done_d)
        for i in np.flatnonzero(done):
            np.testing.assert_allclose(infos[i]["terminal_observation"],
                                       infos_d[i]["terminal_observation"], rtol=1e-6, atol=1e-6)
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=16, n_epochs=1, seed=0, device="cpu")
    model.learn(64)
    assert model.num_timesteps >= 64
