"""Learning from the optimal control: DAgger with a model-based expert before RL.

A configuration's ``[imitation]`` table (``expert = "tvlqr"``) makes :func:`pretrain`
run before the algorithm learns: the expert is :class:`mtg_envs.control.CycleLQR` around
the periodic contact-tracking optimum of the env's cycle, which answers from any state
the policy visits. DAgger (Ross et al. 2011): iteration 0 plays the expert; iteration
``i`` plays, at each step, the expert's action with probability ``beta ** i`` and the
policy's otherwise, and every visited state is labelled with the expert's action; the
policy's action mean is fitted to all labels so far (mean squared error on the
normalised observations, the observation statistics updated from the visited states).
The observation statistics are frozen at the imitation's (the policy was fitted on them),
the policy's exploration noise is set to ``log_std`` before fine-tuning, and for
the first ``critic_warmup`` env steps of it only the value function learns (the actor's
parameters frozen, :func:`critic_warmup`): a fresh critic's advantages are noise, and
PPO's first updates on them can undo the imitation (docs: rl).

Keys: ``iterations`` (4), ``steps`` (env steps per iteration, 20000), ``beta`` (0.5),
``epochs`` (20), ``batch_size`` (256), ``learning_rate`` (1e-3), ``log_std`` (-2.0),
``critic_warmup`` (env steps, 0: none).
The imitation's env steps count as training steps (the learning curve's x axis starts
after them) and its wall time, expert calls included, as the run's.
"""

from __future__ import annotations

import time

import numpy as np

DEFAULTS = {"expert": "tvlqr", "iterations": 4, "steps": 20_000, "beta": 0.5, "epochs": 20,
            "batch_size": 256, "learning_rate": 1e-3, "log_std": -2.0, "critic_warmup": 0}


def check(table: dict, where: str) -> None:
    """Raise ``ValueError`` naming a bad key or value of an ``[imitation]`` table."""
    unknown = set(table) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"{where}: [imitation] keys are {sorted(DEFAULTS)}, got "
                         f"{sorted(unknown)}")
    if table.get("expert", "tvlqr") != "tvlqr":
        raise ValueError(f"{where}: [imitation] expert must be \"tvlqr\"")
    for key in ("iterations", "steps", "epochs", "batch_size", "critic_warmup"):
        v = table.get(key, DEFAULTS[key])
        low = 0 if key == "critic_warmup" else 1
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise ValueError(f"{where}: [imitation] {key} must be a "
                             f"{'non-negative' if low == 0 else 'positive'} integer, got {v!r}")
    beta = table.get("beta", DEFAULTS["beta"])
    if not (isinstance(beta, (int, float)) and 0 <= beta <= 1):
        raise ValueError(f"{where}: [imitation] beta must be in [0, 1], got {beta!r}")


def _to_agent(env, base):
    """The map from the base env's action units to the agent's (linear: identity or
    RescaleAction); a residual or reciprocal wrapper has no such map."""
    lo_b, hi_b = base.action_space.low.astype(float), base.action_space.high.astype(float)
    lo_a, hi_a = env.action_space.low.astype(float), env.action_space.high.astype(float)
    return lambda u: lo_a + (u - lo_b) / (hi_b - lo_b) * (hi_a - lo_a)


