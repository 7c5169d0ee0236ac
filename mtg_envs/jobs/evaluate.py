"""``mtg-envs evaluate``: trained policies against the optimal control solutions.

For each run or policy folder: deterministic episodes on the evaluation environment
(:func:`mtg_envs.rl.evaluation.run_episodes`), then the same problem solved by the OCP:

* pendulum: the episode's task (start, goal, the env's horizon as fixed final time)
  solved by :func:`mtg_envs.ocp.predict`; reported: RL episode cost (Table 1 terms only)
  over the OCP optimum, final angle and velocity errors (the OCP meets them exactly);
* gait: the reference cycle tracked by :func:`mtg_envs.ocp.track` (TD, and MTG with
  cost function B): per-coordinate RMSE (deg, thesis eq. 9) and torque RMSE against the
  trial's ID, beside the agent's over full episodes, the fraction of episodes that
  reach the time limit and the gait cycles walked. The two problems differ: the OCP
  prescribes the measured GRF, the environment simulates contact.

Folders of the same configuration (seeds) are summarised together (mean and spread
over seeds). Writes ``<out>/<config>/evaluation.json`` (figures only: no trajectories)
and PNG figures (trajectories beside the OCP's, learning curves from ``eval.csv``).
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections import defaultdict

import numpy as np

from ..rl.feedforward import ocp_grf, ocp_mtg_table, tracking_ocp
from ..rl.evaluation import mean_assist
from ..rl.training import REPORT_SEED

_OCP_CACHE: dict = {}

#: The issue's gait targets: (model, assist) -> (fraction of episodes at the time limit,
#: mean joint RMSE in deg or None). MTG: as far as Table 3's capacity allows (no RMSE).
GAIT_TARGETS = {("TD", True): (0.9, 3.0), ("TD", False): (0.5, 6.0),
                ("MTG", True): (0.9, None), ("MTG", False): (0.5, None)}


def gait_target(config):
    kind = "MTG" if "MTG" in config.env_id else "TD"
    return GAIT_TARGETS[(kind, bool(config.eval_kwargs().get("assist", False)))]


def steps_to_criterion(run_dir, full_fraction, max_rmse=None):
    """The first evaluation (env steps) of a run's eval.csv that meets the criterion, or
    None if none does."""
    path = os.path.join(run_dir, "eval.csv")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        for row in csv.DictReader(f):
            ok = float(row.get("full_fraction", 0) or 0) >= full_fraction
            if max_rmse is not None:
                rmse = row.get("mean_joint_tracking_rmse_deg")
                ok = ok and rmse not in (None, "") and float(rmse) <= max_rmse
            if ok:
                return int(row["timesteps"])
    return None


def _pendulum_ocp(kind, task):
    from ..ocp import predict

    key = (kind, round(task["q_ini"], 9), round(task["q_fin"], 9), round(task["horizon"], 9))
    if key not in _OCP_CACHE:
        _OCP_CACHE[key] = predict(kind, q_ini=task["q_ini"], q_fin=task["q_fin"],
                                  final_time=task["horizon"], intervals=100)
    return _OCP_CACHE[key]


def _gait_ocp(env, kind):
    """:func:`~mtg_envs.rl.feedforward.tracking_ocp`, once per model, MTG table and cycle."""
    base = env.unwrapped
    key = ("gait", kind, getattr(base, "fullpath", None), ocp_grf(env),
           ocp_mtg_table(env).name if kind == "MTG" else None,
           base.cycle.time[0], base.cycle.time[-1])
    if key not in _OCP_CACHE:
        _OCP_CACHE[key] = tracking_ocp(env, kind)
    return _OCP_CACHE[key]


def _same_problem_note(config):
    """Why an MTG pendulum run is not the OCP's problem, or ''."""
    if config.env_id.endswith("PendulumMTG-v1"):
        kw = config.eval_kwargs()
        missing = [k for k in ("reserve", "smooth_fv") if not kw.get(k)]
        if missing:
            return (f"not the OCP's problem: the OCP has {' and '.join(missing)}; set "
                    f"them in env_kwargs")
    return ""


