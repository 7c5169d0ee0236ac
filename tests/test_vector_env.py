"""The batched gait envs (mtg_envs.envs.gait_vector) against N single envs, and SB3 on them."""

import gymnasium as gym
import numpy as np
import pytest

import mtg_envs  # noqa: F401

pytestmark = pytest.mark.usefixtures("subject01")


def _single(env_id, **kwargs):
    backend = {"mtg_backend": "plugin"} if "MTG" in env_id else {"contact_backend": "plugin"}
    return gym.make(env_id, **backend, **kwargs)


@pytest.mark.parametrize("env_id, kwargs, scale", [
    ("mtg_envs/GaitTrackMTG-v1", {}, 1.0),
    ("mtg_envs/GaitTrackMTG-v1", {"initial_activation": "reference"}, 1.0),
    ("mtg_envs/GaitTrackTorque-v1", {"assist": True}, 0.3),
    ("mtg_envs/GaitTrackTorque-v1", {"reset_on_ground": True}, 0.3),
], ids=["mtg", "mtg-reference-activation", "torque-assist", "torque-on-ground"])
def test_same_episodes_as_single_envs(env_id, kwargs, scale):
    n, horizon = 3, 40
    venv = gym.make_vec(env_id, num_envs=n, max_episode_steps=horizon, **kwargs)
    envs = [_single(env_id, max_episode_steps=horizon, **kwargs) for _ in range(n)]
    obs, _ = venv.reset(seed=10)
    np.testing.assert_array_equal(obs, [e.reset(seed=10 + i)[0] for i, e in enumerate(envs)])
    rng = np.random.default_rng(0)
    space = venv.single_action_space
    ended = {"terminated": 0, "truncated": 0}
    for _ in range(90):
        a = (rng.uniform(space.low, space.high, (n,) + space.shape) * scale).astype(np.float32)
        obs, reward, terminated, truncated, info = venv.step(a)
        for i, env in enumerate(envs):
            o, r, te, tr, inf = env.step(a[i])
            assert (terminated[i], truncated[i]) == (te, tr)
            assert reward[i] == pytest.approx(r, abs=1e-12)
            assert info["reward_pose"][i] == pytest.approx(inf["reward_pose"], abs=1e-12)
            if te or tr:
                ended["terminated" if te else "truncated"] += 1
                assert info["_final_obs"][i]
                np.testing.assert_allclose(info["final_obs"][i], o, atol=1e-12)
                final = info["final_info"][i]
                assert final["termination"] == inf.get("termination")
                assert final["episode_statistics"]["tracking_rmse_deg"] == pytest.approx(
                    inf["tracking_rmse_deg"], abs=1e-9)
                o, _ = env.reset()
            np.testing.assert_allclose(obs[i], o, atol=1e-12)
    assert ended["terminated"] + ended["truncated"] >= n  # autoreset was exercised
    venv.close()


@pytest.mark.parametrize("env_id", ["mtg_envs/GaitTrackMTG-v1", "mtg_envs/PendulumMTG-v1"])
def test_a_diverged_simulation_ends_alone_as_in_the_single_env(env_id):
    """A NaN state in one simulation (MuJoCo resets it with a warning, so only the
    warning counters show it): it terminates (reward and its terms 0, its last finite
    observation, the reason in final_info) and resets; the others step on exactly as
    without it."""
    n = 3
    venvs = [gym.make_vec(env_id, num_envs=n) for _ in range(2)]
    zero = np.zeros((n,) + venvs[0].single_action_space.shape, dtype=np.float32)
    for venv in venvs:
        venv.reset(seed=3)
        before, *_ = venv.step(zero)
    venvs[1].unwrapped.batch.bind("qvel")[1, 0] = np.nan
    clean, broken = (venv.step(zero) for venv in venvs)
    obs, reward, terminated, truncated, info = broken
    assert terminated[1] and not truncated[1] and reward[1] == 0.0
    terms = [k for k in info if k.startswith(("reward_", "cost_"))]
    assert terms and all(info[k][1] == 0.0 for k in terms)
    assert info["final_info"][1]["termination"] == "non-finite state"
    np.testing.assert_array_equal(info["final_obs"][1], before[1])
    assert np.isfinite(obs).all()  # its first observation after the autoreset
    for i in (0, 2):
        assert not terminated[i] and reward[i] == clean[1][i]
        np.testing.assert_array_equal(obs[i], clean[0][i])
        assert all(info[k][i] == clean[4][k][i] for k in terms)
    for venv in venvs:
        venv.close()


