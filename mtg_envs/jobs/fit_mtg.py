"""Job ``mtg-envs fit-mtg``: subject-specific MTG parameters, cross-validated by tracking.

Identifies MTG parameters from a trial's ID torques (:mod:`mtg_envs.mtg.identify`) on
one stretch of data and tests them on another with the MTG tracking OCP (cost B), beside
Table 3's parameters and the torque-driven model on the same window. Splits (what is
fitted on what; the tracked window is the trial's first right gait cycle):

* ``outside-cycle``: every joint, both legs sharing parameters, on the frames outside
  the tracked window; every tracked joint is held out.
* ``left-leg``: the left hip, knee and ankle over the whole trial, the lumbar on the
  frames outside the window; held out: the right leg (the left leg and, as a check, the
  lumbar are reported in-sample too).
* ``cycle``: in-sample, the tracked window itself (what a fit to the test would give).

Writes ``<out>/tables/hat2d-<split>.json`` (the fitted tables: derived from the data, so
not for committing), ``identification.json`` (every fitted parameter with its prior,
range and source; shortfalls), ``results.json`` and ``results.md`` (tracking figures),
and the figures ``curves_<split>.png`` and ``tracking.png``.
"""

from __future__ import annotations

import json
import os
import time

import mujoco
import numpy as np

from ..assets_path import asset_path
from ..mtg import HAT2D, save_table
from ..mtg.identify import TorqueSamples, identify, joint_group, shortfall

SPLITS = ("outside-cycle", "left-leg", "cycle")
LEFT_LEG = ("hip_flexion_l", "knee_angle_l", "ankle_angle_l")
RIGHT_LEG = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r")


def trial_samples(trial, model, mtgs=HAT2D):
    """:class:`TorqueSamples` of every frame of ``trial`` on ``model``'s joints."""
    from ..ocp.tracking import TrackingData

    d = TrackingData(trial, model, mtgs)
    return TorqueSamples.from_model_coordinates(
        mtgs, d.q[:, d.hat_dofs], d.qdot[:, d.hat_dofs], d.tau[:, d.hat_tau_cols], trial.time)


def in_window(samples: TorqueSamples, window):
    """Which frames of ``samples`` lie in ``window`` = (t0, t1), s (ends included)."""
    return (samples.time >= window[0] - 1e-9) & (samples.time <= window[1] + 1e-9)


def split_samples(samples: TorqueSamples, window, split: str):
    """(identification samples, held-out joints, words) of one split."""
    t0, t1 = window
    inside = in_window(samples, window)
    joints = samples.joint_names
    if split == "outside-cycle":
        return (samples.select(~inside), joints,
                f"all joints, frames outside {t0:.2f}-{t1:.2f} s")
    if split == "left-leg":
        lumbar = [j for j in joints if joint_group(j) == "lumbar_extension"]
        part = [samples.only_joints(LEFT_LEG)]
        if lumbar:
            part.append(samples.select(~inside).only_joints(lumbar))
        return (TorqueSamples.concat(*part), RIGHT_LEG,
                f"left hip/knee/ankle over the whole trial, lumbar outside {t0:.2f}-{t1:.2f} s")
    if split == "cycle":
        return samples.select(inside), (), f"the tracked window {t0:.2f}-{t1:.2f} s itself"
    raise ValueError(f"unknown split {split!r}; choose from {SPLITS}")


