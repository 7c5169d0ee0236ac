"""Predictive walking of one model: ``mtg-envs predict-gait``.

Solves :func:`mtg_envs.ocp.predictive.predict` for TD, MTG (Table 3) or MTG with a
fitted table, and writes to ``DIR``: ``results.json`` (``model``, ``success``,
``mean_q_rmse_deg`` against subject01's measured cycle, ``solve_s``, ``iterations``,
``stride_duration_s`` and the rest of the summary), ``prediction.sto`` (the predicted
full cycle's coordinates, rad and m, and each foot's GRF, N, OpenSim axes; readable by
OpenSim's Storage), and ``prediction.png`` (predicted against measured joint angles and
vertical GRF over the cycle, as the thesis' Figures 21-22). A failed solve is written
with ``success: false`` and said so, never reported as a prediction.

``starts`` (a multi-start; the problem is not convex): ``"tracking"`` starts from the
contact tracking of the half cycle, ``"td"`` (MTG models) from the TD prediction, its
activations derived from its torques. Of the starts that converge, the one with the lowest
cost is the prediction (the objective decides, not the distance to the measured gait);
``results.json["starts"]`` lists each start's cost and figures.
"""

from __future__ import annotations

import json
import os

import mujoco
import numpy as np

from ..assets_path import asset_path
from ..data import subject01_trial

MODELS = ("TD", "MTG", "MTG-fitted")
STARTS = ("tracking", "td")


def check_starts(model, starts) -> tuple:
    """The starts of a multi-start, checked (``ValueError`` naming the bad one)."""
    starts = tuple(dict.fromkeys(starts))  # in order, once each
    for s in starts:
        if s not in STARTS:
            raise ValueError(f"unknown start {s!r}: one of {', '.join(STARTS)}")
    if not starts:
        raise ValueError("no start given: one or more of " + ", ".join(STARTS))
    if model == "TD" and "td" in starts:
        raise ValueError("the start 'td' (from the TD prediction) is for the MTG models; "
                         "TD starts from the tracking")
    return starts


def run_predict_gait(out_dir, model="TD", fitted_table=None, speed=None,
                     duration_bounds=None, mesh_intervals=None, plot=True,
                     starts=("tracking",)):
    from ..ocp import predictive

    kind = "TD" if model == "TD" else "MTG"
    starts = check_starts(model, starts)
    mj = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml" if kind == "TD" else
                                                 "hat2d_mtg.xml"))
    bounds = duration_bounds or predictive.DURATION_BOUNDS
    intervals = mesh_intervals or predictive.MESH_INTERVALS
    predictive.check_request(mj, kind, 1.0 if speed is None else speed, bounds, intervals,
                             "trapezoidal")
    os.makedirs(out_dir, exist_ok=True)
    trial = subject01_trial()
    table = fitted_table if model == "MTG-fitted" else "hat2d"
    tried = []
    for start in starts:
        print(f"predict-gait: {model}, half cycle of {intervals} intervals, duration "
              f"{bounds[0]:g}-{bounds[1]:g} s (guess: "
              + ("the contact tracking" if start == "tracking" else "the TD prediction")
              + ") ...", flush=True)
        guess, guess_s = None, None
        if start == "td":
            td = predictive.predict(trial, mujoco.MjModel.from_xml_path(asset_path(
                "hat2d.xml")), "TD", speed=speed, duration_bounds=bounds,
                mesh_intervals=intervals)
            if not td.success:
                print(f"  the TD prediction failed ({td.status}): start 'td' skipped")
                tried.append((start, None, None))
                continue
            guess, guess_s = td, td.setup_s + td.solve_s
        res = predictive.predict(trial, mj, kind, mtg_params=table, speed=speed,
                                 duration_bounds=bounds, mesh_intervals=intervals,
                                 guess=guess)
        tried.append((start, res, guess_s))
        if len(starts) > 1:
            print(f"  start {start!r}: " + (f"cost {res.extra['cost']:.5g}, "
                  f"{res.mean_q_rmse_deg:.1f} deg, {res.iterations} it" if res.success
                  else f"FAILED ({res.status})"), flush=True)
    done = [(s, r) for s, r, _ in tried if r is not None]
    if not done:
        raise RuntimeError("no start gave a solve: nothing to report")
    ok = [(s, r) for s, r in done if r.success]
    chosen, res = min(ok or done, key=lambda sr: sr[1].extra["cost"])
    summary = {**res.summary(), "model": model, "start": chosen,
               "starts": [{"start": s, "success": bool(r and r.success),
                           "cost": None if r is None else float(r.extra["cost"]),
                           "mean_q_rmse_deg": None if r is None else r.mean_q_rmse_deg,
                           "iterations": None if r is None else r.iterations,
                           "solve_s": None if r is None else r.solve_s,
                           "guess_s": g}  # the TD prediction's setup and solve, s
                          for s, r, g in tried]}
    with open(os.path.join(out_dir, "results.json"), "w") as f:
        json.dump(summary, f, indent=1)
    write_sto(os.path.join(out_dir, "prediction.sto"), res, mj)
    if plot:
        plot_prediction(res, os.path.join(out_dir, "prediction.png"), model)
    if res.success:
        print(f"  ok: {summary['mean_q_rmse_deg']:.1f} deg mean joint-angle RMSE against the "
              f"measured cycle; stride {res.stride_duration_s:.2f} s (measured "
              f"{res.measured_stride_duration_s:.2f}), {res.stride_length_m:.2f} m; "
              f"{res.iterations} it, {res.solve_s:.1f} s solve")
    else:
        print(f"  FAILED ({res.status}): no prediction; the figures are where IPOPT stopped")
    print(f"wrote {out_dir}/results.json, prediction.sto" + (", prediction.png" if plot else ""))
    return summary


