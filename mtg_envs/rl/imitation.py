"""Learning from the optimal control: DAgger with a model-based expert before RL.

A configuration's ``[imitation]`` table makes :func:`pretrain` run before the algorithm
learns. The expert answers from any state the policy visits:

* ``expert = "tvlqr"`` (gait envs): :class:`mtg_envs.control.CycleLQR` around the
  periodic contact-tracking optimum of the env's cycle;
* ``expert = "ocp"`` (pendulum envs): :class:`mtg_envs.control.PendulumOCPExpert`, the
  fixed-horizon OCP re-solved from the visited state to the episode's goal.

With ``trajectories = n`` (``ocp`` only), behaviour cloning comes first: ``n`` episodes'
tasks drawn as the env draws them (seeded), each solved once, every step of each optimal
trajectory a label (:meth:`~mtg_envs.control.PendulumOCPExpert.demonstration`); with
``extra_trajectories = m`` too, ``m`` more whose start and goal angles are drawn uniformly
in ``extra_task_range`` (rad, inside the env's ``task_range``): more solutions where the
env's draws are rare and the evaluation's cost ratio most sensitive, e.g. small moves near
the bottom, whose optimum is 1-2 % of the median task's (the evaluation still draws as the
env draws); several such sets as lists, ``extra_trajectories = [m1, m2]`` and
``extra_task_range = [[lo1, hi1], [lo2, hi2]]``, one count per range (each set seeded
apart, the first as a single range's). DAgger
(Ross et al. 2011) follows: iteration ``i`` (counted from 1 after behaviour cloning, from
0 without it) plays, at each step, the expert's action with probability ``beta ** i``
and the policy's otherwise (the last ``policy_iterations`` play the policy alone, beta 0,
as Ross et al.'s DAgger ends: the states where the policy on its own fails get labels),
perturbed by Gaussian noise of std ``noise`` (agent units;
DART, Laskey et al. 2017: states beside the expert's path), and labels every visited
state with the expert's action; the policy's action mean is fitted to all labels so far
(mean squared error on the normalised observations, the observation statistics updated
from the labelled states; with ``action_weights``, one weight per agent action, the
squared error of each action weighted: the running cost's curvature in that action, so
that the fit is tightest where an error costs most, e.g. the pendulum's reserve torque,
whose normalised unit is 10 N m and costs 100 times an MTG activation's; with
``relative_cost`` (``ocp`` only), each label's squared error divided by its task's
fixed-horizon optimum ``J*``, floored at ``relative_cost_floor``, the weights normalised
to mean 1: the fit's loss then weighs an action error as the evaluation's cost ratio
does, where a task whose optimum is small, e.g. a small move near the bottom, turns the
same absolute excess into a larger ratio); with ``taper_steps = K`` (``ocp`` only), the
squared error of a label ``k`` env steps before the episode's end weighted ``min(1, k / K)``:
the fixed-horizon OCP's end constraint makes its feedback gains grow without bound as its
time runs out (a velocity error cancelled in the steps left): near the end, neighbouring
states (0.003-0.004 apart in the normalised observation) get actions 0.25-0.48 apart (rms,
2-5 steps left; 0.004 with 50 left), which a smooth policy cannot follow. In
pendulum-mtg-IV-dagger-r1, seed 1, the last 10 steps' labels (10 %) made 95 % of the fit's
squared error, and a refit without them fitted the others 14 times closer
(``baselines/imitation_label_check.py``; docs: rl). Labels are mapped into the agent's
action units through the env's wrappers (``RescaleAction``,
:class:`~mtg_envs.rl.envs.ReciprocalActivation`).
The observation statistics are frozen at the imitation's (the policy was fitted on them),
the policy's exploration noise is set to ``log_std`` before fine-tuning, and for
the first ``critic_warmup`` env steps of it only the value function learns (the actor's
parameters frozen, :func:`critic_warmup`): a fresh critic's advantages are noise, and
PPO's first updates on them can undo the imitation (docs: rl).

With ``bc_replay = k`` the labels stay after the imitation: after each of PPO's rollouts
the actor takes ``k`` minibatch steps of behaviour cloning on them (multiplied by
``bc_replay_decay`` per rollout; skipped while the critic warms up), besides PPO's own
update: PPO may move the policy only as far as the labels let it (the behaviour-cloning
term of Rajeswaran et al. 2018's DAPG, interleaved rather than added to PPO's loss).

Keys: ``expert`` ("tvlqr"), ``trajectories`` (0), ``iterations`` (4), ``policy_iterations``
(0), ``extra_trajectories`` (0, or a list), ``extra_task_range`` ([]: none; a pair, or a
list of pairs), ``steps`` (env steps per
iteration, 20000), ``beta`` (0.5), ``noise`` (0.0), ``epochs`` (20), ``batch_size``
(256), ``learning_rate`` (1e-3), ``log_std`` (-2.0), ``critic_warmup`` (env steps, 0: none),
``excitation_margin`` (``tvlqr`` on MTG envs with activation dynamics, 0.0: the
nominal's excitations in ``[m, 1 - m]``, :meth:`~mtg_envs.control.CycleLQR.from_ocp`),
``ocp_weights`` (``tvlqr``, []: the tracking OCP's own cost; else its weights, 4 for MTG
envs, 3 for torque-driven ones, :func:`~mtg_envs.rl.feedforward.tracking_ocp`),
``bc_replay`` (minibatches per rollout, 0: none), ``bc_replay_decay`` (1.0),
``action_weights`` ([]: all 1), ``relative_cost`` (false), ``relative_cost_floor`` (0.01, the
cost's units), ``taper_steps`` (env steps, 0: none), ``fit_schedule`` ("constant": each
fit's Adam steps at ``learning_rate``; "cosine": each fit's learning rate falls from
``learning_rate`` to 0 over its minibatch steps as half a cosine, Loshchilov & Hutter 2017
without restarts: a constant rate leaves the fit where its last minibatches' noise put it,
an error about the same in absolute terms on every task, which a small move's cost ratio
magnifies).
The imitation's env steps count as training steps (the learning curve's x axis starts
after them), and its wall time, every expert solve included, as the run's; the
demonstrations' OCP solves are no env steps and are reported apart (``stats``).
"""

