"""Videos of the environments: a gait env's reference motion, and a policy's rollout.

``mtg-envs render`` writes animated GIFs (imageio, which Gymnasium's MuJoCo extra brings;
MP4 as well if ``imageio-ffmpeg`` is installed and the name ends in ``.mp4``) that play
in real time: a GIF's frame delay is a whole number of 10 ms, so every ``stride``-th env
step is drawn with ``stride`` the smallest whose duration is such a multiple of at
least 20 ms (gait envs, 8 ms steps: every 5th, 40 ms; pendulum, 10 ms: every 2nd).

* ``reference``: the reference gait cycle played through the model kinematically
  (qpos set frame by frame, no dynamics), as the environment sees it;
* ``rollout``: an episode under a policy: ``zero`` (no action), ``random`` (seeded
  uniform actions) or a run / policy folder of ``mtg-envs train`` (its configuration's
  environment, wrappers and normalisation; ``env_id`` is then the folder's).
"""

from __future__ import annotations

import math
import os

import gymnasium as gym
import mujoco
import numpy as np


def frame_stride(dt: float) -> int:
    """Env steps per drawn frame so that a frame lasts a multiple of 10 ms (>= 20 ms)."""
    for k in range(1, 101):
        ms = k * dt * 1000.0
        if ms >= 20.0 - 1e-9 and abs(ms / 10.0 - round(ms / 10.0)) < 1e-6:
            return k
    return max(1, math.ceil(0.02 / dt))


def _writer(path, frame_s):
    import imageio.v2 as imageio

    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    if path.endswith(".gif"):  # the Pillow writer takes the frame duration in ms
        return imageio.get_writer(path, mode="I", duration=1000.0 * frame_s, loop=0)
    return imageio.get_writer(path, fps=1.0 / frame_s)


def render_reference(path, env_id="mtg_envs/GaitTrackTorque-v1", cycles=1, width=480,
                     height=360, **env_kwargs) -> int:
    """Play the env's reference through its model; return the number of frames written."""
    env = gym.make(env_id, render_mode="rgb_array", width=width, height=height, **env_kwargs)
    base = env.unwrapped
    if not hasattr(base, "ref"):
        env.close()
        raise ValueError(f"{env_id} has no reference motion (a gait env has)")
    env.reset(seed=0, options={"phase": 0.0})
    ref = base.ref
    stride = frame_stride(base.dt)
    n = 0
    with _writer(path, base.dt * stride) as out:
        for step in range(0, cycles * ref.n, stride):
            base.data.qpos[:] = ref.q_at(step)
            base.data.qvel[:] = 0.0
            mujoco.mj_forward(base.model, base.data)
            out.append_data(env.render())
            n += 1
    env.close()
    return n


def _policy_env(policy, env_id, width, height, env_kwargs):
    """``(env, choose)`` for a policy name or folder."""
    if policy in ("zero", "random"):
        env = gym.make(env_id, render_mode="rgb_array", width=width, height=height,
                       **env_kwargs)
        space = env.action_space
        if policy == "zero":
            act = np.clip(np.zeros(space.shape), space.low, space.high).astype(np.float32)
            return env, lambda obs: act
        return env, lambda obs: space.sample()
    from ..rl.envs import make_feedforward, make_single_env
    from ..rl.evaluation import Policy
    from ..rl.training import load_run

    config, model, normalizer, _ = load_run(policy)
    config = config.replace(eval_env_kwargs={**config.eval_env_kwargs, **env_kwargs,
                                             "width": width, "height": height})
    env = make_single_env(config, evaluation=True, feedforward=make_feedforward(config),
                          render_mode="rgb_array")
    return env, Policy(model, normalizer)


def render_rollout(path, env_id="mtg_envs/GaitTrackTorque-v1", policy="zero", steps=250,
                   seed=0, width=480, height=360, **env_kwargs) -> dict:
    """Record one episode (at most ``steps`` env steps); return its length and return."""
    env, choose = _policy_env(policy, env_id, width, height, env_kwargs)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    stride = frame_stride(env.unwrapped.dt)
    total, length = 0.0, 0
    with _writer(path, env.unwrapped.dt * stride) as out:
        for k in range(steps):
            obs, reward, terminated, truncated, _ = env.step(choose(obs))
            total += float(reward)
            length += 1
            if k % stride == 0:
                out.append_data(env.render())
            if terminated or truncated:
                break
    env.close()
    return {"steps": length, "return": total, "env_id": env.spec.id if env.spec else env_id}