def run_fit_mtg(out_dir="out/fit_mtg", splits=SPLITS, a_max=0.9, track_window=True,
                plots=True, trial=None, xml_file="hat2d.xml", ranges="hat2d",
                weights=None) -> dict:
    """Identify on each split, track the window with each table; see the module docstring.

    ``ranges``: the identification's ranges file (a bundled name, e.g. ``hat2d-fast``
    for running, or a path); ``weights``: the MTG tracking's (w1, w2, w3, w4), default
    cost B (thesis Table 6). The TD tracking keeps its own cost (Table 4).
    """
    from ..data import subject01_trial
    from ..mtg.identify import load_ranges
    from ..ocp import track
    from ..ocp.tracking import COST_FUNCTIONS

    ranges = load_ranges(ranges)
    weights = tuple(float(w) for w in (weights or COST_FUNCTIONS["B"]))

    os.makedirs(os.path.join(out_dir, "tables"), exist_ok=True)
    model = mujoco.MjModel.from_xml_path(asset_path(xml_file))
    trial = trial if trial is not None else subject01_trial()
    cycle = trial.gait_cycle("calcn_r")
    window = (float(cycle.time[0]), float(cycle.time[-1]))
    samples = trial_samples(trial, model)
    held_all = samples.select(in_window(samples, window))
    results = {"window_s": list(window), "a_max": a_max, "ranges": ranges.path or ranges.name,
               "mtg_cost_weights": list(weights), "splits": {}, "tracking": {}}
    print(f"fit-mtg: {len(samples)} frames {trial.time[0]:.2f}-{trial.time[-1]:.2f} s; "
          f"tracked window {window[0]:.2f}-{window[1]:.2f} s (first right gait cycle)")

    fits, parts = {}, {}
    for split in splits:
        part, held_joints, words = split_samples(samples, window, split)
        res = identify(part, HAT2D, ranges, a_max=a_max, name=f"hat2d-{split}")
        fits[split], parts[split] = res, (part, words)
        path = save_table(res.table, os.path.join(out_dir, "tables", f"hat2d-{split}.json"),
                          provenance={"identified on": words, "mode": res.mode,
                                      "a_max": a_max, "ranges": res.ranges,
                                      "parameters": res.parameters})
        results["splits"][split] = {
            "identified_on": words, "held_out_joints": list(held_joints), "table": path,
            **res.summary(),
            "short_on_window_prior": shortfall(held_all, HAT2D),
            "short_on_window_fitted": shortfall(held_all, res.table)}
        moved = [r for r in res.parameters if abs(r["fitted"] - r["prior"]) > 1e-6 * max(
            1.0, abs(r["prior"]))]
        print(f"[{split}] identified on {words}: {res.status}, {res.iterations} it, "
              f"{res.solve_s:.2f} s; {len(moved)} of {len(res.parameters)} parameters moved "
              f"from Table 3")
        for r in moved:
            flag = " (at its bound)" if r["at_bound"] else ""
            flag += "" if r["cited"] else " (range not cited)"
            print(f"    {r['group']} {r['kind']} {r['name']}: {r['prior']:.3f} -> "
                  f"{r['fitted']:.3f} in [{r['low']}, {r['high']}]{flag}")
        short = results["splits"][split]["short_on_window_fitted"]
        print("    frames short on the tracked window: " + ", ".join(
            f"{j} {100 * v['frames_short']:.0f} %" for j, v in short.items()))

    if track_window:
        def run(key, kind, params=HAT2D):
            t = time.perf_counter()
            r = track(cycle, model, kind, cost="B", mtg_params=params, max_iter=3000,
                      weights=weights if kind == "MTG" else None)
            s = r.solution
            results["tracking"][key] = {**r.summary(), "iterations": s.iterations,
                                        "solve_s": s.solve_s,
                                        "wall_s": time.perf_counter() - t}
            print(f"[track {key}] {r.status}: {r.mean_q_rmse_deg:.2f} deg, "
                  f"{r.mean_tau_rmse:.2f} N m, {s.iterations} it, solve {s.solve_s:.1f} s")
            return r

        runs = {"TD": run("TD", "TD"), "MTG Table 3": run("MTG Table 3", "MTG")}
        for split in splits:
            runs[f"MTG {split}"] = run(f"MTG {split}", "MTG", fits[split].table)
        for split in splits:
            held = results["splits"][split]["held_out_joints"]
            rec = results["tracking"][f"MTG {split}"]
            rec["held_out_joints"] = held
            if held:
                rec["held_out_q_rmse_deg"] = float(np.mean([rec["q_rmse_deg"][j]
                                                            for j in held]))
                rec["held_out_tau_rmse_Nm"] = float(np.mean([rec["tau_rmse_Nm"][j]
                                                             for j in held]))
        md = _markdown(results, splits)
        with open(os.path.join(out_dir, "results.md"), "w") as f:
            f.write(md)
        print(md)
        if plots:
            _tracking_figure(os.path.join(out_dir, "tracking.png"), runs, window)
    if plots:
        for split in splits:
            part, words = parts[split]
            _curves_figure(os.path.join(out_dir, f"curves_{split}.png"), fits[split], part,
                           held_all, words)
    with open(os.path.join(out_dir, "identification.json"), "w") as f:
        json.dump(results["splits"], f, indent=1)
    with open(os.path.join(out_dir, "results.json"), "w") as f:
        json.dump(results, f, indent=1)
    print(f"wrote {out_dir}/results.json, results.md, identification.json, tables/, figures")
    return results