from __future__ import annotations

import time

import numpy as np

DEFAULTS = {"expert": "tvlqr", "trajectories": 0, "extra_trajectories": 0,
            "extra_task_range": [], "iterations": 4, "policy_iterations": 0,
            "steps": 20_000,
            "beta": 0.5, "noise": 0.0, "epochs": 20, "batch_size": 256, "learning_rate": 1e-3,
            "log_std": -2.0, "critic_warmup": 0, "excitation_margin": 0.0,
            "bc_replay": 0, "bc_replay_decay": 1.0, "action_weights": [], "ocp_weights": [],
            "relative_cost": False, "relative_cost_floor": 0.01, "taper_steps": 0,
            "fit_schedule": "constant"}
#: How a fit's learning rate moves over its minibatch steps (``fit_schedule``).
FIT_SCHEDULES = ("constant", "cosine")
#: Experts by name, and the env family each serves.
EXPERTS = {"tvlqr": "gait", "ocp": "pendulum"}


def check(table: dict, where: str) -> None:
    """Raise ``ValueError`` naming a bad key or value of an ``[imitation]`` table."""
    unknown = set(table) - set(DEFAULTS)
    if unknown:
        raise ValueError(f"{where}: [imitation] keys are {sorted(DEFAULTS)}, got "
                         f"{sorted(unknown)}")
    expert = table.get("expert", "tvlqr")
    if expert not in EXPERTS:
        raise ValueError(f"{where}: [imitation] expert must be one of {sorted(EXPERTS)}, got "
                         f"{expert!r}")
    if table.get("trajectories", 0) and expert != "ocp":
        raise ValueError(f"{where}: [imitation] trajectories (behaviour cloning on OCP "
                         "solutions) needs expert = \"ocp\"")
    for key in ("trajectories", "iterations", "policy_iterations",
                "steps", "epochs", "batch_size", "critic_warmup", "bc_replay", "taper_steps"):
        v = table.get(key, DEFAULTS[key])
        low = 0 if key in ("critic_warmup", "trajectories",
                           "policy_iterations", "bc_replay", "taper_steps") else 1
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise ValueError(f"{where}: [imitation] {key} must be a "
                             f"{'non-negative' if low == 0 else 'positive'} integer, got {v!r}")
    if extra_sets(table, where) and not table.get("trajectories"):
        raise ValueError(f"{where}: [imitation] extra_trajectories add to behaviour "
                         "cloning's (trajectories)")
    beta = table.get("beta", DEFAULTS["beta"])
    if not (isinstance(beta, (int, float)) and 0 <= beta <= 1):
        raise ValueError(f"{where}: [imitation] beta must be in [0, 1], got {beta!r}")
    margin = table.get("excitation_margin", 0.0)
    if isinstance(margin, bool) or not (isinstance(margin, (int, float)) and 0 <= margin < 0.5):
        raise ValueError(f"{where}: [imitation] excitation_margin must be in [0, 0.5), got "
                         f"{margin!r}")
    if margin and expert != "tvlqr":
        raise ValueError(f"{where}: [imitation] excitation_margin is the TVLQR expert's")
    decay = table.get("bc_replay_decay", DEFAULTS["bc_replay_decay"])
    if isinstance(decay, bool) or not (isinstance(decay, (int, float)) and 0 < decay <= 1):
        raise ValueError(f"{where}: [imitation] bc_replay_decay must be in (0, 1], got "
                         f"{decay!r}")
    _check_weights(table, "action_weights", where, "positive", "one per agent action")
    _check_weights(table, "ocp_weights", where, "non-negative", "the tracking OCP's cost weights")
    if table.get("ocp_weights") and expert != "tvlqr":
        raise ValueError(f"{where}: [imitation] ocp_weights are the TVLQR expert's")
    if not isinstance(table.get("relative_cost", False), bool):
        raise ValueError(f"{where}: [imitation] relative_cost must be true or false, got "
                         f"{table['relative_cost']!r}")
    if table.get("relative_cost") and expert != "ocp":
        raise ValueError(f"{where}: [imitation] relative_cost needs expert = \"ocp\" (the "
                         "task's optimum divides each label's error)")
    if table.get("taper_steps") and expert != "ocp":
        raise ValueError(f"{where}: [imitation] taper_steps needs expert = \"ocp\" (the "
                         "fixed-horizon OCP's steps left weigh its labels)")
    floor = table.get("relative_cost_floor", DEFAULTS["relative_cost_floor"])
    if isinstance(floor, bool) or not (isinstance(floor, (int, float)) and np.isfinite(floor)
                                       and floor > 0):
        raise ValueError(f"{where}: [imitation] relative_cost_floor must be a positive "
                         f"number, got {floor!r}")
    schedule = table.get("fit_schedule", DEFAULTS["fit_schedule"])
    if schedule not in FIT_SCHEDULES:
        raise ValueError(f"{where}: [imitation] fit_schedule must be one of "
                         f"{list(FIT_SCHEDULES)}, got {schedule!r}")
    noise = table.get("noise", DEFAULTS["noise"])
    if isinstance(noise, bool) or not (isinstance(noise, (int, float)) and noise >= 0):
        raise ValueError(f"{where}: [imitation] noise must be a non-negative std, got "
                         f"{noise!r}")


