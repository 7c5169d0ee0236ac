"""A simple model-based controller for the pendulum tasks, and the demonstration job.

The controller follows a minimum-jerk path from ``q_ini`` to ``q_fin`` over the
horizon with computed-torque feedback (gravity compensation + PD). For the MTG model
the wanted torque is turned into activations by dividing by the MTG's capacity on the
current state (its torque at full activation, from the same MTG equations).
It is a reference point for learned policies, not an optimum (see the OCP baseline).
"""

from __future__ import annotations

import json
import math
import os
import time

import gymnasium as gym
import numpy as np

from ..mtg import activations_for


def min_jerk(q0, q1, t, T):
    """Minimum-jerk position, velocity, acceleration from q0 (t=0) to q1 (t=T)."""
    s = min(max(t / T, 0.0), 1.0)
    d = q1 - q0
    pos = q0 + d * (10 * s**3 - 15 * s**4 + 6 * s**5)
    vel = d * (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    acc = d * (60 * s - 180 * s**2 + 120 * s**3) / T**2
    return pos, vel, acc


class PendulumController:
    """Computed-torque tracking of a minimum-jerk path, for either pendulum env."""

    def __init__(self, env: gym.Env, kp: float = 60.0, kd: float = 12.0):
        self.env = env.unwrapped
        self.kp, self.kd = kp, kd
        m = self.env.model
        length = float(np.linalg.norm(m.body_ipos[1]))  # pivot to bob, from the MJCF
        self.inertia = float(m.body_mass[1] * length**2)
        self.mgl = float(m.body_mass[1] * -m.opt.gravity[2] * length)

    def desired_torque(self, obs) -> float:
        q, qdot, q_fin, time_left = obs[:4]
        task = self.env.task
        t = task["horizon"] - time_left
        pos, vel, acc = min_jerk(task["q_ini"], q_fin, t, task["horizon"])
        return self.inertia * (acc + self.kp * (pos - q) + self.kd * (vel - qdot)) \
            + self.mgl * math.sin(q)

    def __call__(self, obs) -> np.ndarray:
        tau = self.desired_torque(obs)
        space = self.env.action_space
        if self.env.actuation is None:
            return np.clip(np.float32([tau]), space.low, space.high)
        # MTG: the wanted torque over the MTG's capacity on the current state
        a = np.zeros(space.shape, dtype=np.float32)
        a[:2] = activations_for(obs[:1], obs[1:2], [tau], self.env.actuation.params)
        return a


def rollout(env: gym.Env, policy, seed: int = 0, options=None):
    """Run one episode; return total reward, summed info costs and the final state."""
    obs, _ = env.reset(seed=seed, options=options)
    total, costs, steps = 0.0, {}, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += reward
        steps += 1
        for k, v in info.items():
            if k.startswith("cost_"):
                costs[k] = costs.get(k, 0.0) + float(v)
        if terminated or truncated:
            return {"return": total, "steps": steps, "q_final": float(obs[0]),
                    "qdot_final": float(obs[1]), **costs}


def run_demo(out_dir: str = "out/demo", presets=("I", "II", "III", "IV"), gait=True) -> dict:
    """The demonstration job.

    1. Both pendulum envs through the thesis' simulations (computed-torque control),
       costs printed, the final frame of each saved with the simulation, time and angle.
    2. With ``gait``: the planar HAT model's inverse dynamics on subject01 against
       OpenSim's (:func:`mtg_envs.jobs.gait_report.run_gait_id`), fetching the data into the
       cache first if ``MTG_ENVS_DATA`` is not set and they are not there yet.
    """
    os.makedirs(out_dir, exist_ok=True)
    results = {}
    for env_id in ("mtg_envs/PendulumTorque-v1", "mtg_envs/PendulumMTG-v1"):
        env = gym.make(env_id, render_mode="rgb_array")
        policy = PendulumController(env)
        for name in presets:
            t0 = time.perf_counter()
            res = rollout(env, policy, options={"preset": name})
            res["wall_s"] = time.perf_counter() - t0
            task = env.unwrapped.task
            print(f"{env_id:28s} sim {name:3s} {math.degrees(task['q_ini']):+6.1f} -> "
                  f"{math.degrees(task['q_fin']):+6.1f} deg: return {res['return']:9.4f}, "
                  f"final q {math.degrees(res['q_final']):+7.2f} deg, "
                  f"qdot {res['qdot_final']:+.3f} rad/s, "
                  + ", ".join(f"{k} {v:.4f}" for k, v in res.items() if k.startswith("cost_")),
                  flush=True)
            results[f"{env_id.split('/')[1]}/{name}"] = res
            short = env_id.split("/")[1]
            path = os.path.join(out_dir, f"{short}_sim-{name}.png")
            if _save_png(path, env.render(),
                         f"{short}, simulation {name} ({math.degrees(task['q_ini']):+.0f} -> "
                         f"{math.degrees(task['q_fin']):+.0f} deg): final frame, "
                         f"t = {env.unwrapped.data.time:.2f} s, "
                         f"q = {math.degrees(res['q_final']):+.2f} deg"):
                print(f"saved {path}", flush=True)
        env.close()
    with open(os.path.join(out_dir, "demo.json"), "w") as f:
        json.dump(results, f, indent=2)
    if gait:
        from ..data import ENV_VAR, DataNotFoundError, data_path, fetch
        from .gait_report import run_gait_id

        try:
            data_path("subject01.osim")
        except DataNotFoundError:
            if os.environ.get(ENV_VAR):
                raise
            print("subject01 data not in the cache: fetching them", flush=True)
            fetch()
        results["gait_id"] = run_gait_id(out_dir)
    return results


def _save_png(path, frame, title):
    """Save the frame with its title (the figure, closed); False (and a note) without
    matplotlib."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print(f"note: {os.path.basename(path)} skipped: matplotlib is not installed "
              "(pip install matplotlib, or the `plot` extra)", flush=True)
        return False
    import textwrap

    h, w = frame.shape[:2]
    # wrapped to the frame's width (8 pt is 5-6 px per character at 100 dpi), with
    # room above the frame for every line: a long title was clipped on both sides
    lines = textwrap.wrap(title, width=max(20, int(w / 6.8)))
    top = 14 * len(lines) + 10  # px
    fig = plt.figure(figsize=(w / 100, (h + top) / 100), dpi=100)
    ax = fig.add_axes((0, 0, 1, h / (h + top)))
    ax.imshow(frame)
    ax.axis("off")
    fig.text(0.5, 1 - 4 / (h + top), "\n".join(lines), fontsize=8, ha="center", va="top")
    fig.savefig(path)
    plt.close(fig)
    return fig
