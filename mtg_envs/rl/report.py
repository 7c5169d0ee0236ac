"""What an evaluation reports: the targets, steps to them, the figures over seeds, and
their text (the console's lines and the README's Markdown rows).

``aggregate`` and the printers read a configuration's results (one per seed, from
:func:`mtg_envs.jobs.evaluate.evaluate_run`); a result's family is its ``"family"`` key
(the env class's ``task_family``), not a guess from its fields.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections import defaultdict

import numpy as np

from ..envs import env_kinds
from .evaluation import GOAL_ANGLE_DEG, GOAL_VELOCITY, mean_assist

#: The issue's gait targets: (model, assist) -> (fraction of episodes at the time limit,
#: mean joint RMSE in deg or None). MTG: as far as Table 3's capacity allows (no RMSE).
GAIT_TARGETS = {("TD", True): (0.9, 3.0), ("TD", False): (0.5, 6.0),
                ("MTG", True): (0.9, None), ("MTG", False): (0.5, None)}


def gait_target(config):
    kind = env_kinds(config.env_id)[1]
    return GAIT_TARGETS[(kind, bool(config.eval_kwargs().get("assist", False)))]


def learning_curve(run_dir) -> list[dict]:
    """The rows of a run's (or policy's) eval.csv as dicts of strings (``timesteps``,
    ``wall_s`` and the metrics), in order; ``[]`` without one."""
    path = os.path.join(run_dir, "eval.csv")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return list(csv.DictReader(f))


def steps_to_criterion(run_dir, full_fraction, max_rmse=None):
    """The first evaluation (env steps) of a run's eval.csv that meets the criterion, or
    None if none does."""
    for row in learning_curve(run_dir):
        ok = float(row.get("full_fraction", 0) or 0) >= full_fraction
        if max_rmse is not None:
            rmse = row.get("mean_joint_tracking_rmse_deg")
            ok = ok and rmse not in (None, "") and float(rmse) <= max_rmse
        if ok:
            return int(row["timesteps"])
    return None


def strip(result):
    """The JSON-safe figures of a result (no trajectories, no solution objects)."""
    return json.loads(json.dumps(result, default=lambda o: None))


def aggregate(results):
    """Mean and spread over seeds of the headline figures."""
    def stats(values):
        a = np.asarray([v for v in values if v is not None], float)
        if a.size == 0:
            return None
        return {"mean": float(a.mean()), "std": float(a.std()), "n": int(a.size)}

    out = {"family": results[0]["family"], "seeds": [r["seed"] for r in results],
           "timesteps": stats([r["timesteps"] for r in results]),
           "train_wall_min": stats([(r["train_wall_s"] or 0) / 60 for r in results])}
    if out["family"] == "pendulum":
        out["task_set"] = results[0].get("task_set", "evaluation tasks")
        out["cost_ratio"] = stats([r["mean_cost_ratio"] for r in results])
        out["worst_cost_ratio"] = stats([r.get("worst_cost_ratio") for r in results])
        out["goal_reached_fraction"] = stats([r["goal_reached_fraction"] for r in results])
        out["max_abs_final_angle_error_deg"] = stats(
            [r.get("max_abs_final_angle_error_deg") for r in results])
        out["abs_final_angle_error_deg"] = stats(
            [np.mean([abs(t["final_angle_error_deg"]) for t in r["tasks"]]) for r in results])
        out["abs_final_velocity"] = stats(
            [np.mean([abs(t["final_velocity"]) for t in r["tasks"]]) for r in results])
        out["per_task_ratio"] = defaultdict(list)
        for r in results:
            for t in r["tasks"]:
                label = f"{math.degrees(t['task']['q_ini']):.0f}->" \
                        f"{math.degrees(t['task']['q_fin']):.0f}"
                out["per_task_ratio"][label].append(t["ratio"])
        out["per_task_ratio"] = {k: stats(v) for k, v in out["per_task_ratio"].items()}
    else:
        s = [r["summary"] for r in results]
        out["full_fraction"] = stats([x["full_fraction"] for x in s])
        out["cycles"] = stats([x["cycles"]["mean"] for x in s])
        out["mean_joint_rmse_deg"] = stats(
            [x.get("mean_joint_tracking_rmse_deg", {}).get("mean") for x in s])
        out["mean_joint_torque_rmse"] = stats(
            [x.get("mean_joint_torque_rmse", {}).get("mean") for x in s])
        out["ocp"] = results[0]["ocp"]
        out["model"] = results[0]["model"]
        out["target"] = {k: results[0]["target"][k] for k in ("full_fraction",
                                                              "max_mean_joint_rmse_deg")}
        out["target_met"] = [r["target"]["met"] for r in results]
        out["steps_to_criterion"] = [r["target"]["steps_to_criterion"] for r in results]
        if "assist" in s[0]:  # what the pelvis residual actuators did, mean over the seeds
            out["assist"] = mean_assist([x["assist"] for x in s])
    return out


def print_group(name, results, agg):
    print(f"\n{name}: {len(results)} run(s), seeds {agg['seeds']}, "
          f"{agg['timesteps']['mean']:.0f} steps, "
          f"{agg['train_wall_min']['mean']:.1f} min of training each")
    if agg["family"] == "pendulum":
        random = agg["task_set"] != "evaluation tasks"
        if not random:
            print(f"  {'task':<14}{'RL cost / OCP optimum':>24}")
            for label, st in agg["per_task_ratio"].items():
                print(f"  {label:<14}{st['mean']:>16.4f} +- {st['std']:.4f}")
        for r in results:
            if random:
                tasks = r["tasks"]
                reached = sum(t["goal_reached"] for t in tasks)
                both = sum(t["goal_reached"] and t["ratio"] <= 1.02 for t in tasks)
                w = max(tasks, key=lambda t: t["ratio"])
                worst = (f"{np.degrees(w['task']['q_ini']):+.1f} -> "
                         f"{np.degrees(w['task']['q_fin']):+.1f} deg (optimum "
                         f"{w['ocp_cost']:.4g}): "
                         f"{'goal reached' if w['goal_reached'] else 'GOAL MISSED'}")
                print(f"    seed {r['seed']}: {agg['task_set']}: cost ratio mean "
                      f"{r['mean_cost_ratio']:.4f}, worst {r['worst_cost_ratio']:.4f}; "
                      f"|final angle error| max {r['max_abs_final_angle_error_deg']:.2f} deg; "
                      f"goal reached in {reached} of {len(tasks)}, within 2 % of the "
                      f"optimum with the goal reached in {both}; worst task {worst}")
                continue
            for t in r["tasks"]:
                flag = "goal reached" if t["goal_reached"] else "GOAL MISSED"
                print(f"    seed {r['seed']}: {t['rl_cost']:.4f} / {t['ocp_cost']:.4f} "
                      f"= {t['ratio']:.4f}; final angle error {t['final_angle_error_deg']:+.2f}"
                      f" deg, velocity {t['final_velocity']:+.3f} rad/s: {flag}")
        print(f"  worst cost ratio {agg['worst_cost_ratio']['mean']:.4f}; max |final angle "
              f"error| {agg['max_abs_final_angle_error_deg']['mean']:.2f} deg (means over "
              "the seeds)")
        print(f"  mean cost ratio {agg['cost_ratio']['mean']:.4f} +- "
              f"{agg['cost_ratio']['std']:.4f}; mean |final angle error| "
              f"{agg['abs_final_angle_error_deg']['mean']:.2f} deg")
        print(f"  goal reached (within {GOAL_ANGLE_DEG:g} deg and {GOAL_VELOCITY:g} rad/s) "
              f"in {agg['goal_reached_fraction']['mean']:.0%} of the episodes (mean over "
              "the seeds); a ratio below 1 with the goal missed is no better than the optimum")
        if "note" in results[0]:
            print(f"  note: {results[0]['note']}")
    else:
        def fmt(st, unit=""):
            return "-" if st is None else f"{st['mean']:.3g}{unit} +- {st['std']:.2g}"

        print(f"  episodes reaching the time limit: {fmt(agg['full_fraction'])}; gait cycles "
              f"walked {fmt(agg['cycles'])}")
        ends = defaultdict(int)
        for r in results:
            for k, v in r["summary"].get("terminations", {}).items():
                ends[k] += v
        if ends:
            print("  episodes ended early by: " + ", ".join(f"{k} ({v})" for k, v in
                                                         sorted(ends.items())))
        if "assist" in agg:
            print("  " + assist_text(agg["assist"]))
        print(f"  mean joint RMSE: {fmt(agg['mean_joint_rmse_deg'], ' deg')}, torque RMSE "
              f"{fmt(agg['mean_joint_torque_rmse'], ' N m')}; OCP TD "
              f"{agg['ocp']['TD']['mean_q_rmse_deg']:.2f} deg / "
              f"{agg['ocp']['TD']['mean_tau_rmse']:.2f} N m, OCP MTG (B, {agg['ocp']['MTG']['table']}) "
              f"{agg['ocp']['MTG']['mean_q_rmse_deg']:.2f} deg / "
              f"{agg['ocp']['MTG']['mean_tau_rmse']:.2f} N m")
        t = agg["target"]
        crit = f">= {100 * t['full_fraction']:.0f} % of episodes at the time limit" + (
            f", mean joint RMSE <= {t['max_mean_joint_rmse_deg']:g} deg"
            if t["max_mean_joint_rmse_deg"] is not None else "")
        print(f"  target ({crit}): met by {sum(agg['target_met'])} of {len(results)}; first met "
              f"at {agg['steps_to_criterion']} env steps (eval.csv)")
        s = results[0]["summary"]
        if "tracking_rmse_deg" in s:
            joints = [j for j in s["tracking_rmse_deg"] if not j.startswith("pelvis")]
            print("  per joint (seed " + str(results[0]["seed"]) + "): " + ", ".join(
                f"{j} {s['tracking_rmse_deg'][j]:.2f} deg / "
                f"{s.get('torque_rmse', {}).get(j, float('nan')):.1f} N m" for j in joints))


def assist_text(a) -> str:
    """One line of what an assisted row's pelvis residual actuators did."""
    parts = []
    for n in ("pelvis_tx", "pelvis_ty", "pelvis_tilt"):
        unit = "N m" if n == "pelvis_tilt" else "N"
        bw = (f" ({a['mean_abs_bw_pct'][n]:.0f} % BW, {100 * a['share_above_25bw'][n]:.0f} % "
              f"of steps > 25 % BW)" if n in a["mean_abs_bw_pct"] else "")
        agent = a.get("share_at_agent_cap", a["share_at_cap"])  # older records: the cap
        parts.append(f"{n[7:]} {a['mean_abs'][n]:.0f} {unit}{bw}, "
                     f"{100 * a['share_at_cap'][n]:.0f} % at cap, "
                     f"{100 * agent[n]:.0f} % at the agent's")
    return "assist: mean abs force " + "; ".join(parts)  # (no pipes: a Markdown cell)