def extra_sets(table: dict, where: str) -> list[tuple[int, tuple[float, float]]]:
    """``(count, (low, high))`` of each set of extra OCP solutions in ``table``
    (``extra_trajectories`` and ``extra_task_range``: an integer and a pair, or a list of
    each, one count per range); ``ValueError`` naming what is wrong."""
    from ..checks import interval

    counts, ranges = table.get("extra_trajectories", 0), table.get("extra_task_range", [])
    if bool(counts) != bool(ranges):
        raise ValueError(f"{where}: [imitation] extra_trajectories and extra_task_range go "
                         "together (how many more OCP solutions, and the angles' range)")
    if not counts:
        return []
    several = isinstance(counts, list)
    if several != (isinstance(ranges, list) and all(isinstance(r, (list, tuple))
                                                     for r in ranges)):
        raise ValueError(f"{where}: [imitation] extra_trajectories is a list where "
                         "extra_task_range is a list of ranges (one count per range), got "
                         f"{counts!r} and {ranges!r}")
    counts, ranges = (counts, ranges) if several else ([counts], [ranges])
    if len(counts) != len(ranges):
        raise ValueError(f"{where}: [imitation] extra_trajectories needs one count per "
                         f"extra_task_range, got {len(counts)} and {len(ranges)}")
    sets = []
    for n, r in zip(counts, ranges):
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ValueError(f"{where}: [imitation] extra_trajectories must be positive "
                             f"integers, got {n!r}")
        sets.append((n, interval(f"{where}: [imitation] extra_task_range", r)))
    return sets


