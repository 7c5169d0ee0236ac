"""Evaluation of a policy on its environment: the figures the OCP is compared with.

:func:`run_episodes` plays seeded episodes with a policy (normalised observations as
in training, the environment's own, unnormalised rewards) and returns one record per
episode:

* every environment: ``return``, ``length``, ``terminated``, ``truncated``;
* pendulum: ``cost`` (the episode's Table 1 running cost, the sum of the ``cost_*``
  terms: what the OCP minimises), ``cost_terms``, ``final_angle_error_deg``,
  ``final_velocity`` (rad/s), ``task``, and the trajectory (``t``, ``q``, ``qdot``,
  ``action``);
* gait: ``tracking_rmse_deg`` (joints) and ``pelvis_rmse`` (thesis eq. 9 over the episode),
  ``torque_rmse`` (N m, against the trial's ID), ``full`` (it reached the time limit),
  ``cycles`` (gait cycles walked: steps over the reference cycle's steps), and the
  trajectory (``t``, ``qpos``, ``qpos_ref``, ``ref_index``: the reference frame);
  with ``assist``, what the pelvis residual actuators did (:func:`assist_stats`).

:func:`summarise` turns records into means and spreads.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np


#: A pendulum episode reached its goal when it ends within these of rest at ``q_fin``
#: (deg, rad/s): the OCP meets the goal exactly, an agent through the env's soft goal
#: term, and one that stops short can cost less than the optimum (issue 18 item 4).
GOAL_ANGLE_DEG, GOAL_VELOCITY = 1.0, 0.1


def goal_reached(final_angle_error_deg: float, final_velocity: float) -> bool:
    """Whether an episode ended within :data:`GOAL_ANGLE_DEG` and :data:`GOAL_VELOCITY`
    of rest at its goal."""
    return bool(abs(final_angle_error_deg) <= GOAL_ANGLE_DEG
                and abs(final_velocity) <= GOAL_VELOCITY)


class Policy:
    """A trained model with its frozen observation normalisation, acting on raw obs."""

    def __init__(self, model, obs_normalizer=None, deterministic=True):
        self.model = model
        self.obs_normalizer = obs_normalizer
        self.deterministic = deterministic

    def __call__(self, obs):
        if self.obs_normalizer is not None:
            obs = self.obs_normalizer.normalize_obs(obs)
        return self.model.predict(obs, deterministic=self.deterministic)[0]


#: The share of steps whose assist force is above this fraction of body weight.
ASSIST_BW_FRACTION = 0.25
ASSIST_NAMES = ("pelvis_tx", "pelvis_ty", "pelvis_tilt")


def assist_stats(forces, peak, body_weight_n: float, reach=None) -> dict:
    """What the assist did over an episode: ``forces`` ``(steps, 3)`` of the pelvis
    residual actuators (N, N, N m), their ``peak`` and the body weight (N). Per actuator:
    mean |force| (and, tx and ty, in % body weight), the share of steps above
    ASSIST_BW_FRACTION of body weight (tx, ty), the share at the actuator's cap (>= 99.9 %
    of ``peak``) and at the agent's (``reach``: the most its actions command through its
    wrappers, :func:`assist_reach`; a warm start's residual reaches a fraction of the peak;
    default ``peak``)."""
    f = np.abs(np.asarray(forces, float).reshape(-1, 3))
    reach = peak if reach is None else reach
    out = {"mean_abs": {}, "mean_abs_bw_pct": {}, "share_above_25bw": {}, "share_at_cap": {},
           "share_at_agent_cap": {}, "agent_cap": {}}
    for k, name in enumerate(ASSIST_NAMES):
        out["mean_abs"][name] = float(f[:, k].mean())
        out["share_at_cap"][name] = float(np.mean(f[:, k] >= 0.999 * peak[k]))
        out["share_at_agent_cap"][name] = float(np.mean(f[:, k] >= 0.999 * reach[k]))
        out["agent_cap"][name] = float(reach[k])
        if name != "pelvis_tilt":  # a moment, N m: no share of body weight
            out["mean_abs_bw_pct"][name] = float(100 * f[:, k].mean() / body_weight_n)
            out["share_above_25bw"][name] = float(np.mean(
                f[:, k] > ASSIST_BW_FRACTION * body_weight_n))
    return out


def assist_reach(env) -> np.ndarray:
    """The largest |force| (N, N, N m) the agent's actions command on each pelvis residual
    actuator of a gait env with assist: the agent's extreme actions mapped through
    ``env``'s action wrappers (outermost first) to the env's actions, times the peaks.
    The assist has no feedforward (:func:`~mtg_envs.rl.feedforward.ocp_actions`), so the
    map does not depend on the reference frame."""
    import gymnasium as gym

    base = env.unwrapped
    chain, e = [], env
    while isinstance(e, gym.Wrapper):
        chain.append(e)
        e = e.env
    reach = np.zeros(3)
    for bound in (env.action_space.low, env.action_space.high):
        a = np.asarray(bound, np.float64)
        for w in chain:
            if isinstance(w, gym.ActionWrapper):
                a = np.asarray(w.action(a), np.float64)
        reach = np.maximum(reach, np.abs(a[-3:]))
    return np.minimum(reach, 1.0) * base.assist_peak


def mean_assist(stats: list) -> dict:
    """Each figure of several :func:`assist_stats` results (episodes, runs) averaged."""
    return {part: {n: float(np.mean([a[part][n] for a in stats])) for n in stats[0][part]}
            for part in stats[0]}


def _is_gait(env) -> bool:
    return env.unwrapped.task_family == "gait"


def run_episodes(policy, env: gym.Env, episodes: int, seed: int = 0, options_list=None,
                 keep_trajectories: bool = True) -> list[dict]:
    """Play ``episodes`` episodes (seeds ``seed``, ``seed + 1``, ...); see the module doc.

    ``options_list``: reset options per episode (cycled), e.g. the pendulum presets.
    """
    records = []
    gait = _is_gait(env)
    base = env.unwrapped
    assisted = gait and base.assist
    if assisted:
        from ..ocp.tracking import body_weight

        weight = body_weight(base.model)
    reach = None
    for k in range(episodes):
        options = options_list[k % len(options_list)] if options_list else None
        obs, info = env.reset(seed=seed + k, options=options)
        if assisted and reach is None:  # (a warm start's map needs a reset env)
            reach = assist_reach(env)
        rec = {"family": base.task_family, "seed": seed + k, "options": options,
               "return": 0.0, "length": 0,
               "terminated": False, "truncated": False}
        traj = {"t": [], "q": [], "qdot": [], "action": [], "qpos": [], "qpos_ref": [],
                "ref_index": []}
        costs = {}
        assist = []
        done = False
        while not done:
            action = policy(obs)
            obs, reward, terminated, truncated, info = env.step(action)
            rec["return"] += float(reward)
            rec["length"] += 1
            done = terminated or truncated
            if gait:
                if assisted:
                    assist.append(base.assist_force())
                if keep_trajectories:
                    traj["t"].append(base.data.time)
                    traj["qpos"].append(base.data.qpos.copy())
                    traj["qpos_ref"].append(base.ref.q_at(base._step_index))
                    traj["ref_index"].append(base.reference_index)
            else:
                for key, v in info.items():
                    if key.startswith("cost_"):
                        costs[key[5:]] = costs.get(key[5:], 0.0) + float(v)
                if keep_trajectories:  # in the env's units: N m, activations
                    traj["t"].append(base.data.time)
                    traj["q"].append(float(base.data.qpos[0]))
                    traj["qdot"].append(float(base.data.qvel[0]))
                    traj["action"].append([info["tau"]] + list(info.get("activation", []))
                                          + ([info["tau_reserve"]] if "tau_reserve" in info
                                             else []))
        rec["terminated"], rec["truncated"] = bool(terminated), bool(truncated)
        if gait:
            rec["full"] = bool(truncated and not terminated)  # the env's own time limit
            rec["termination"] = info.get("termination") if terminated else None
            rec["cycles"] = rec["length"] / base.steps_per_cycle
            if assisted:
                rec["assist"] = assist_stats(assist, base.assist_peak, weight, reach)
            for key in ("tracking_rmse_deg", "pelvis_rmse", "torque_rmse"):
                if key in info:
                    rec[key] = dict(info[key])
            if keep_trajectories:
                rec["trajectory"] = {"t": np.array(traj["t"]), "qpos": np.array(traj["qpos"]),
                                     "qpos_ref": np.array(traj["qpos_ref"]),
                                     "ref_index": np.array(traj["ref_index"])}
        else:
            task = base.task
            rec["task"] = task
            rec["cost"] = sum(costs.values())
            rec["cost_terms"] = costs
            rec["final_angle_error_deg"] = math.degrees(float(base.data.qpos[0]) - task["q_fin"])
            rec["final_velocity"] = float(base.data.qvel[0])
            if keep_trajectories:
                rec["trajectory"] = {key: np.array(traj[key]) for key in ("t", "q", "qdot",
                                                                           "action")}
        records.append(rec)
    return records


def _mean_std(values):
    a = np.asarray(values, float)
    return {"mean": float(a.mean()), "std": float(a.std()), "min": float(a.min()),
            "max": float(a.max()), "n": int(a.size)}


def summarise(records: list[dict]) -> dict:
    """Means (and spreads) of the records' figures; per-coordinate RMSE averaged."""
    out = {"episodes": len(records),
           "return": _mean_std([r["return"] for r in records]),
           "length": _mean_std([r["length"] for r in records])}
    family = records[0]["family"] if records else None
    if family == "pendulum":
        out["cost"] = _mean_std([r["cost"] for r in records])
        out["abs_final_angle_error_deg"] = _mean_std(
            [abs(r["final_angle_error_deg"]) for r in records])
        out["abs_final_velocity"] = _mean_std([abs(r["final_velocity"]) for r in records])
    if family == "gait":
        out["full_fraction"] = float(np.mean([r["full"] for r in records]))
        out["cycles"] = _mean_std([r["cycles"] for r in records])
        ended = [str(r.get("termination")) for r in records if r.get("termination")]
        out["terminations"] = {k: ended.count(k) for k in sorted(set(ended))}
        if "assist" in records[0]:  # each figure averaged over the episodes
            out["assist"] = mean_assist([r["assist"] for r in records])
        for key in ("tracking_rmse_deg", "pelvis_rmse", "torque_rmse"):
            rows = [r[key] for r in records if key in r]
            if rows:
                names = list(rows[0])
                out[key] = {n: float(np.mean([row[n] for row in rows])) for n in names}
                if key != "pelvis_rmse":  # the mean over the joints, as the OCP's tables
                    out[f"mean_joint_{key}"] = _mean_std(
                        [np.mean([row[n] for n in names]) for row in rows])
    return out
