"""The tracking optimum as a feedback controller in a gait env: ``mtg-envs control-gait``.

Builds :class:`mtg_envs.control.CycleLQR` around the periodic contact-tracking optimum of
the env's own cycle (walking, subject01: TD ``GaitTrackTorque-v1``, MTG
``GaitTrackMTG-v1``; running, subject02: ``GaitRunTorque-v1``, ``GaitRunMTG-v1``; MTGs
with Table 3 or a fitted table; smooth contact, no assist) and plays seeded 1000-step
episodes:

* open loop: the optimum's controls alone (the nominal actions by reference frame),
  how long the joint angles stay within 5 deg (RMS over the joints) of the reference;
* feedback: the share of full episodes and the joint-angle RMSE (thesis eq. 9, the
  mean over the 7 joints) of each episode.

Writes ``DIR/results.json`` and ``DIR/episodes.png`` (joint angles of the first
feedback episode against the reference).
"""

from __future__ import annotations

import json
import math
import os
import time

import numpy as np

MODELS = ("TD", "MTG", "MTG-fitted")
#: The env ids by motion: (torque-driven, MTG-driven).
MOTIONS = {"walking": ("mtg_envs/GaitTrackTorque-v1", "mtg_envs/GaitTrackMTG-v1"),
           "running": ("mtg_envs/GaitRunTorque-v1", "mtg_envs/GaitRunMTG-v1")}
DRIFT_DEG = 5.0


def _env(model, fitted_table, motion="walking", initial_activation="zero",
         reset_on_ground=False):
    import gymnasium as gym

    import mtg_envs  # noqa: F401

    torque_id, mtg_id = MOTIONS[motion]
    if model == "TD":
        return gym.make(torque_id, reset_on_ground=reset_on_ground)
    table = fitted_table if model == "MTG-fitted" else "hat2d"
    return gym.make(mtg_id, mtg_params=table, initial_activation=initial_activation,
                    reset_on_ground=reset_on_ground)


def open_loop_drift(env, ctrl, seeds, steps=500):
    """Seconds each seeded episode's open-loop replay stays within DRIFT_DEG (list)."""
    from ..envs.gait_track import JOINTS

    base = env.unwrapped
    cols = [base.model.joint(j).qposadr[0] for j in JOINTS]
    out = []
    for seed in seeds:
        env.reset(seed=int(seed))
        n = 0
        for n in range(1, steps + 1):
            _, _, terminated, truncated, _ = env.step(ctrl.nominal()[1])
            err = base.data.qpos[cols] - base.ref.q_at(base._step_index)[cols]
            if terminated or truncated or math.degrees(np.sqrt(np.mean(err ** 2))) > DRIFT_DEG:
                break
        out.append(n * base.dt)
    return out


def run_control_gait(out_dir, model="TD", fitted_table=None, episodes=10, seed=1000,
                     plot=True, motion="walking", initial_activation="zero",
                     excitation_margin=0.0, reset_on_ground=False, ocp_weights=None):
    from ..control import CycleLQR
    from ..rl.evaluation import run_episodes, summarise

    os.makedirs(out_dir, exist_ok=True)
    env = _env(model, fitted_table, motion, initial_activation, reset_on_ground)
    env.reset(seed=seed)
    print(f"control-gait: {model}, {motion}: periodic contact-tracking OCP of the env's cycle, then "
          f"TVLQR ...", flush=True)
    t0 = time.perf_counter()
    ctrl = CycleLQR.from_ocp(env, excitation_margin=excitation_margin, ocp_weights=ocp_weights)
    build_s = time.perf_counter() - t0
    res = ctrl.result
    print(f"  OCP {res.mean_q_rmse_deg:.2f} deg from the reference ({res.solution.iterations} "
          f"it, {ctrl.stats['ocp_s']:.1f} s); linearisation {ctrl.stats['linearize_s']:.1f} s, "
          f"Riccati {ctrl.stats['riccati_sweeps']} sweeps", flush=True)
    seeds = list(range(seed, seed + episodes))
    drift = open_loop_drift(env, ctrl, seeds)
    t1 = time.perf_counter()
    records = run_episodes(ctrl, env, episodes, seed=seed)
    play_s = time.perf_counter() - t1
    summary = summarise(records)
    per_episode = [{"seed": r["seed"], "full": r["full"], "length": r["length"],
                    "termination": r.get("termination"),
                    "mean_joint_rmse_deg": float(np.mean(
                        list(r["tracking_rmse_deg"].values())))} for r in records]
    full_rmse = [e["mean_joint_rmse_deg"] for e in per_episode if e["full"]]
    out = {"model": model, "motion": motion, "env": env.spec.id, "fitted_table": fitted_table,
           "initial_activation": initial_activation if model != "TD" else None,
           "excitation_margin": excitation_margin if model != "TD" else None,
           "reset_on_ground": reset_on_ground,
           "ocp_weights": list(ocp_weights) if ocp_weights is not None else None,
           "controller": "periodic TVLQR around the periodic contact-tracking optimum",
           "ocp_mean_q_rmse_deg": res.mean_q_rmse_deg, "ocp_success": res.success,
           "ocp_iterations": res.solution.iterations, "ocp_solve_s": res.solution.solve_s,
           "build_s": build_s, **ctrl.stats,
           "seeds": seeds, "episodes": episodes, "play_s": play_s,
           "full_fraction": summary["full_fraction"],
           "mean_joint_rmse_deg_full": float(np.mean(full_rmse)) if full_rmse else None,
           "max_joint_rmse_deg_full": float(np.max(full_rmse)) if full_rmse else None,
           "open_loop_within_5deg_s": {"mean": float(np.mean(drift)),
                                       "min": float(np.min(drift)),
                                       "max": float(np.max(drift))},
           "summary": summary, "per_episode": per_episode}
    with open(os.path.join(out_dir, "results.json"), "w") as f:
        json.dump(out, f, indent=1, default=float)
    if plot:
        _plot(records[0], env, os.path.join(out_dir, "episodes.png"), model, motion)
    rm = out["mean_joint_rmse_deg_full"]
    print(f"  open loop within {DRIFT_DEG:g} deg for {out['open_loop_within_5deg_s']['mean']:.2f} s "
          f"(mean of {episodes}); feedback: {100 * out['full_fraction']:.0f} % full "
          f"{env.spec.max_episode_steps}-step episodes"
          + (f", {rm:.2f} deg mean joint RMSE (full ones)" if rm is not None else ""))
    print(f"wrote {out_dir}/results.json" + (", episodes.png" if plot else ""))
    return out


def _plot(record, env, path, model, motion="walking"):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..envs.gait_track import JOINTS

    base = env.unwrapped
    tr = record["trajectory"]
    fig, axes = plt.subplots(len(JOINTS), 1, figsize=(8, 11), sharex=True)
    for ax, j in zip(axes, JOINTS):
        c = base.model.joint(j).qposadr[0]
        ax.plot(tr["t"], np.degrees(tr["qpos_ref"][:, c]), "k--", lw=1, label="reference")
        ax.plot(tr["t"], np.degrees(tr["qpos"][:, c]), lw=1.2, label="TVLQR")
        ax.set_ylabel(f"{j}\n(deg)", fontsize=8)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"{model}, {motion}: TVLQR around the contact-tracking optimum, seed "
                 f"{record['seed']} ({'full' if record['full'] else 'fell'})")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