def write_sto(path, res, model):
    """The predicted cycle as an OpenSim Storage: the trial's coordinate names and signs
    (the MJCF's coordinate map), rad and m, then each foot's GRF in OpenSim's axes, N."""
    from ..data.storage import write_storage
    from ..models.osim_to_mjcf import R_WORLD
    from ..models.planar import coordinate_map

    cmap = coordinate_map(model)
    labels = [cmap[n][0] for n in res.coordinate_names]
    values = [res.q * np.array([cmap[n][1] for n in res.coordinate_names], float)]
    for k, foot in enumerate(res.feet):
        labels += [f"{foot}_ground_force_v{a}" for a in "xyz"]
        values.append(res.grf[:, k] @ R_WORLD)  # the model's axes back to OpenSim's
    write_storage(path, res.time, np.hstack(values), labels,
                  title=f"mtg_envs predicted gait ({res.model})")


def plot_prediction(res, path, label):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..ocp.tracking import TABLE_JOINTS

    cycle = 100 * res.time / res.time[-1]
    shown = ("pelvis_tilt",) + TABLE_JOINTS
    fig, axes = plt.subplots(3, 3, figsize=(12, 9), sharex=True)
    for ax, name in zip(axes.flat, shown):
        k = res.coordinate_names.index(name)
        ax.plot(cycle, np.degrees(res.q_measured[:, k]), "k--", label="measured (subject01)")
        ax.plot(cycle, np.degrees(res.q[:, k]), label=f"predicted ({label})")
        err = res.pelvis_tilt_rmse_deg if name == "pelvis_tilt" else res.q_rmse_deg[name]
        ax.set_title(f"{name} (RMSE {err:.1f} deg)", fontsize=9)
        ax.set_ylabel("deg")
    ax = axes.flat[-1]
    bw = res.extra["body_weight"]
    ax.plot(cycle, res.grf_measured[:, 0, 2] / bw, "k--")
    ax.plot(cycle, res.grf[:, 0, 2] / bw)
    ax.set_title(f"{res.feet[0]} vertical GRF", fontsize=9)
    ax.set_ylabel("body weights")
    for ax in axes[-1]:
        ax.set_xlabel("% gait cycle (right heel strike)")
    axes.flat[0].legend(fontsize=8)
    fig.suptitle(f"predicted walking, {label}: mean joint-angle RMSE "
                 f"{res.mean_q_rmse_deg:.1f} deg, stride {res.stride_duration_s:.2f} s "
                 f"(measured {res.measured_stride_duration_s:.2f} s)"
                 + ("" if res.success else f"  [FAILED: {res.status}]"))
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