def _markdown(results, splits) -> str:
    from ..ocp.tracking import COST_FUNCTIONS, TABLE_JOINTS

    head = ("| parameters | identified on | mean q RMSE [deg] | mean tau RMSE [N m] | "
            "held-out joints: q / tau | IPOPT it | solve [s] |\n| --- | --- | --- | --- | "
            "--- | --- | --- |\n")
    rows = []
    for key, words in [("TD", "torque-driven (no MTGs)"), ("MTG Table 3", "literature")] + [
            (f"MTG {s}", results["splits"][s]["identified_on"]) for s in splits]:
        r = results["tracking"][key]
        held = (f"{r['held_out_q_rmse_deg']:.2f} / {r['held_out_tau_rmse_Nm']:.2f}"
                if r.get("held_out_joints") else ("in-sample" if key.endswith("cycle")
                                                  else "-"))
        rows.append(f"| {key} | {words} | {r['mean_q_rmse_deg']:.2f} | "
                    f"{r['mean_tau_rmse_Nm']:.2f} | {held} | {r['iterations']} | "
                    f"{r['solve_s']:.1f} |")
    per = ["", "Per joint, q RMSE [deg] / tau RMSE [N m]:", "",
           "| | " + " | ".join(TABLE_JOINTS) + " |", "| --- |" + " --- |" * len(TABLE_JOINTS)]
    for key, r in results["tracking"].items():
        per.append(f"| {key} | " + " | ".join(
            f"{r['q_rmse_deg'][j]:.2f} / {r['tau_rmse_Nm'][j]:.2f}" for j in TABLE_JOINTS) + " |")
    w = results["window_s"]
    cost = ("cost B" if tuple(results["mtg_cost_weights"]) == COST_FUNCTIONS["B"] else
            "weights (w1, w2, w3, w4) = " + str(tuple(results["mtg_cost_weights"])))
    return (f"MTG tracking ({cost}; TD: Table 4's cost), the trial's first right gait cycle "
            f"({w[0]:.2f}-{w[1]:.2f} s), trapezoidal, one interval per frame; identification "
            f"ranges {os.path.basename(str(results['ranges']))}\n\n" + head + "\n".join(rows) + "\n"
            + "\n".join(per) + "\n")


