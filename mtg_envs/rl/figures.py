"""Figures of an evaluation: the agent's trajectories beside the OCP's solution of the same
task, and learning curves (``eval.csv``) of runs on the same axes (matplotlib, Agg)."""

from __future__ import annotations

import math
import os

import numpy as np

from ..envs import env_kinds
from .ocp_reference import gait_ocp
from .report import learning_curve

def write_figures(folder, items):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("  (figures skipped: matplotlib is not installed; pip install matplotlib)")
        return
    result, records, config, run_dir = items[0]
    if result["family"] == "pendulum":
        if result.get("task_set", "evaluation tasks") != "evaluation tasks":
            _cost_ratio_figure(plt, folder, items)
            records = records[:4]  # the trajectories of the first four random tasks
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
        if env_kinds(config.env_id)[1] == "MTG":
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


def _cost_ratio_figure(plt, folder, items):
    """Histogram of RL cost / OCP optimum over random tasks, one per run."""
    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    for result, _, _, _ in items:
        ratios = [t["ratio"] for t in result["tasks"]]
        ax.hist(ratios, bins=30, histtype="step", lw=1.2,
                label=f"seed {result['seed']}: mean {np.mean(ratios):.3f}, worst "
                      f"{np.max(ratios):.3f}")
    ax.axvline(1.0, color="k", lw=0.8)
    ax.axvspan(0.98, 1.02, color="tab:green", alpha=0.15, label="within 2 %")
    ax.set_xlabel("RL cost / OCP optimum (fixed horizon)")
    ax.set_ylabel("tasks")
    ax.set_title(f"{items[0][2].name}: {items[0][0]['task_set']}", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "cost_ratios.png"), dpi=90)
    plt.close(fig)


def _gait_figure(plt, folder, records, config, result):
    from .envs import make_base_env

    best = max(records, key=lambda r: r["length"])
    tr = best["trajectory"]
    env = make_base_env(config, evaluation=True)  # the run's own model and MTG table
    base = env.unwrapped
    names = [base.model.joint(j).name for j in range(base.model.njnt)]
    joints = [j for j in names if j not in ("pelvis_tx", "pelvis_ty")]
    ocp = gait_ocp(env, base.model_kind)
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
        rows = learning_curve(d)
        if rows:
            curves.append({k: np.array([float(r[k]) for r in rows]) for k in rows[0]})
            kept.append(lab)
    labels = kept
    if not curves:
        return None
    if metrics is None:
        metrics = [m for m in ("return", "cost", "abs_final_angle_error_deg", "full_fraction",
                               "mean_joint_tracking_rmse_deg", "length") if m in curves[0]]
        if "cost" in metrics:  # a pendulum episode's length is its fixed horizon
            metrics.remove("length")
    # top: against env steps (log: imitation's thousands beside RL's millions); bottom:
    # against the runs' wall time (the imitation's expert solves included)
    fig, axes = plt.subplots(2, len(metrics), figsize=(4.2 * len(metrics), 6.6), squeeze=False)
    # one colour per configuration (the label before " seed"), one line per run
    configs = list(dict.fromkeys(lab.split(" seed")[0] for lab in labels))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for row, (x_key, x_label, scale, log) in enumerate((
            ("timesteps", "env steps", 1.0, True), ("wall_s", "wall time [min]", 1 / 60, False))):
        for ax, m in zip(axes[row], metrics):
            shown = set()
            for c, lab in zip(curves, labels):
                if m in c and x_key in c:
                    cfg = lab.split(" seed")[0]
                    colour = colours[configs.index(cfg) % len(colours)]
                    ax.plot(c[x_key] * scale, c[m], marker=".", color=colour, lw=1,
                            label=(cfg if len(configs) > 1 else lab) if cfg not in shown
                            or len(configs) == 1 else None)
                    shown.add(cfg)
            if log:
                ax.set_xscale("log")
            ax.set_xlabel(x_label)
            ax.set_title(m, fontsize=9)
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