def evaluate_run(run_dir, episodes=None, seed=REPORT_SEED):
    """Records, summary and OCP comparison of one run folder."""
    from ..rl.envs import make_feedforward, make_single_env
    from ..rl.evaluation import Policy, run_episodes, summarise
    from ..rl.training import load_run

    config, model, normalizer, info = load_run(run_dir)
    env = make_single_env(config, evaluation=True, feedforward=make_feedforward(config))
    n = episodes or max(config.eval_episodes, len(config.eval_tasks) or 1)
    records = run_episodes(Policy(model, normalizer), env, n, seed=seed,
                           options_list=config.eval_tasks or None)
    result = {"run": run_dir, "config": config.name, "env_id": config.env_id,
              "seed": info.get("seed"), "timesteps": info.get("timesteps"),
              "train_wall_s": info.get("wall_s"), "summary": summarise(records)}
    if "cost" in records[0]:
        kind = "MTG" if "MTG" in config.env_id else "TD"
        per_task = []
        for r in records:
            sol = _pendulum_ocp(kind, r["task"])
            r["ocp"] = sol
            per_task.append({"task": {k: float(v) for k, v in r["task"].items()},
                             "rl_cost": r["cost"], "ocp_cost": sol.cost,
                             "ratio": r["cost"] / sol.cost,
                             "final_angle_error_deg": r["final_angle_error_deg"],
                             "final_velocity": r["final_velocity"]})
        result["tasks"] = per_task
        result["mean_cost_ratio"] = float(np.mean([t["ratio"] for t in per_task]))
        note = _same_problem_note(config)
        if note:
            result["note"] = note
    else:
        kind = "MTG" if env.unwrapped.n_mtg else "TD"
        result["ocp"] = {}
        for k in ("TD", "MTG"):
            res = _gait_ocp(env, k)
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


def _strip(result):
    """The JSON-safe figures of a result (no trajectories, no solution objects)."""
    return json.loads(json.dumps(result, default=lambda o: None))


def _aggregate(results):
    """Mean and spread over seeds of the headline figures."""
    def stats(values):
        a = np.asarray([v for v in values if v is not None], float)
        if a.size == 0:
            return None
        return {"mean": float(a.mean()), "std": float(a.std()), "n": int(a.size)}

    out = {"seeds": [r["seed"] for r in results],
           "timesteps": stats([r["timesteps"] for r in results]),
           "train_wall_min": stats([(r["train_wall_s"] or 0) / 60 for r in results])}
    if "tasks" in results[0]:
        out["cost_ratio"] = stats([r["mean_cost_ratio"] for r in results])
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


def _print_group(name, results, agg):
    print(f"\n{name}: {len(results)} run(s), seeds {agg['seeds']}, "
          f"{agg['timesteps']['mean']:.0f} steps, "
          f"{agg['train_wall_min']['mean']:.1f} min of training each")
    if "cost_ratio" in agg:
        print(f"  {'task':<14}{'RL cost / OCP optimum':>24}")
        for label, st in agg["per_task_ratio"].items():
            print(f"  {label:<14}{st['mean']:>16.4f} +- {st['std']:.4f}")
        for r in results:
            for t in r["tasks"]:
                print(f"    seed {r['seed']}: {t['rl_cost']:.4f} / {t['ocp_cost']:.4f} "
                      f"= {t['ratio']:.4f}; final angle error {t['final_angle_error_deg']:+.2f}"
                      f" deg, velocity {t['final_velocity']:+.3f} rad/s")
        print(f"  mean cost ratio {agg['cost_ratio']['mean']:.4f} +- "
              f"{agg['cost_ratio']['std']:.4f}; mean |final angle error| "
              f"{agg['abs_final_angle_error_deg']['mean']:.2f} deg")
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


