"""Tracking with the contact model beside tracking with prescribed GRF: ``mtg-envs track-contact``.

For each model (TD; MTG with Table 3; MTG with a fitted table, ``--fitted-table``) and
each window (the thesis' 80 % of subject01's right gait cycle, and the full cycle), the
tracking OCP is solved twice on the same mesh and scheme: with the measured GRF as loads
(the thesis' problem) and with the smooth contact (:mod:`mtg_envs.contact`: no GRF
given, the pelvis residuals zero, the GRF tracked). Writes ``results.json`` (one row per
solve: coordinate RMSE, torque RMSE, GRF RMSE in % body weight, pelvis errors, the
largest path-constraint residual, iterations, setup and solve time, success) and
``tables.md``; a failed solve is flagged, never reported as a result.
"""

from __future__ import annotations

import json
import os
import time

import mujoco

from ..assets_path import asset_path
from ..data import subject01_trial

MODELS = ("TD", "MTG", "MTG-fitted")
WINDOWS = {"thesis": 0.8, "cycle": 1.0}


def _row(model, window, grf, res, wall):
    s = res.summary()
    return {"model": model, "window": window, "grf": grf, "success": res.success,
            "status": res.status, "iterations": s["iterations"],
            "setup_s": round(s["setup_s"], 2), "solve_s": round(s["solve_s"], 2),
            "wall_s": round(wall, 2), "mean_q_rmse_deg": res.mean_q_rmse_deg,
            "q_rmse_deg": res.q_rmse_deg, "mean_tau_rmse_Nm": res.mean_tau_rmse,
            "grf_rmse_bw": res.grf_rmse_bw, "pelvis_rmse_m": res.pelvis_rmse_m,
            "pelvis_tilt_rmse_deg": res.pelvis_tilt_rmse_deg,
            "max_path_residual": s["max_path_residual"]}


def run_contact_tracking(out_dir="out/track_contact", models=MODELS, windows=tuple(WINDOWS),
                         scheme="trapezoidal", fitted_table=None) -> list:
    """Solve every (model, window, grf) study; returns the rows written to results.json."""
    from ..ocp.tracking import track

    if "MTG-fitted" in models and not fitted_table:
        raise ValueError("model MTG-fitted needs fitted_table (mtg-envs fit-mtg writes "
                         "out/fit_mtg/tables/hat2d-outside-cycle.json)")
    os.makedirs(out_dir, exist_ok=True)
    trial = subject01_trial()
    rows = []
    for window in windows:
        cycle = trial.gait_cycle("calcn_r", fraction=WINDOWS[window])
        for model in models:
            kind = "TD" if model == "TD" else "MTG"
            xml = "hat2d.xml" if kind == "TD" else "hat2d_mtg.xml"
            mj = mujoco.MjModel.from_xml_path(asset_path(xml))
            extra = {} if kind == "TD" else {
                "mtg_params": fitted_table if model == "MTG-fitted" else "hat2d"}
            for grf in ("prescribed", "contact"):
                print(f"track-contact: {model}, {window} window, {grf} GRF ...", flush=True)
                t0 = time.perf_counter()
                res = track(cycle, mj, kind, scheme=scheme, grf=grf, **extra)
                row = _row(model, window, grf, res, time.perf_counter() - t0)
                rows.append(row)
                grf_txt = ("" if row["grf_rmse_bw"] is None else " GRF " + ", ".join(
                    f"{k} {v:.1f}" for k, v in row["grf_rmse_bw"].items()) + " % BW")
                print(f"  {'ok' if row['success'] else 'FAILED (' + row['status'] + ')'}: "
                      f"{row['mean_q_rmse_deg']:.2f} deg, {row['mean_tau_rmse_Nm']:.2f} N m,"
                      f"{grf_txt}; {row['iterations']} it, {row['solve_s']:.1f} s solve",
                      flush=True)
    with open(os.path.join(out_dir, "results.json"), "w") as f:
        json.dump({"scheme": scheme, "fitted_table": fitted_table, "rows": rows}, f, indent=1)
    with open(os.path.join(out_dir, "tables.md"), "w") as f:
        f.write(tables_markdown(rows))
    print(f"wrote {out_dir}/results.json, {out_dir}/tables.md")
    return rows


def tables_markdown(rows) -> str:
    head = ("| model | window | GRF | success | q RMSE deg | tau RMSE N m | GRF RMSE % BW "
            "(r x/z, l x/z) | pelvis tx/ty cm | iterations | setup s | solve s |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    for r in rows:
        g = r["grf_rmse_bw"]
        grf = "given" if g is None else " / ".join(f"{v:.1f}" for v in g.values())
        p = r["pelvis_rmse_m"] or {}
        lines.append(f"| {r['model']} | {r['window']} | {r['grf']} | "
                     f"{'yes' if r['success'] else 'NO'} | {r['mean_q_rmse_deg']:.2f} | "
                     f"{r['mean_tau_rmse_Nm']:.2f} | {grf} | "
                     f"{100 * p.get('pelvis_tx', 0):.1f} / {100 * p.get('pelvis_ty', 0):.1f} | "
                     f"{r['iterations']} | {r['setup_s']:.1f} | {r['solve_s']:.1f} |")
    return head + "\n".join(lines) + "\n"
