"""``mtg-envs evaluate``: trained policies against the optimal control solutions.

For each run or policy folder: deterministic episodes on the evaluation environment
(:func:`mtg_envs.rl.evaluation.run_episodes`), then the same problem solved by the OCP:

* pendulum: the episode's task (start, goal, the env's horizon as fixed final time)
  solved by :func:`mtg_envs.ocp.predict`; reported: RL episode cost (Table 1 terms only)
  over the OCP optimum, final angle and velocity errors (the OCP meets them exactly) and
  whether the goal was reached (within 1 deg and 0.1 rad/s of rest at it: a ratio below 1
  with the goal missed is no better than the optimum);
* gait: the reference cycle tracked by :func:`mtg_envs.ocp.track` (TD, and MTG with
  cost function B): per-coordinate RMSE (deg, thesis eq. 9) and torque RMSE against the
  trial's ID, beside the agent's over full episodes, the fraction of episodes that
  reach the time limit and the gait cycles walked. The two problems differ: the OCP
  prescribes the measured GRF, the environment simulates contact.

``random_tasks = n`` (goal-conditioned pendulum configurations): ``n`` episodes whose start
and goal the env draws from its ``task_range`` (seeded), instead of the configuration's
evaluation tasks; reported with the mean and the worst cost ratio.

Folders of the same configuration (seeds) are summarised together (mean and spread over
seeds; an exported checkpoint, ``export-policy --checkpoint N``, as ``<config>@N``). Writes ``<out>/<config>/evaluation.json`` (figures only: no trajectories)
and PNG figures (trajectories beside the OCP's, learning curves from ``eval.csv``).
"""

from __future__ import annotations

import json
import os
from collections import defaultdict

import numpy as np

from ..envs import env_kinds
from ..rl.feedforward import ocp_mtg_table
from ..rl.figures import plot_learning_curves, write_figures
from ..rl.ocp_reference import gait_ocp, pendulum_ocp, same_problem_note
from ..rl.report import (aggregate, gait_target, print_group, results_markdown,
                         steps_to_criterion, strip)
from ..rl.training import REPORT_SEED


def evaluate_run(run_dir, episodes=None, seed=REPORT_SEED, random_tasks=None, device="cpu"):
    """Records, summary and OCP comparison of one run folder (``random_tasks``: see the
    module doc; ``device``: the policy's torch device)."""
    from ..rl.envs import make_feedforward, make_single_env
    from ..rl.evaluation import Policy, goal_reached, run_episodes, summarise
    from ..rl.training import load_run

    config, model, normalizer, info = load_run(run_dir, device=device)
    env = make_single_env(config, evaluation=True, feedforward=make_feedforward(config))
    family, kind = env_kinds(config.env_id)
    if random_tasks:
        if family != "pendulum" or not config.eval_kwargs().get("task_range"):
            raise ValueError(f"{run_dir}: random tasks need a goal-conditioned pendulum "
                             f"configuration (task_range), not {config.name}")
        n, options_list = random_tasks, None
    else:
        n = episodes or max(config.eval_episodes, len(config.eval_tasks) or 1)
        options_list = config.eval_tasks or None
    records = run_episodes(Policy(model, normalizer), env, n, seed=seed,
                           options_list=options_list)
    result = {"run": run_dir, "config": config.name, "env_id": config.env_id,
              "seed": info.get("seed"), "timesteps": info.get("timesteps"),
              "train_wall_s": info.get("wall_s"), "summary": summarise(records),
              "checkpoint": info.get("checkpoint")}
    result["family"] = family
    if family == "pendulum":
        per_task = []
        for r in records:
            sol = pendulum_ocp(kind, r["task"], env)
            r["ocp"] = sol
            per_task.append({"task": {k: float(v) for k, v in r["task"].items()},
                             "rl_cost": r["cost"], "ocp_cost": sol.cost,
                             "ratio": r["cost"] / sol.cost,
                             "final_angle_error_deg": r["final_angle_error_deg"],
                             "final_velocity": r["final_velocity"],
                             "goal_reached": goal_reached(r["final_angle_error_deg"],
                                                          r["final_velocity"])})
        result["tasks"] = per_task
        result["goal_reached_fraction"] = float(np.mean([t["goal_reached"] for t in per_task]))
        result["mean_cost_ratio"] = float(np.mean([t["ratio"] for t in per_task]))
        result["worst_cost_ratio"] = float(np.max([t["ratio"] for t in per_task]))
        result["max_abs_final_angle_error_deg"] = float(
            np.max([abs(t["final_angle_error_deg"]) for t in per_task]))
        result["task_set"] = f"{n} random tasks" if random_tasks else "evaluation tasks"
        note = same_problem_note(config)
        if note:
            result["note"] = note
    else:
        result["ocp"] = {}
        for k in ("TD", "MTG"):
            res = gait_ocp(env, k)
            result["ocp"][k] = {"mean_q_rmse_deg": res.mean_q_rmse_deg,
                                "mean_tau_rmse": res.mean_tau_rmse,
                                "q_rmse_deg": res.q_rmse_deg, "tau_rmse": res.tau_rmse,
                                "success": res.solution.success,
                                "table": ocp_mtg_table(env).name if k == "MTG" else None}
        result["model"] = kind
        full, rmse = gait_target(config)
        s = result["summary"]
        result["target"] = {"full_fraction": full, "max_mean_joint_rmse_deg": rmse,
                            "met": bool(s["full_fraction"] >= full and (
                                rmse is None or s.get("mean_joint_tracking_rmse_deg", {})
                                .get("mean", 1e9) <= rmse)),
                            "steps_to_criterion": steps_to_criterion(run_dir, full, rmse)}
    env.close()
    return result, records, config