def _check_weights(table: dict, key: str, where: str, sign: str, what: str) -> None:
    """``ValueError`` unless ``table[key]`` (if given) is a list of finite numbers, each
    positive or non-negative as ``sign`` says."""
    weights = table.get(key, [])
    low_ok = (lambda w: w > 0) if sign == "positive" else (lambda w: w >= 0)
    if not (isinstance(weights, list) and all(
            isinstance(w, (int, float)) and not isinstance(w, bool) and np.isfinite(w)
            and low_ok(w) for w in weights)):
        raise ValueError(f"{where}: [imitation] {key} must be a list of {sign} numbers "
                         f"({what}), got {weights!r}")


def agent_action_map(env):
    """The map from the base env's action units to the agent's, through ``env``'s
    wrappers (``RescaleAction``: linear; :class:`ReciprocalActivation`: the net command
    ``a_flexor - a_extensor`` per pair, exact where the pair does not co-contract; the
    others pass actions through). ``ValueError`` for a wrapper that changes actions in
    another way (a warm start's residual)."""
    import gymnasium as gym

    from .envs import ReciprocalActivation

    chain, e = [], env
    while isinstance(e, gym.Wrapper):
        chain.append(e)
        e = e.env
    maps = []
    for w in reversed(chain):  # innermost first
        if isinstance(w, gym.wrappers.RescaleAction):
            lo_b, hi_b = (np.asarray(v, float) for v in (w.env.action_space.low,
                                                          w.env.action_space.high))
            lo_a, hi_a = (np.asarray(v, float) for v in (w.action_space.low,
                                                          w.action_space.high))
            maps.append(lambda u, lo_b=lo_b, hi_b=hi_b, lo_a=lo_a, hi_a=hi_a:
                        lo_a + (u - lo_b) / (hi_b - lo_b) * (hi_a - lo_a))
        elif isinstance(w, ReciprocalActivation):
            maps.append(w.reverse_action)
        elif isinstance(w, gym.ActionWrapper):
            raise ValueError(f"imitation cannot map the expert's actions through "
                             f"{type(w).__name__}")

    def to_agent(u):
        u = np.asarray(u, float)
        for m in maps:
            u = m(u)
        return u
    return to_agent


def _make_expert(name, env, label, log, excitation_margin=0.0, ocp_weights=()):
    t0 = time.perf_counter()
    family = getattr(env.unwrapped, "task_family", None)
    if EXPERTS[name] != family:
        raise ValueError(f"{label}: [imitation] expert {name!r} serves {EXPERTS[name]} envs, "
                         f"not {family} envs")
    if name == "tvlqr":
        from ..control import CycleLQR

        expert = CycleLQR.from_ocp(env, excitation_margin=excitation_margin,
                                   ocp_weights=tuple(ocp_weights) or None)
        log(f"{label} imitation: expert built in {time.perf_counter() - t0:.1f} s (OCP "
            f"{expert.result.mean_q_rmse_deg:.2f} deg"
            + (f", excitation margin {excitation_margin:g}" if excitation_margin else "")
            + (f", cost weights {list(ocp_weights)}" if ocp_weights else "") + ")")
    else:
        from ..control import PendulumOCPExpert

        expert = PendulumOCPExpert(env)
    return expert