def pretrain(model, venv, config, seed: int, log=print) -> dict:
    """DAgger on ``model``'s policy (see the module doc); returns the statistics."""
    import torch

    from ..control import CycleLQR
    from .envs import make_single_env

    opts = {**DEFAULTS, **config.imitation}
    if config.warm_start or config.action_wrapper:
        raise ValueError(f"{config.name}: [imitation] needs the env's own actions (no "
                         "[warm_start] residual, no action_wrapper)")
    t0 = time.perf_counter()
    env = make_single_env(config)
    base = env.unwrapped
    env.reset(seed=seed)
    expert = CycleLQR.from_ocp(env)
    to_agent = _to_agent(env, base)
    log(f"[{config.name} seed {seed}] imitation: expert built in "
        f"{time.perf_counter() - t0:.1f} s (OCP {expert.result.mean_q_rmse_deg:.2f} deg)")
    rng = np.random.default_rng(seed)
    policy = model.policy
    params = (list(policy.features_extractor.parameters())
              + list(policy.mlp_extractor.policy_net.parameters())
              + list(policy.action_net.parameters()))
    optim = torch.optim.Adam(params, lr=opts["learning_rate"])
    obs_all, act_all = [], []
    steps, episodes, episode_seed = 0, 0, seed
    stats = {"iterations": []}
    for it in range(opts["iterations"]):
        beta = opts["beta"] ** it
        obs, _ = env.reset(seed=episode_seed)
        episode_seed += 1
        for _ in range(opts["steps"]):
            u_exp = expert()
            if rng.random() < beta:
                action = to_agent(u_exp)
            else:
                nobs = venv.normalize_obs(obs) if hasattr(venv, "normalize_obs") else obs
                action = model.predict(nobs, deterministic=True)[0]
            obs_all.append(obs)
            act_all.append(to_agent(u_exp))
            obs, _, terminated, truncated, _ = env.step(action)
            steps += 1
            if terminated or truncated:
                episodes += 1
                obs, _ = env.reset(seed=episode_seed)
                episode_seed += 1
        X = np.array(obs_all)
        Y = np.clip(np.array(act_all, dtype=np.float32), env.action_space.low,
                    env.action_space.high)
        if hasattr(venv, "obs_rms"):
            venv.obs_rms.update(X[-opts["steps"]:])
        Xn = venv.normalize_obs(X) if hasattr(venv, "normalize_obs") else X
        loss = _fit(policy, optim, Xn, Y, opts["epochs"], opts["batch_size"], rng)
        stats["iterations"].append({"beta": beta, "samples": len(X), "loss": loss,
                                    "episodes_ended": episodes})
        log(f"[{config.name} seed {seed}] imitation {it + 1}/{opts['iterations']}: beta "
            f"{beta:.3g}, {len(X)} labelled states, action MSE {loss:.4g}")
        episodes = 0
    with torch.no_grad():
        policy.log_std.fill_(float(opts["log_std"]))
    if hasattr(venv, "obs_rms"):  # the policy was fitted on these statistics: keep them
        freeze_observation_statistics(venv)
    env.close()
    stats.update({"steps": steps, "wall_s": time.perf_counter() - t0,
                  "expert": {k: float(v) for k, v in expert.stats.items()}})
    return stats


def freeze_observation_statistics(venv) -> None:
    """Stop ``venv`` (a VecNormalize) from updating its observation statistics; the
    reward statistics still update. The imitated policy was fitted on observations
    normalised with these statistics: PPO's rollouts moving them would shift its inputs,
    and an imitated policy that walked fell within a critic warm-up with its actor frozen
    (docs: rl). A run resumed from a
    checkpoint keeps them frozen (the saved statistics carry it)."""
    venv.obs_rms.update = _keep_statistics


def _keep_statistics(batch) -> None:
    """``RunningMeanStd.update`` of frozen statistics (module level: it pickles)."""


def _actor_parameters(policy):
    return (list(policy.mlp_extractor.policy_net.parameters())
            + list(policy.action_net.parameters()) + [policy.log_std])


def critic_warmup(model, config, start_steps: int):
    """Freeze the actor now; a callback that unfreezes it once ``critic_warmup`` env steps
    after ``start_steps`` have passed (None without a warm-up). Frozen parameters get no
    gradient, so PPO's updates change only the value function meanwhile."""
    from stable_baselines3.common.callbacks import BaseCallback

    steps = int({**DEFAULTS, **config.imitation}["critic_warmup"])
    if steps <= 0:
        return None
    actor = _actor_parameters(model.policy)
    for p in actor:
        p.requires_grad_(False)

    class Unfreeze(BaseCallback):
        def _on_step(self) -> bool:
            if actor[0].requires_grad is False and self.num_timesteps >= start_steps + steps:
                for p in actor:
                    p.requires_grad_(True)
                print(f"[{config.name}] critic warm-up over at {self.num_timesteps} steps: "
                      "the actor learns again", flush=True)
            return True

    return Unfreeze()


def _fit(policy, optim, X, Y, epochs, batch_size, rng) -> float:
    """Fit the policy's action mean to ``Y`` on normalised observations ``X``."""
    import torch

    Xt = torch.as_tensor(X, dtype=torch.float32)
    Yt = torch.as_tensor(Y, dtype=torch.float32)
    n = len(Xt)
    policy.set_training_mode(True)
    for _ in range(epochs):
        order = torch.as_tensor(rng.permutation(n))
        for k in range(0, n, batch_size):
            idx = order[k:k + batch_size]
            latent = policy.mlp_extractor.forward_actor(policy.extract_features(
                Xt[idx], policy.pi_features_extractor))
            loss = torch.mean((policy.action_net(latent) - Yt[idx]) ** 2)
            optim.zero_grad()
            loss.backward()
            optim.step()
    policy.set_training_mode(False)
    with torch.no_grad():
        latent = policy.mlp_extractor.forward_actor(policy.extract_features(
            Xt, policy.pi_features_extractor))
        return float(torch.mean((policy.action_net(latent) - Yt) ** 2))
