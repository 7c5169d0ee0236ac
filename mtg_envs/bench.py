"""Environment throughput benchmark: steps per second, as ratios measured in one run.

Each environment is stepped with uniformly random actions (seeded) for a fixed wall
time after a warm-up; episodes are reset as they end. Figures are env steps per second
of wall time in this process; ratios are against Gymnasium's InvertedPendulum-v5
measured in the same run, so they carry across machines better than absolute rates.
"""

from __future__ import annotations

import json
import time

import gymnasium as gym
import numpy as np

DEFAULT_IDS = ("InvertedPendulum-v5", "mtg_envs/PendulumTorque-v0", "mtg_envs/PendulumMTG-v0")


def steps_per_second(env_id: str, seconds: float = 2.0, seed: int = 0, **kwargs) -> float:
    env = gym.make(env_id, **kwargs)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(1024)]
    env.reset(seed=seed)

    def run(duration):
        n, t0 = 0, time.perf_counter()
        while True:
            for a in actions:
                _, _, terminated, truncated, _ = env.step(a)
                if terminated or truncated:
                    env.reset()
            n += len(actions)
            elapsed = time.perf_counter() - t0
            if elapsed >= duration:
                return n / elapsed

    run(0.2)  # warm-up
    rate = run(seconds)
    env.close()
    return rate


def run_benchmark(env_ids=DEFAULT_IDS, seconds: float = 2.0, reference: str = "InvertedPendulum-v5"):
    import mtg_envs  # noqa: F401  (registers the environments)

    rates = {}
    for env_id in env_ids:
        rates[env_id] = steps_per_second(env_id, seconds)
    ref = rates.get(reference)
    print(f"{'environment':32s} {'steps/s':>10s} {'ratio to ' + reference:>32s}")
    for env_id, rate in rates.items():
        ratio = f"{rate / ref:.3f}" if ref else "-"
        print(f"{env_id:32s} {rate:10.0f} {ratio:>32s}")
    print(json.dumps({"steps_per_second": rates, "reference": reference,
                      "ratios": {k: v / ref for k, v in rates.items()} if ref else {}}))
    return rates
