"""Environment throughput benchmark: steps per second, as ratios measured in one run.

Each environment is stepped with seeded uniform random actions for a fixed wall time
after a warm-up, resetting when an episode ends (as a training loop would). Figures
are env steps per second of wall time in this process. Ratios are against Gymnasium's
Walker2d-v5 (a planar walker with the same physics timestep, 0.002 s, and
``frame_skip`` 4 as the gait envs) measured in the same run, and against the raw
``mj_step`` rate of hat2d.xml divided by ``frame_skip`` (the ceiling of any env on that
model). Where a single env's step goes is split into MuJoCo's share (``mj_step``,
``mj_rnePostConstraint``) and the rest (the env's Python). The MTG cost is profiled
separately: one MTG evaluation, numpy and native.
The vector envs (``gym.make_vec``, one mujoco.batch.Batch) are timed against Gymnasium's
``SyncVectorEnv`` of as many Walker2d-v5 (the pendulum's against its own SyncVectorEnv), and PPO's training throughput with the batched
env against the DummyVecEnv of single envs (with the share of rollout collection).
"""

from __future__ import annotations

import contextlib
import json
import time

import gymnasium as gym
import mujoco
import numpy as np

REFERENCE = "Walker2d-v5"
#: Envs timed one by one (plus the Python-backend variants of the MTG and contact envs).
ENV_IDS = ("Walker2d-v5", "InvertedPendulum-v5", "mtg_envs/PendulumTorque-v1",
           "mtg_envs/PendulumMTG-v1", "mtg_envs/GaitTrackTorque-v1", "mtg_envs/GaitTrackMTG-v1")


def _timed(fn, seconds):
    fn(50)  # warm-up
    n, t0 = 0, time.perf_counter()
    while True:
        fn(256)
        n += 256
        elapsed = time.perf_counter() - t0
        if elapsed >= seconds:
            return n / elapsed


def steps_per_second(env_id: str, seconds: float = 2.0, seed: int = 0, **kwargs) -> float:
    env = gym.make(env_id, **kwargs)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(1024)]
    env.reset(seed=seed)
    k = [0]

    def run(n):
        for _ in range(n):
            _, _, terminated, truncated, _ = env.step(actions[k[0] % 1024])
            k[0] += 1
            if terminated or truncated:
                env.reset()

    rate = _timed(run, seconds)
    env.close()
    return rate


@contextlib.contextmanager
def _mujoco_timer():
    """Sum the seconds spent in MuJoCo's stepping (``mj_step``, ``mj_rnePostConstraint``,
    :meth:`mujoco.batch.Batch.step`) while inside; yields a one-element list."""
    from mujoco.batch import Batch

    inside = [0.0]
    patched = [(mujoco, name) for name in ("mj_step", "mj_rnePostConstraint")] + [
        (Batch, "step")]
    originals = [getattr(owner, name) for owner, name in patched]

    def timed(fn):
        def call(*args, **kwargs):
            t = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                inside[0] += time.perf_counter() - t
        return call

    try:
        for (owner, name), fn in zip(patched, originals):
            setattr(owner, name, timed(fn))
        yield inside
    finally:
        for (owner, name), fn in zip(patched, originals):
            setattr(owner, name, fn)


def time_split(env_id: str, steps: int = 3000, seed: int = 0, num_envs: int = 0,
               **kwargs) -> dict:
    """Microseconds per env step (per vector step with ``num_envs``), in all and inside
    MuJoCo's stepping (:func:`_mujoco_timer`), with random actions and resets as
    :func:`steps_per_second`: what a step's Python costs beside its physics."""
    if num_envs:
        env = gym.make_vec(env_id, num_envs=num_envs, **kwargs)
    else:
        env = gym.make(env_id, **kwargs)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(1024)]
    env.reset(seed=seed)
    try:
        with _mujoco_timer() as inside:
            for k in range(steps + 50):
                if k == 50:  # after a warm-up
                    inside[0], t0 = 0.0, time.perf_counter()
                _, _, terminated, truncated, _ = env.step(actions[k % 1024])
                if not num_envs and (terminated or truncated):
                    env.reset()
            total = time.perf_counter() - t0
    finally:
        env.close()
    return {"step_us": 1e6 * total / steps, "mujoco_us": 1e6 * inside[0] / steps}