def _curves_figure(path, res, part: TorqueSamples, held: TorqueSamples, words):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..mtg import active_torque_angle, force_velocity

    groups = []
    for j in part.joint_names:
        if joint_group(j) not in [g for g, _ in groups]:
            groups.append((joint_group(j), j))
    fig, axes = plt.subplots(len(groups), 4, figsize=(15, 3 * len(groups)), squeeze=False)
    for row, (grp, joint) in enumerate(groups):
        cols = [k for k, j in enumerate(part.joint_names) if joint_group(j) == grp]
        for c, (kind, d) in enumerate((("flexor", 1.0), ("extensor", -1.0))):
            ax, axv = axes[row, c], axes[row, 2 + c]
            th = np.linspace(min(part.theta[:, cols].min(), held.theta[:, cols].min()) - 0.3,
                             max(part.theta[:, cols].max(), held.theta[:, cols].max()) + 0.3, 200)
            for table, style, label in ((HAT2D, "--", "Table 3"), (res.table, "-", "fitted")):
                m = getattr(table[joint], kind)
                ax.plot(np.degrees(th), m.tau0 * active_torque_angle(th, m.h, m.k, m.p),
                        "k" + style, label=f"{label}: tau0 fA")
                w = np.linspace(-m.qdot_max, m.qdot_max, 200)  # flexion velocity
                axv.plot(w, m.tau0 * force_velocity(-d * w / m.qdot_max, smooth=True),
                         "k" + style, label=f"{label}: tau0 fV")
            for s, colour, label in ((part, "tab:blue", "identification frames"),
                                     (held, "tab:red", "tracked window")):
                for k in cols:
                    sel = s.tau[:, k] * d > 0
                    ax.plot(np.degrees(s.theta[sel, k]), np.abs(s.tau[sel, k]), ".",
                            color=colour, ms=3, label=label if k == cols[0] else None)
                    axv.plot(s.theta_dot[sel, k], np.abs(s.tau[sel, k]), ".", color=colour,
                             ms=3)
            ax.set_title(f"{grp} {kind}: torque-angle", fontsize=9)
            axv.set_title(f"{grp} {kind}: torque-velocity", fontsize=9)
            ax.set_xlabel("flexion angle [deg]")
            axv.set_xlabel("flexion velocity [rad/s]")
            ax.set_ylabel("torque [N m]")
        axes[row, 0].legend(fontsize=7)
    fig.suptitle(f"MTG capacity at full activation (Table 3 dashed, fitted solid; fV at the "
                 f"fitted peak angle) and |ID torque| of the frames each MTG must produce; "
                 f"identified on {words}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=70)
    plt.close(fig)


def _tracking_figure(path, runs, window):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..ocp.tracking import TABLE_JOINTS

    styles = {"TD": ("tab:blue", "-"), "MTG Table 3": ("tab:red", "-"),
              "MTG outside-cycle": ("tab:green", "-"), "MTG left-leg": ("tab:olive", "--"),
              "MTG cycle": ("tab:purple", ":")}
    ref = runs["TD"]
    fig, axes = plt.subplots(2, len(TABLE_JOINTS), figsize=(20, 6), sharex=True)
    for k, j in enumerate(TABLE_JOINTS):
        qi, ti = ref.coordinate_names.index(j), ref.joint_names.index(j)
        axes[0, k].plot(ref.time, np.degrees(ref.q_exp[:, qi]), "k--", label="experiment")
        axes[1, k].plot(ref.time, ref.tau_exp[:, ti], "k--")
        for key, r in runs.items():
            c, ls = styles.get(key, ("grey", "-"))
            axes[0, k].plot(r.time, np.degrees(r.q[:, qi]), color=c, ls=ls,
                            label=f"{key} ({r.mean_q_rmse_deg:.2f} deg)")
            axes[1, k].plot(r.time, r.tau[:, ti], color=c, ls=ls)
        axes[0, k].set_title(j, fontsize=9)
        axes[1, k].set_xlabel("time [s]")
    axes[0, 0].set_ylabel("coordinate [deg]")
    axes[1, 0].set_ylabel("joint torque [N m]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"Tracking subject01's right gait cycle ({window[0]:.2f}-{window[1]:.2f} s), "
                 "cost B: torque-driven, MTGs with Table 3's and with identified parameters "
                 "(legend: mean coordinate RMSE)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=70)
    plt.close(fig)