def results_markdown(summary) -> str:
    """The evaluated configurations as Markdown tables (the README's RL rows)."""
    def pm(st, fmt="{:.3f}"):
        if st is None:
            return "-"
        text = fmt.format(st["mean"])
        return text + (" +- " + fmt.format(st["std"]) if st["n"] > 1 else "")

    pend, gait = [], []
    for name, doc in summary.items():
        a = doc["aggregate"]
        runs = f"{len(a['seeds'])} ({', '.join(map(str, a['seeds']))})"
        budget = f"{a['timesteps']['mean'] / 1e6:.2g}M, {pm(a['train_wall_min'], '{:.0f}')} min"
        if a["family"] == "pendulum" and a.get("task_set", "evaluation tasks") != \
                "evaluation tasks":
            tasks = (f"{a['task_set']}: mean {pm(a['cost_ratio'])}, worst "
                     f"{pm(a['worst_cost_ratio'])}")
            pend.append(f"| {name} | {tasks} | {pm(a['abs_final_angle_error_deg'], '{:.2f}')} "
                        f"(max {pm(a['max_abs_final_angle_error_deg'], '{:.2f}')}) "
                        f"| {pm(a['abs_final_velocity'], '{:.3f}')} | "
                        f"{pm(a['goal_reached_fraction'], '{:.0%}')} | {runs} | {budget} |")
        elif a["family"] == "pendulum":
            tasks = "; ".join(f"{k}: {pm(v)}" for k, v in a["per_task_ratio"].items())
            pend.append(f"| {name} | {tasks} | {pm(a['abs_final_angle_error_deg'], '{:.2f}')} "
                        f"| {pm(a['abs_final_velocity'], '{:.3f}')} | "
                        f"{pm(a['goal_reached_fraction'], '{:.0%}')} | {runs} | {budget} |")
        else:
            steps = ", ".join("-" if x is None else f"{x / 1e6:.2g}M"
                              for x in a["steps_to_criterion"])
            ocp = a["ocp"][a["model"]]
            ocp_text = f"{ocp['mean_q_rmse_deg']:.2f} / {ocp['mean_tau_rmse']:.2f}" + (
                f" ({ocp['table']})" if ocp.get("table") else "")
            label = f"{name} (assisted)" if "assist" in a else name
            assist = assist_text(a["assist"])[len("assist: "):] if "assist" in a else "none"
            gait.append(f"| {label} | {pm(a['full_fraction'], '{:.0%}')} | "
                        f"{pm(a['cycles'], '{:.1f}')} | {pm(a['mean_joint_rmse_deg'], '{:.2f}')}"
                        f" | {pm(a['mean_joint_torque_rmse'], '{:.1f}')} | {ocp_text} | "
                        f"{sum(a['target_met'])} of {len(a['target_met'])}; {steps} | {assist} | "
                        f"{runs} | {budget} |")
    out = []
    if pend:
        out += ["| configuration | RL cost / OCP optimum per task | mean abs final angle error "
                "[deg] | mean abs final velocity [rad/s] | goal reached (1 deg, 0.1 rad/s) | "
                "runs (seeds) | steps, training wall per run |",
                "| --- | --- | --- | --- | --- | --- | --- |", *pend, ""]
    if gait:
        out += ["| configuration | episodes at the time limit | gait cycles | mean joint RMSE "
                "[deg] | torque RMSE [N m] | OCP of the same model, full cycle [deg / N m] | target "
                "met; steps to it | assist (pelvis residual actuators) | runs (seeds) | steps, "
                "training wall per run |",
                "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
                *gait, ""]
    return "\n".join(out)