def run_evaluation(run_dirs, episodes=None, out_dir="out/evaluate", seed=REPORT_SEED,
                   figures=True):
    """Evaluate folders, print per-configuration tables, write JSON and figures."""
    for d in run_dirs:
        if not os.path.isdir(d):
            raise ValueError(f"{d}: not a folder (give run or policy folders)")
        for f in ("config.toml", "model.zip"):
            if not os.path.exists(os.path.join(d, f)):
                raise ValueError(f"{d}: no {f} (not a finished run or policy folder)")
    groups = defaultdict(list)
    for d in run_dirs:
        result, records, config = evaluate_run(d, episodes, seed)
        groups[config.name].append((result, records, config, d))
    summary = {}
    for name, items in groups.items():
        results = [r for r, _, _, _ in items]
        agg = _aggregate(results)
        _print_group(name, results, agg)
        folder = os.path.join(out_dir, name)
        os.makedirs(folder, exist_ok=True)
        doc = {"aggregate": agg, "runs": [_strip(r) for r in results]}
        with open(os.path.join(folder, "evaluation.json"), "w") as f:
            json.dump(_strip(doc), f, indent=1)
        summary[name] = doc
        if figures:
            _figures(folder, items)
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
    print(f"\nwrote {out_dir}/<config>/evaluation.json, {out_dir}/results.md"
          + (" and figures" if figures else ""))
    return summary


def assist_text(a) -> str:
    """One line of what an assisted row's pelvis residual actuators did."""
    parts = []
    for n in ("pelvis_tx", "pelvis_ty", "pelvis_tilt"):
        unit = "N m" if n == "pelvis_tilt" else "N"
        bw = (f" ({a['mean_abs_bw_pct'][n]:.0f} % BW, {100 * a['share_above_25bw'][n]:.0f} % "
              f"of steps > 25 % BW)" if n in a["mean_abs_bw_pct"] else "")
        parts.append(f"{n[7:]} {a['mean_abs'][n]:.0f} {unit}{bw}, "
                     f"{100 * a['share_at_cap'][n]:.0f} % at cap")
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
        if "cost_ratio" in a:
            tasks = "; ".join(f"{k}: {pm(v)}" for k, v in a["per_task_ratio"].items())
            pend.append(f"| {name} | {tasks} | {pm(a['abs_final_angle_error_deg'], '{:.2f}')} "
                        f"| {pm(a['abs_final_velocity'], '{:.3f}')} | {runs} | {budget} |")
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
                "[deg] | mean abs final velocity [rad/s] | runs (seeds) | steps, training wall "
                "per run |", "| --- | --- | --- | --- | --- | --- |", *pend, ""]
    if gait:
        out += ["| configuration | episodes at the time limit | gait cycles | mean joint RMSE "
                "[deg] | torque RMSE [N m] | OCP of the same model, full cycle [deg / N m] | target "
                "met; steps to it | assist (pelvis residual actuators) | runs (seeds) | steps, "
                "training wall per run |",
                "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
                *gait, ""]
    return "\n".join(out)


def _figures(folder, items):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("  (figures skipped: matplotlib is not installed; pip install matplotlib)")
        return
    result, records, config, run_dir = items[0]
    if "cost" in records[0]:
        _pendulum_figure(plt, folder, records, config)
    else:
        _gait_figure(plt, folder, records, config, result)
    plot_learning_curves([d for _, _, _, d in items], os.path.join(folder, "learning_curves.png"),
                         labels=[f"seed {r['seed']}" for r, _, _, _ in items])


def _pendulum_figure(plt, folder, records, config):
    n = len(records)
    fig, axes = plt.subplots(2, n, figsize=(max(4 * n, 6.5), 6), squeeze=False)
    for k, r in enumerate(records):
        tr, sol = r["trajectory"], r["ocp"]
        ax = axes[0, k]
        ax.plot(np.r_[0, tr["t"]], np.degrees(np.r_[r["task"]["q_ini"], tr["q"]]), label="agent")
        ax.plot(sol.t, np.degrees(sol.x[:, 0]), "--", label="OCP (fixed final time)")
        ax.set_title(f"{math.degrees(r['task']['q_ini']):.0f} -> "
                     f"{math.degrees(r['task']['q_fin']):.0f} deg: cost {r['cost']:.3f} / "
                     f"{sol.cost:.3f}", fontsize=9)
        ax.set_ylabel("q [deg]")
        ax.legend(fontsize=8)
        ax = axes[1, k]
        a = np.asarray(tr["action"])
        if "MTG" in config.env_id:
            ax.step(tr["t"], a[:, 1], where="pre", label="agent a_F")
            ax.step(tr["t"], a[:, 2], where="pre", label="agent a_E")
            ax.plot(sol.t, sol.u[:, 2], "--", label="OCP a_F")
            ax.plot(sol.t, sol.u[:, 3], "--", label="OCP a_E")
            ax.set_ylabel("activation")
        else:
            ax.step(tr["t"], a[:, 0], where="pre", label="agent M_z")
            ax.plot(sol.t, sol.u[:, 1], "--", label="OCP M_z")
            ax.set_ylabel("torque [N m]")
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=8)
    fig.suptitle(f"{config.name}: agent (deterministic) and the OCP's optimum of the same task",
                 fontsize=10 if n == 1 else 12)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "trajectories.png"), dpi=90)
    plt.close(fig)