def raw_mj_step_rate(xml="hat2d.xml", seconds=2.0, seed=0) -> float:
    """mj_step calls per second of a model standing on the floor with random controls."""
    from ..assets_path import asset_path

    m = mujoco.MjModel.from_xml_path(asset_path(xml))
    d = mujoco.MjData(m)
    rng = np.random.default_rng(seed)
    mujoco.mj_resetData(m, d)
    d.qpos[m.joint("pelvis_ty").qposadr] = 0.95
    d.ctrl[:] = rng.uniform(-0.1, 0.1, m.nu) * m.actuator_ctrlrange[:, 1]

    def run(n):
        for _ in range(n):
            mujoco.mj_step(m, d)

    return _timed(run, seconds)


def mtg_call_seconds(backend: str, repeats: int = 20000) -> float:
    """Seconds per MTGActuation.apply on hat2d_mtg.xml (14 MTGs, activation dynamics)."""
    from ..actuation import MTGActuation
    from ..assets_path import asset_path
    from ..mtg import HAT2D

    m = mujoco.MjModel.from_xml_path(asset_path("hat2d_mtg.xml"))
    d = mujoco.MjData(m)
    act = MTGActuation(m, HAT2D, activation_dynamics=True, backend=backend)
    act.bind(d)
    act.set_excitation(np.full(14, 0.3))
    t0 = time.perf_counter()
    for _ in range(repeats):
        act.apply()
    return (time.perf_counter() - t0) / repeats