def _demonstrations(expert, env, n, seed, to_agent, label, log, task_range=None):
    """Observations, agent actions, the task's optimum and the env steps left (one per
    row) of ``n`` OCP solutions from the env's reset states (with ``task_range``, start
    and goal angles drawn uniformly in it, seeded by ``seed``)."""
    obs, act, cost, left = [], [], [], []
    t0 = time.perf_counter()
    draw = None if task_range is None else np.random.default_rng(seed)
    for k in range(n):
        options = None
        if draw is not None:
            q_ini, q_fin = draw.uniform(*task_range, 2)
            options = {"q_ini": float(q_ini), "q_fin": float(q_fin)}
        env.reset(seed=seed + k, options=options)
        expert.reset()
        o, a = expert.demonstration()
        obs.append(o)
        act.append(np.array([to_agent(u) for u in a]))
        cost.append(np.full(len(o), expert.last_cost))
        left.append(len(o) - np.arange(len(o)))
        if (k + 1) % max(1, n // 5) == 0:
            log(f"{label} behaviour cloning: {k + 1}/{n} OCP solutions "
                f"({time.perf_counter() - t0:.0f} s)")
    return (np.concatenate(obs), np.concatenate(act), np.concatenate(cost),
            np.concatenate(left))


def pretrain(model, venv, config, seed: int, log=print, labels: list | None = None) -> dict:
    """Behaviour cloning and DAgger on ``model``'s policy (see the module doc); returns
    the statistics. ``labels``: a list that receives ``(observations normalised as the
    policy sees them, actions, per-label weights or None)`` of every label, for
    :func:`bc_replay`."""
    import torch

    from .envs import make_single_env

    opts = {**DEFAULTS, **config.imitation}
    if config.warm_start:
        raise ValueError(f"{config.name}: [imitation] needs the env's own actions (no "
                         "[warm_start] residual)")
    label = f"[{config.name} seed {seed}]"
    t0 = time.perf_counter()
    env = make_single_env(config)
    base = env.unwrapped
    to_agent = agent_action_map(env)
    weights = action_weights(opts, env.action_space.shape[0], config.name)  # before the expert
    _check_ocp_weights(opts["ocp_weights"], env, config.name)
    env.reset(seed=seed)
    expert = _make_expert(opts["expert"], env, label, log, opts["excitation_margin"],
                          opts["ocp_weights"])
    rng = np.random.default_rng(seed)
    policy = model.policy
    optim = torch.optim.Adam(_mean_parameters(policy), lr=opts["learning_rate"])
    low, high = env.action_space.low, env.action_space.high
    # per label: observation, agent action, its task's optimum J*, env steps left (counted
    # where taper_steps needs them, else 0)
    obs_all, act_all, cost_all, left_all = [], [], [], []
    steps, episodes, episode_seed = 0, 0, seed
    stats = {"iterations": []}

    def fit(X_new, what):
        X = np.concatenate(obs_all)
        Y = np.clip(np.concatenate(act_all).astype(np.float32), low, high)
        if hasattr(venv, "obs_rms"):
            venv.obs_rms.update(X_new)
        Xn = venv.normalize_obs(X) if hasattr(venv, "normalize_obs") else X
        loss = _fit(policy, optim, Xn, Y, opts["epochs"], opts["batch_size"], rng, weights,
                    label_weights(), schedule=opts["fit_schedule"])
        spread = float(np.mean(Y.var(axis=0)))  # the MSE of predicting the mean label
        log(f"{label} imitation {what}: {len(X)} labelled states, action MSE {loss:.4g} "
            f"(labels' variance {spread:.4g})")
        return len(X), loss, spread

    def label_weights():
        return per_label_weights(opts, np.concatenate(cost_all), np.concatenate(left_all))

    first = 0
    if opts["trajectories"]:
        X, Y, J, K = _demonstrations(expert, env, opts["trajectories"], 10_000_000 + seed,
                                     to_agent, label, log)
        solutions = opts["trajectories"]
        for j, (n_extra, extra_range) in enumerate(extra_sets(opts, config.name)):
            _check_extra_range(extra_range, base, config.name)
            more = _demonstrations(expert, env, n_extra, 20_000_000 + 1_000_000 * j + seed,
                                   to_agent, label, log, extra_range)
            X, Y, J, K = (np.concatenate([a, b]) for a, b in zip((X, Y, J, K), more))
            solutions += n_extra
        obs_all.append(X)
        act_all.append(Y)
        cost_all.append(J)
        left_all.append(K)
        n, loss, spread = fit(X, f"behaviour cloning on {solutions} OCP solutions")
        stats["behaviour_cloning"] = {"solutions": solutions, "samples": n,
                                      "loss": loss, "label_variance": spread,
                                      "wall_s": time.perf_counter() - t0}
        first = 1
    total = opts["iterations"] + opts["policy_iterations"]
    for it in range(total):
        beta = opts["beta"] ** (it + first) if it < opts["iterations"] else 0.0
        obs, _ = env.reset(seed=episode_seed)
        _reset(expert)
        episode_seed += 1
        X_it, Y_it, J_it, K_it = [], [], [], []
        task_cost = None  # the episode's first answer is from its reset state
        for _ in range(opts["steps"]):
            u_exp = to_agent(expert())
            if task_cost is None:
                task_cost = getattr(expert, "last_cost", np.nan)
            if rng.random() < beta:
                action = u_exp
            else:
                nobs = venv.normalize_obs(obs) if hasattr(venv, "normalize_obs") else obs
                action = model.predict(nobs, deterministic=True)[0]
            if opts["noise"] > 0:
                action = np.clip(action + rng.normal(0.0, opts["noise"], np.shape(action)),
                                 low, high)
            X_it.append(obs)
            Y_it.append(u_exp)
            J_it.append(task_cost)
            K_it.append(round(base.time_left / base.dt) if opts["taper_steps"] else 0)
            obs, _, terminated, truncated, _ = env.step(action)
            steps += 1
            if terminated or truncated:
                episodes += 1
                obs, _ = env.reset(seed=episode_seed)
                _reset(expert)
                episode_seed += 1
                task_cost = None
        obs_all.append(np.array(X_it))
        act_all.append(np.array(Y_it))
        cost_all.append(np.array(J_it, float))
        left_all.append(np.array(K_it, float))
        n, loss, spread = fit(obs_all[-1], f"{it + 1}/{total} (beta {beta:.3g})")
        stats["iterations"].append({"beta": beta, "samples": n, "loss": loss,
                                    "label_variance": spread, "episodes_ended": episodes})
        episodes = 0
    with torch.no_grad():
        policy.log_std.fill_(float(opts["log_std"]))
    if hasattr(venv, "obs_rms"):  # the policy was fitted on these statistics: keep them
        freeze_observation_statistics(venv)
    if labels is not None and opts["bc_replay"] and obs_all:
        X = np.concatenate(obs_all)
        labels.append((venv.normalize_obs(X) if hasattr(venv, "normalize_obs") else X,
                       np.clip(np.concatenate(act_all).astype(np.float32), low, high),
                       label_weights()))
    if opts["relative_cost"] and cost_all:
        J = np.concatenate(cost_all)
        stats["task_optimum"] = {"min": float(J.min()), "median": float(np.median(J)),
                                 "max": float(J.max()), "floor": opts["relative_cost_floor"]}
    env.close()
    stats.update({"steps": steps, "wall_s": time.perf_counter() - t0,
                  "expert": {k: float(v) for k, v in expert.stats.items()}})
    return stats


def _check_extra_range(task_range, base, name: str) -> None:
    """``ValueError`` unless ``extra_task_range`` lies inside the env's ``task_range``."""
    env_range = base.task_range
    if env_range is None or not (env_range[0] <= task_range[0] and task_range[1] <= env_range[1]):
        raise ValueError(f"{name}: [imitation] extra_task_range {list(task_range)} rad must lie "
                         f"inside the env's task_range {env_range} (the tasks it trains for)")


def per_label_weights(opts: dict, task_optimum, steps_left):
    """Each label's weight from its task's optimum ``J*`` and the env steps left at it:
    ``relative_cost``'s ``1 / max(J*, floor)`` (normalised to mean 1) times
    ``taper_steps``' ``min(1, steps_left / taper_steps)``; None with neither."""
    w = None
    if opts["relative_cost"]:
        w = 1.0 / np.maximum(np.asarray(task_optimum, float), opts["relative_cost_floor"])
        w = w / w.mean()
    if opts["taper_steps"]:
        taper = np.minimum(1.0, np.asarray(steps_left, float) / opts["taper_steps"])
        w = taper if w is None else w * taper
    return w


def _check_ocp_weights(weights, env, name: str) -> None:
    """``ValueError`` where ``[imitation] ocp_weights`` does not fit the env's tracking OCP."""
    from ..ocp.tracking import WEIGHT_NAMES

    if not weights:
        return
    kind = "MTG" if env.unwrapped.n_mtg else "TD"
    names = WEIGHT_NAMES[kind]
    if len(weights) != len(names):
        raise ValueError(f"{name}: [imitation] ocp_weights has {len(weights)} weights; the "
                         f"tracking OCP of {'an MTG' if kind == 'MTG' else 'a torque-driven'} "
                         f"env has {len(names)} ({', '.join(names)})")


def action_weights(opts: dict, n_actions: int, name: str):
    """The behaviour-cloning weights per agent action (a tensor, or None for all 1);
    ``ValueError`` unless there is one per action."""
    import torch

    w = opts.get("action_weights") or []
    if not w:
        return None
    if len(w) != n_actions:
        raise ValueError(f"{name}: [imitation] action_weights has {len(w)} weights, the "
                         f"agent has {n_actions} actions")
    return torch.as_tensor(w, dtype=torch.float32)


def _reset(expert) -> None:
    reset = getattr(expert, "reset", None)
    if reset is not None:
        reset()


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


def _mean_parameters(policy):
    """What behaviour cloning fits: the layers from observation to action mean."""
    return (list(policy.features_extractor.parameters())
            + list(policy.mlp_extractor.policy_net.parameters())
            + list(policy.action_net.parameters()))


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


def bc_replay(model, config, labels, seed: int):
    """A callback that keeps the policy near the imitation's labels during PPO (see the
    module doc; None without ``bc_replay``)."""
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    opts = {**DEFAULTS, **config.imitation}
    if not opts["bc_replay"] or not labels:
        return None
    policy = model.policy
    X, Y = (torch.as_tensor(a, dtype=torch.float32, device=policy.device)
            for a in labels[0][:2])
    weights = _label_weights(action_weights(opts, Y.shape[1], config.name), labels[0][2],
                             len(X), policy.device)
    optim = torch.optim.Adam(_mean_parameters(policy), lr=opts["learning_rate"])
    rng = np.random.default_rng(seed + 7)
    actor = _actor_parameters(policy)

    class Replay(BaseCallback):
        rollouts = 0

        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            if not actor[0].requires_grad:  # the critic's warm-up: the actor stays
                return
            n = int(round(opts["bc_replay"] * opts["bc_replay_decay"] ** self.rollouts))
            self.rollouts += 1
            policy.set_training_mode(True)
            for _ in range(n):
                _bc_step(policy, optim, X, Y,
                         torch.as_tensor(rng.integers(0, len(X), opts["batch_size"]),
                                         device=policy.device), weights)
            policy.set_training_mode(False)

    return Replay()


def _action_mean(policy, X):
    """The policy's action mean at normalised observations ``X`` (a tensor)."""
    latent = policy.mlp_extractor.forward_actor(policy.extract_features(
        X, policy.pi_features_extractor))
    return policy.action_net(latent)


def _label_weights(per_action, per_label, n, device):
    """The squared errors' weights: ``per_action`` (a tensor, or None) times ``per_label``
    (an array of ``n``, or None) as an ``(n, actions)`` or ``(actions,)`` tensor on torch
    ``device`` (the policy's); None for neither."""
    import torch

    if per_action is not None:
        per_action = per_action.to(device)
    if per_label is None:
        return per_action
    w = torch.as_tensor(per_label, dtype=torch.float32, device=device)[:, None]
    return w if per_action is None else w * per_action


def _bc_step(policy, optim, X, Y, idx, weights=None):
    """One minibatch step of the action mean towards the labels ``Y[idx]`` (the squared
    errors weighted by ``weights``, if given: per action, or per label and action)."""
    sq = (_action_mean(policy, X[idx]) - Y[idx]) ** 2
    if weights is not None:
        sq = sq * (weights[idx] if weights.dim() == 2 else weights)
    loss = sq.mean()
    optim.zero_grad()
    loss.backward()
    optim.step()


def _fit(policy, optim, X, Y, epochs, batch_size, rng, weights=None,
         label_weights=None, schedule: str = "constant") -> float:
    """Fit the policy's action mean to ``Y`` on normalised observations ``X`` (squared
    errors weighted per action by ``weights`` and per label by ``label_weights``, if
    given; ``schedule``: the learning rate over the fit's minibatch steps, see
    ``fit_schedule``, from the rate ``optim`` was made with, which it gets back after the
    fit); returns the (unweighted) mean squared error."""
    import torch

    Xt = torch.as_tensor(X, dtype=torch.float32, device=policy.device)
    Yt = torch.as_tensor(Y, dtype=torch.float32, device=policy.device)
    n = len(Xt)
    weights = _label_weights(weights, label_weights, n, policy.device)
    base_lr = [g["lr"] for g in optim.param_groups]
    total, done = epochs * -(-n // batch_size), 0
    policy.set_training_mode(True)
    for _ in range(epochs):
        order = torch.as_tensor(rng.permutation(n), device=policy.device)
        for k in range(0, n, batch_size):
            if schedule == "cosine":
                for g, lr in zip(optim.param_groups, base_lr):
                    g["lr"] = lr * 0.5 * (1.0 + np.cos(np.pi * done / total))
            _bc_step(policy, optim, Xt, Yt, order[k:k + batch_size], weights)
            done += 1
    for g, lr in zip(optim.param_groups, base_lr):
        g["lr"] = lr
    policy.set_training_mode(False)
    with torch.no_grad():
        return float(torch.mean((_action_mean(policy, Xt) - Yt) ** 2))
