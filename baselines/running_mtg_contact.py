"""Why no fitted-MTG agent runs (issue 19): what the contact asks of the ankle in running.

Subject02's running cycle (``GaitRunMTG-v1``'s, the first right one), its smooth contact,
the periodic contact-tracking OCP that gives the TVLQR (and the DAgger expert) its nominal:

1. The torque-driven optimum (TD, periodic): its joint torques against our inverse
   dynamics' with the measured GRF (the trial has no ID file), and the vertical GRF peaks.
2. The table fitted on the trial's ID (frames outside the cycle, ``hat2d-fast`` ranges,
   as ``mtg-envs fit-mtg --ranges hat2d-fast``) on that optimum's motion: where its
   capacity falls short (``mtg_envs.mtg.identify.shortfall``, activation 1).
3. A table identified on the torques the contact asks for: the TD periodic contact
   optima of cycles 2 and 3 (the env's cycle held out), with the ankle extensors' tau0 and
   qdot_max free beyond the cited ranges (written beside the results, not cited).
4. Each table's periodic, excitation-bounded contact-tracking optimum (the nominal) at
   excitation margins 0, 0.02 and 0.05 under cost B (the env's, Table 6) and cost A
   without its qddot term, and the TVLQR (``mtg_envs.control.CycleLQR``) around the
   margin-0.02 nominals in 10 seeded episodes (seeds 200-209, resets on the floor).

Prints the figures and writes ``out/running_mtg_contact/results.json``.
Usage: ``MTG_ENVS_DATA=... python baselines/running_mtg_contact.py`` (about 10 min here;
the running data are found as ``mtg-envs data`` finds them).
"""

import argparse
import json
import os
import time

import gymnasium as gym
import numpy as np

import mtg_envs  # noqa: F401  (registers the envs)
from mtg_envs.control import CycleLQR
from mtg_envs.data.fetch import subject02_running_trial
from mtg_envs.jobs.fit_mtg import split_samples, trial_samples
from mtg_envs.mtg import HAT2D
from mtg_envs.mtg.identify import TorqueSamples, identify, shortfall
from mtg_envs.ocp import track
from mtg_envs.ocp.tracking import COST_FUNCTIONS, body_weight
from mtg_envs.rl.evaluation import run_episodes
from mtg_envs.rl.feedforward import tracking_ocp

COSTS = {"B": COST_FUNCTIONS["B"], "A, no qddot": COST_FUNCTIONS["A"][:3] + (0.0,)}
MARGINS = (0.0, 0.02, 0.05)
#: The contact table's extra freedom (ours, not cited): the ankle extensors' tau0 up to 3x
#: the cited upper bound of hat2d (231.4 N m), qdot_max up to 4x Table 3's 8 rad/s.
CONTACT_RANGES = {"name": "hat2d-fast-ankle-free", "base": "hat2d-fast",
                  "about": "hat2d-fast with the ankle extensors' tau0 and qdot_max free "
                           "beyond the cited ranges (baselines/running_mtg_contact.py)",
                  "ranges": {"ankle_angle": {"extensor": {
                      "tau0": {"low": 49.4, "high": 694.2, "cited": False,
                               "source": "ours: 3 x hat2d's cited upper bound"},
                      "qdot_max": {"low": 4.0, "high": 32.0, "cited": False,
                                   "source": "ours: Table 3's 8 rad/s x [0.5, 4]"}}}}}


def contact_td(cycle, model):
    """The TD periodic contact-tracking optimum of ``cycle`` and its torque samples."""
    r = track(cycle, model, "TD", grf="contact", periodic=True)
    nq = model.nv
    names, joints = list(r.coordinate_names), list(r.joint_names)
    cq = [names.index(j) for j in HAT2D.joint_names]
    ct = [joints.index(j) for j in HAT2D.joint_names]
    qdot = r.solution.x[:, nq:2 * nq]
    return r, TorqueSamples.from_model_coordinates(HAT2D, r.q[:, cq], qdot[:, cq],
                                                   r.tau[:, ct])


def peaks(r, model):
    """Per joint the torque range (N m), ours against the ID's; vertical GRF peaks (BW)."""
    bw = body_weight(model)
    return {"tau": {j: {"optimum": [float(r.tau[:, k].min()), float(r.tau[:, k].max())],
                        "id": [float(r.tau_exp[:, k].min()), float(r.tau_exp[:, k].max())]}
                    for k, j in enumerate(r.joint_names)},
            "grf_z_peak_bw": {"optimum": (r.grf[:, :, 2].max(0) / bw).tolist(),
                              "measured": (r.grf_exp[:, :, 2].max(0) / bw).tolist()},
            "mean_q_rmse_deg": r.mean_q_rmse_deg, "grf_rmse_bw": r.grf_rmse_bw}