def _gait_figure(plt, folder, records, config, result):
    from ..rl.envs import make_base_env

    best = max(records, key=lambda r: r["length"])
    tr = best["trajectory"]
    env = make_base_env(config, evaluation=True)  # the run's own model and MTG table
    base = env.unwrapped
    names = [base.model.joint(j).name for j in range(base.model.njnt)]
    joints = [j for j in names if j not in ("pelvis_tx", "pelvis_ty")]
    ocp = _gait_ocp(env, "MTG" if base.n_mtg else "TD")
    env.close()
    fig, axes = plt.subplots(len(joints) // 2 + len(joints) % 2, 2, figsize=(11, 10),
                             squeeze=False)
    t = tr["t"]
    in_cycle = tr["ref_index"] * base.dt  # time into the reference cycle at each step
    for k, j in enumerate(joints):
        ax = axes.flat[k]
        c = names.index(j)
        ax.plot(t, np.degrees(tr["qpos"][:, c]), label="agent")
        ax.plot(t, np.degrees(tr["qpos_ref"][:, c]), "k:", label="reference")
        ax.plot(t, np.degrees(np.interp(in_cycle, ocp.time, ocp.q[:, c])), "--",
                color="tab:orange", lw=0.8, label=f"OCP ({ocp.model})")
        ax.set_xlim(t[0], max(t[-1], t[0] + 1e-3))
        ax.set_title(j, fontsize=9)
        ax.set_ylabel("deg")
    axes.flat[0].legend(fontsize=8)
    for ax in axes.flat[len(joints):]:
        ax.axis("off")
    fig.suptitle(f"{config.name}: longest evaluation episode ({best['length']} steps) beside "
                 "the reference and the OCP's tracking solution")
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "rollout.png"), dpi=90)
    plt.close(fig)


def plot_learning_curves(run_dirs, path, labels=None, metrics=None):
    """Learning curves (eval.csv) of runs on the same axes; returns the path or None."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    labels = labels or [os.path.basename(d) for d in run_dirs]
    curves, kept = [], []  # runs without an eval.csv (or an empty one) are left out
    for d, lab in zip(run_dirs, labels):
        f = os.path.join(d, "eval.csv")
        if not os.path.exists(f):
            continue
        with open(f) as fh:
            rows = list(csv.DictReader(fh))
        if rows:
            curves.append({k: np.array([float(r[k]) for r in rows]) for k in rows[0]})
            kept.append(lab)
    labels = kept
    if not curves:
        return None
    if metrics is None:
        metrics = [m for m in ("return", "cost", "full_fraction",
                               "mean_joint_tracking_rmse_deg", "length") if m in curves[0]]
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.2 * len(metrics), 3.4), squeeze=False)
    # one colour per configuration (the label before " seed"), one line per run
    configs = list(dict.fromkeys(lab.split(" seed")[0] for lab in labels))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, m in zip(axes[0], metrics):
        shown = set()
        for c, lab in zip(curves, labels):
            if m in c:
                cfg = lab.split(" seed")[0]
                colour = colours[configs.index(cfg) % len(colours)]
                ax.plot(c["timesteps"], c[m], marker=".", color=colour, lw=1,
                        label=(cfg if len(configs) > 1 else lab) if cfg not in shown
                        or len(configs) == 1 else None)
                shown.add(cfg)
        ax.set_xlabel("env steps")
        ax.set_title(m, fontsize=9)
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