def run_benchmark(env_ids=ENV_IDS, seconds: float = 2.0, rounds: int = 2,
                  progress=True, vector_envs: int = 16, ppo_steps: int = 16384) -> dict:
    """Measure every env ``rounds`` times, interleaved, and keep each one's best rate.

    Interleaving and taking the best of the rounds keeps a passing load on the machine
    from favouring whichever env happened to run at a quiet moment.
    """
    import mtg_envs  # noqa: F401  (registers the environments)

    # the envs as made (MTGs and the smooth contact in the MuJoCo plugins where they
    # build), and the Python backends beside them
    cases = [(env_id, env_id, {}) for env_id in env_ids]
    for env_id in ("mtg_envs/PendulumMTG-v1", "mtg_envs/GaitTrackMTG-v1"):
        if env_id in env_ids:
            cases.append((f"{env_id} (Python MTG, compiled)", env_id, {"mtg_backend": "native"}))
    if "mtg_envs/GaitTrackMTG-v1" in env_ids:
        cases.append(("mtg_envs/GaitTrackMTG-v1 (numpy MTG)", "mtg_envs/GaitTrackMTG-v1",
                      {"mtg_backend": "numpy"}))
    if "mtg_envs/GaitTrackTorque-v1" in env_ids:
        cases.append(("mtg_envs/GaitTrackTorque-v1 (Python contact)",
                      "mtg_envs/GaitTrackTorque-v1", {"contact_backend": "python"}))
    rates = {}
    for r in range(rounds):
        for label, env_id, kwargs in cases:
            rate = steps_per_second(env_id, seconds, **kwargs)
            rates[label] = max(rates.get(label, 0.0), rate)
            if progress:
                print(f"  round {r + 1}/{rounds} {label}: {rate:.0f} steps/s", flush=True)
    vector, vector_refs = {}, {}  # label -> steps/s; label -> the row it is compared with
    if vector_envs:
        sync = {"vectorization_mode": "sync"}
        walker = f"{REFERENCE} x{vector_envs} sync"
        pendulum = f"mtg_envs/PendulumMTG-v1 x{vector_envs} sync"
        vcases = [(walker, REFERENCE, sync, walker),
                  (f"mtg_envs/GaitTrackMTG-v1 x{vector_envs} batch", "mtg_envs/GaitTrackMTG-v1",
                   {}, walker),
                  (f"mtg_envs/GaitTrackTorque-v1 x{vector_envs} batch",
                   "mtg_envs/GaitTrackTorque-v1", {}, walker),
                  # the pendulum's batch against its own SyncVectorEnv of single envs
                  (pendulum, "mtg_envs/PendulumMTG-v1", sync, pendulum),
                  (f"mtg_envs/PendulumMTG-v1 x{vector_envs} batch", "mtg_envs/PendulumMTG-v1", {},
                   pendulum)]
        vector_refs = {label: ref for label, _, _, ref in vcases}
        for r in range(rounds):
            for label, env_id, kwargs, _ in vcases:
                rate = vector_steps_per_second(env_id, vector_envs, seconds, **kwargs)
                vector[label] = max(vector.get(label, 0.0), rate)
                if progress:
                    print(f"  round {r + 1}/{rounds} {label}: {rate:.0f} steps/s", flush=True)
    ppo = {}
    if ppo_steps:
        for vec_env in ("dummy", "batch"):
            ppo[vec_env] = ppo_throughput("mtg_envs/GaitTrackMTG-v1", vec_env, vector_envs,
                                          ppo_steps)
            if progress:
                print(f"  PPO, GaitTrackMTG-v1 x{vector_envs}, {vec_env}: "
                      f"{ppo[vec_env]['steps_per_second']:.0f} steps/s", flush=True)
    split = {}  # where a single env's step goes: MuJoCo and the rest (Python)
    for env_id in (REFERENCE, "mtg_envs/GaitTrackTorque-v1", "mtg_envs/GaitTrackMTG-v1"):
        if env_id in env_ids:
            runs = [time_split(env_id, max(100, int(1500 * seconds))) for _ in range(rounds)]
            split[env_id] = min(runs, key=lambda r: r["step_us"])
    if vector_envs and "mtg_envs/GaitTrackMTG-v1" in env_ids:
        for env_id, kwargs in ((REFERENCE, {"vectorization_mode": "sync"}),
                               ("mtg_envs/GaitTrackMTG-v1", {})):
            runs = [time_split(env_id, max(20, int(200 * seconds)), num_envs=vector_envs,
                               **kwargs) for _ in range(rounds)]
            split[f"{env_id} x{vector_envs}"] = min(runs, key=lambda r: r["step_us"])
    raw = raw_mj_step_rate(seconds=seconds)
    mtg_us = {b: 1e6 * min(mtg_call_seconds(b) for _ in range(rounds))
              for b in ("numpy", "native")}
    ref = rates[REFERENCE]
    print(f"\nbest of {rounds} rounds of {seconds:g} s each")
    print(f"{'environment':40s} {'steps/s':>9s} {'/ ' + REFERENCE:>14s} {'/ raw':>7s}")
    for env_id, rate in rates.items():
        ratio_raw = f"{rate / (raw / 4):.2f}" if "GaitTrack" in env_id else ""
        print(f"{env_id:40s} {rate:9.0f} {rate / ref:14.3f} {ratio_raw:>7s}")
    print(f"{'raw mj_step, hat2d.xml (per physics step)':40s} {raw:9.0f}")
    if split:
        head = f"where a step goes (x{vector_envs}: a vector step)"
        print(f"\n{head:40s} {'us/step':>9s} {'MuJoCo':>7s} "
              f"{'rest':>7s}  MuJoCo alone would run at")
        for env_id, t in split.items():
            # against the reference's whole step in the same measurement
            batched = env_id.endswith(f" x{vector_envs}")
            n, against = ((vector_envs, f"{REFERENCE} x{vector_envs}") if batched
                          else (1, REFERENCE))
            alone = n * 1e6 / t["mujoco_us"]
            versus = (f", {alone * split[against]['step_us'] / (n * 1e6):.2f}x {against}"
                      if against in split else "")
            print(f"{env_id:40s} {t['step_us']:9.1f} {t['mujoco_us']:7.1f} "
                  f"{t['step_us'] - t['mujoco_us']:7.1f}  {alone:.0f} steps/s{versus}")
    vector_ratio = {k: v / vector[vector_refs[k]] for k, v in vector.items()}
    if vector:
        print(f"\n{'vector env (steps/s of all envs)':40s} {'steps/s':>9s} {'ratio':>7s}  to")
        for label, rate in vector.items():
            print(f"{label:40s} {rate:9.0f} {vector_ratio[label]:7.3f}  {vector_refs[label]}")
    for vec_env, p in ppo.items():
        print(f"PPO on GaitTrackMTG-v1 x{vector_envs}, {vec_env:5s}: {p['steps_per_second']:.0f} "
              f"steps/s, {100 * p['rollout_share']:.0f} % of the wall time collecting rollouts "
              f"(env steps and policy inference), the rest in gradient updates")
    print(f"MTG evaluation (14 MTGs + activation dynamics): numpy {mtg_us['numpy']:.1f} us, "
          f"native {mtg_us['native']:.1f} us per physics step; hat2d mj_step {1e6 / raw:.1f} us")
    figures = {"steps_per_second": rates, "reference": REFERENCE, "rounds": rounds,
               "seconds": seconds,
               "ratio_to_reference": {k: v / ref for k, v in rates.items()},
               "raw_mj_step_per_second_hat2d": raw,
               "ratio_to_raw_over_frame_skip": {k: v / (raw / 4) for k, v in rates.items()
                                                if "GaitTrack" in k},
               "mtg_call_us": mtg_us, "step_time_split_us": split,
               "vector_steps_per_second": vector,
               "vector_ratio_to_reference": vector_ratio, "vector_reference": vector_refs,
               "ppo": ppo}
    print(json.dumps(figures))
    return figures