def tvlqr_episodes(env, result, seeds=range(200, 210)):
    ctrl = CycleLQR.from_ocp(env, result=result)
    recs = run_episodes(ctrl, env, len(seeds), seed=seeds[0])
    return {"lengths": [int(x["length"]) for x in recs],
            "terminations": [x.get("termination") for x in recs],
            "full": sum(bool(x["full"]) for x in recs),
            "mean_joint_rmse_deg": [float(np.mean(list(x["tracking_rmse_deg"].values())))
                                    for x in recs]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/running_mtg_contact")
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    t_start = time.perf_counter()
    trial = subject02_running_trial()
    env = gym.make("mtg_envs/GaitRunMTG-v1")
    model, cycle = env.unwrapped.model, env.unwrapped.cycle
    out = {"cycle_s": [float(cycle.time[0]), float(cycle.time[-1])]}

    td, td_samples = contact_td(cycle, model)
    out["td"] = peaks(td, model)
    print(f"1. TD periodic contact optimum: {td.mean_q_rmse_deg:.2f} deg; torque range, N m "
          "(optimum / our ID with the measured GRF):", flush=True)
    for j, v in out["td"]["tau"].items():
        print(f"   {j:17s} {v['optimum'][0]:7.1f} {v['optimum'][1]:6.1f}  /  "
              f"{v['id'][0]:7.1f} {v['id'][1]:6.1f}")
    g = out["td"]["grf_z_peak_bw"]
    print(f"   vertical GRF peak, BW (r, l): optimum {g['optimum'][0]:.2f} {g['optimum'][1]:.2f}, "
          f"measured {g['measured'][0]:.2f} {g['measured'][1]:.2f}")

    samples = trial_samples(trial, model)
    part, _, _ = split_samples(samples, (cycle.time[0], cycle.time[-1]), "outside-cycle")
    tables = {"fitted on the ID (hat2d-fast)": identify(part, HAT2D, "hat2d-fast").table}
    short = shortfall(td_samples, tables["fitted on the ID (hat2d-fast)"])
    out["id_table_short_on_td_optimum"] = short
    print("2. the ID-fitted table on that optimum's motion, at activation 1 (frames short, "
          "max shortfall N m, fV there):")
    for j, v in short.items():
        print(f"   {j:17s} {100 * v['frames_short']:5.1f} % {v['max_shortfall']:7.1f}  "
              f"{v['mtg'] or '-'} fV {v['fV'] if v['fV'] is None else round(v['fV'], 2)}")

    ranges_path = os.path.join(args.out, "ranges-ankle-free.json")
    with open(ranges_path, "w") as f:
        json.dump(CONTACT_RANGES, f, indent=1)
    others = [contact_td(trial.gait_cycle("calcn_r", index=k), model)[1] for k in (1, 2)]
    fit = identify(TorqueSamples.concat(*others), HAT2D, ranges_path)
    tables["fitted on the contact optimum (ankle free)"] = fit.table
    ankle = {r["name"]: r["fitted"] for r in fit.parameters
             if r["group"] == "ankle_angle" and r["kind"] == "extensor"}
    out["contact_table_ankle_extensor"] = ankle
    print(f"3. identified on the TD contact optima of cycles 2 and 3 ({fit.status}): ankle "
          f"extensors tau0 {ankle['tau0']:.1f} N m (cited upper bound 231.4), qdot_max "
          f"{ankle['qdot_max']:.1f} rad/s", flush=True)

    out["nominals"], out["tvlqr"] = {}, {}
    print("4. periodic, excitation-bounded contact-tracking optimum (mean joint RMSE deg, "
          "vertical GRF RMSE % BW r/l), margins " + ", ".join(f"{m:g}" for m in MARGINS))
    for tname, table in tables.items():
        menv = gym.make("mtg_envs/GaitRunMTG-v1", mtg_params=table, reset_on_ground=True)
        for cname, w in COSTS.items():
            row = []
            for m in MARGINS:  # the nominal CycleLQR.from_ocp solves (the agent's expert's)
                r = tracking_ocp(menv, periodic=True, excitation_bounds=True,
                                 excitation_margin=m, weights=w)
                key = f"{tname} | {cname} | {m:g}"
                out["nominals"][key] = {"success": r.success, "status": r.status,
                                        "mean_q_rmse_deg": r.mean_q_rmse_deg,
                                        "grf_rmse_bw": r.grf_rmse_bw}
                row.append(f"{r.mean_q_rmse_deg:5.2f} ({r.grf_rmse_bw['calcn_r_z']:.0f}/"
                           f"{r.grf_rmse_bw['calcn_l_z']:.0f})" + ("" if r.success else " failed"))
                if m == 0.02 and r.success:
                    menv.reset(seed=200)
                    out["tvlqr"][key] = tvlqr_episodes(menv, r)
            print(f"   {tname}, cost {cname}: " + ", ".join(row), flush=True)
    print("   TVLQR around the margin-0.02 nominals, 10 episodes of 1000 steps (seeds 200-209):")
    for key, v in out["tvlqr"].items():
        print(f"   {key}: {v['full']} of 10 full; steps {min(v['lengths'])}-{max(v['lengths'])}; "
              f"ended by {sorted(set(map(str, v['terminations'])))}")
    out["wall_s"] = time.perf_counter() - t_start
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump(out, f, indent=1, default=float)
    print(f"wrote {args.out}/results.json ({out['wall_s'] / 60:.1f} min)")


if __name__ == "__main__":
    main()