def run_evaluation(run_dirs, episodes=None, out_dir="out/evaluate", seed=REPORT_SEED,
                   figures=True, random_tasks=None, device="cpu"):
    """Evaluate folders, print per-configuration tables, write JSON and figures."""
    for d in run_dirs:
        if not os.path.isdir(d):
            raise ValueError(f"{d}: not a folder (give run or policy folders)")
        for f in ("config.toml", "model.zip"):
            if not os.path.exists(os.path.join(d, f)):
                raise ValueError(f"{d}: no {f} (not a finished run or policy folder)")
    groups = defaultdict(list)
    for d in run_dirs:
        result, records, config = evaluate_run(d, episodes, seed, random_tasks, device)
        # a checkpoint (e.g. the imitated policy before RL) is its own row
        name = config.name + (f"@{result['checkpoint']}" if result["checkpoint"] else "")
        groups[name].append((result, records, config, d))
    summary = {}
    for name, items in groups.items():
        results = [r for r, _, _, _ in items]
        agg = aggregate(results)
        print_group(name, results, agg)
        folder = os.path.join(out_dir, name)
        os.makedirs(folder, exist_ok=True)
        doc = {"aggregate": agg, "runs": [strip(r) for r in results]}
        with open(os.path.join(folder, "evaluation.json"), "w") as f:
            json.dump(strip(doc), f, indent=1)
        summary[name] = doc
        if figures:
            write_figures(folder, items)
    if figures and len(groups) > 1:
        dirs, labels = [], []
        for name, items in groups.items():
            for r, _, _, d in items:
                dirs.append(d)
                labels.append(f"{name} seed {r['seed']}")
        path = plot_learning_curves(dirs, os.path.join(out_dir, "learning_curves.png"), labels)
        if path:
            print(f"wrote {path} (every run on the same axes)")
    with open(os.path.join(out_dir, "results.md"), "w") as f:
        f.write(results_markdown(summary))
    written = [os.path.join(out_dir, name, "evaluation.json") for name in groups]
    print(f"\nwrote {', '.join(written)}, {os.path.join(out_dir, 'results.md')}"
          + (" and figures" if figures else ""))
    return summary