def vector_steps_per_second(env_id: str, num_envs: int, seconds: float = 2.0, seed: int = 0,
                            **kwargs) -> float:
    """Env steps per second (all envs together) of ``gym.make_vec`` with random actions."""
    venv = gym.make_vec(env_id, num_envs=num_envs, **kwargs)
    venv.action_space.seed(seed)
    actions = [venv.action_space.sample() for _ in range(64)]
    venv.reset(seed=seed)
    k = [0]

    def run(n):  # n env steps of the vector env = n / num_envs calls
        for _ in range(max(n // num_envs, 1)):
            venv.step(actions[k[0] % 64])
            k[0] += 1

    rate = _timed(run, seconds)
    venv.close()
    return rate


def ppo_throughput(env_id: str, vec_env: str, n_envs: int = 16, timesteps: int = 16384,
                   seed: int = 0) -> dict:
    """PPO (gait-td-ppo's network and batch sizes per env) env steps per second of wall
    time, and the share of it spent collecting rollouts (env steps and policy inference)
    against the gradient updates. The networks stay on the CPU, as in the rows it is
    compared with: the bench measures the vector envs, not an accelerator."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    from ..rl.algorithms import algo_kwargs, policy_kwargs
    from ..rl.config import load_config
    from ..rl.envs import make_vec_env, normalize

    config = load_config("gait-td-ppo").replace(env_id=env_id, n_envs=n_envs,
                                                vec_env=vec_env, env_kwargs={})
    venv = normalize(make_vec_env(config, seed), config)
    times = {"rollout": 0.0}

    class Clock(BaseCallback):
        def _on_rollout_start(self):
            self.t0 = time.perf_counter()

        def _on_rollout_end(self):
            times["rollout"] += time.perf_counter() - self.t0

        def _on_step(self):
            return True

    n_steps = max(min(2048, timesteps) // n_envs, 8)  # rollouts of about 2048 steps
    kwargs = {**algo_kwargs(config.algo_kwargs), "n_steps": n_steps,
              "batch_size": min(config.algo_kwargs.get("batch_size", 64), n_steps * n_envs)}
    model = PPO(config.policy, venv, seed=seed, verbose=0, device="cpu",
                policy_kwargs=policy_kwargs(config.policy_kwargs), **kwargs)
    t0 = time.perf_counter()
    model.learn(timesteps, callback=Clock())
    wall = time.perf_counter() - t0
    venv.close()
    return {"steps_per_second": model.num_timesteps / wall,
            "rollout_share": times["rollout"] / wall, "timesteps": model.num_timesteps}