def test_bad_use_is_refused():
    with pytest.raises(ValueError, match="plugins only"):
        gym.make_vec("mtg_envs/GaitTrackMTG-v1", num_envs=2, mtg_backend="native")
    venv = gym.make_vec("mtg_envs/GaitTrackMTG-v1", num_envs=2)
    with pytest.raises(RuntimeError, match="before reset"):
        venv.step(venv.action_space.sample())
    venv.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        venv.step(np.zeros((3, 14)))
    bad = np.full((2, 14), 0.5)
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match=r"envs \[1\]"):
        venv.step(bad)
    with pytest.raises(ValueError, match="2 seeds"):
        venv.reset(seed=[1, 2, 3])
    venv.close()


def test_seeding_is_deterministic():
    a = gym.make_vec("mtg_envs/GaitTrackMTG-v1", num_envs=2)
    b = gym.make_vec("mtg_envs/GaitTrackMTG-v1", num_envs=2, nthread=1)
    oa, ob = a.reset(seed=3)[0], b.reset(seed=3)[0]
    np.testing.assert_array_equal(oa, ob)
    assert not np.array_equal(oa[0], oa[1])
    u = np.full((2, 14), 0.4)
    for _ in range(5):
        np.testing.assert_array_equal(a.step(u)[0], b.step(u)[0])  # threads change nothing
    assert not np.array_equal(a.reset(seed=4)[0], oa)


def test_simulations_created_on_threads_are_alike():
    """The plugins' init runs on the batch's threads at once (their configuration once
    used strtok's shared state): 16 identical simulations stay identical."""
    for _ in range(3):
        venv = gym.make_vec("mtg_envs/GaitTrackMTG-v1", num_envs=16, nthread=4)
        obs, _ = venv.reset(seed=[5] * 16)
        u = np.full((16, 14), 0.3)
        for _ in range(10):
            obs = venv.step(u)[0]
        np.testing.assert_array_equal(obs, np.broadcast_to(obs[0], obs.shape))
        venv.close()


def test_sb3_trains_on_the_batched_env():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    from mtg_envs.rl.vector import BatchVecEnv

    venv = BatchVecEnv(gym.make_vec("mtg_envs/GaitTrackTorque-v1", num_envs=2,
                                    max_episode_steps=20))
    dummy = DummyVecEnv([lambda: _single("mtg_envs/GaitTrackTorque-v1", max_episode_steps=20)
                         for _ in range(2)])
    for v in (venv, dummy):
        v.seed(7)
    np.testing.assert_allclose(venv.reset(), dummy.reset(), atol=1e-12)
    a = np.zeros((2, 7), np.float32)
    for _ in range(25):
        obs, reward, done, infos = venv.step(a)
        obs_d, reward_d, done_d, infos_d = dummy.step(a)
        np.testing.assert_allclose(obs, obs_d, atol=1e-9)
        np.testing.assert_array_equal(done, done_d)
        for i in np.flatnonzero(done):
            np.testing.assert_allclose(infos[i]["terminal_observation"],
                                       infos_d[i]["terminal_observation"], atol=1e-9)
            assert infos[i]["TimeLimit.truncated"] == infos_d[i]["TimeLimit.truncated"]
    model = PPO("MlpPolicy", venv, n_steps=16, batch_size=16, n_epochs=1, seed=0, device="cpu")
    model.learn(64)
    assert model.num_timesteps >= 64
