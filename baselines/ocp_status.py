"""What the CasADi optimal-control baseline reproduces so far (issue 5 is in progress).

Runs the pendulum's four simulations (both models, Hermite-Simpson, 50 intervals) and
the torque-driven and MTG-driven (cost function B, no passive elements or damping)
tracking of subject01's full right gait cycle, and prints them beside the thesis'
Tables 11-13. Writes ``out/ocp_status.json``. The MTG solve takes minutes here.

Usage: ``MTG_ENVS_DATA=... python baselines/ocp_status.py [--skip-mtg] [--scheme S]``
"""

import argparse
import json
import os
import time

import mujoco

from mtg_envs.assets_path import asset_path
from mtg_envs.data import subject01_trial
from mtg_envs.ocp import predict, track
from mtg_envs.ocp.thesis_tables import TABLE11_Q, TABLE12_TAU, TABLE13
from mtg_envs.ocp.tracking import TABLE_JOINTS, TrackingData, capacity_shortfall


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--skip-mtg", action="store_true", help="skip the (slow) MTG tracking")
    ap.add_argument("--scheme", default="trapezoidal", help="tracking collocation scheme")
    ap.add_argument("--out", default="out/ocp_status.json")
    args = ap.parse_args()
    out = {"pendulum": {}, "tracking": {}}
    print("Pendulum (Table 1), Hermite-Simpson, 50 intervals, best of 5 starts")
    print(f"{'sim':4s} {'model':5s} {'status':16s} {'cost':>9s} {'T [s]':>7s} {'iter':>5s} "
          f"{'solve [s]':>9s}")
    for sim in ("I", "II", "III", "IV"):
        for kind in ("TD", "MTG"):
            s = predict(kind, sim)
            out["pendulum"][f"{sim}/{kind}"] = {**s.summary(), "starts": s.extra["starts"]}
            print(f"{sim:4s} {kind:5s} {s.status:16s} {s.cost:9.4f} {s.T:7.3f} "
                  f"{s.iterations:5d} {s.solve_s:9.3f}", flush=True)
    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    cycle = subject01_trial().gait_cycle("calcn_r")
    short = capacity_shortfall(TrackingData(cycle, model))
    out["mtg_capacity_shortfall"] = short
    print("\nTable 3 MTGs at full activation on the experimental motion vs the ID torques:")
    for j, r in short.items():
        why = (f"mostly the {r['mtg']} (mean fA {r['fA']:.2f}, fV {r['fV']:.2f})"
               if r["mtg"] else "")
        print(f"  {j:18s} short in {100 * r['frames_short']:5.1f}% of frames, RMS "
              f"{r['rms_shortfall']:5.1f} N m, max {r['max_shortfall']:5.1f} N m {why}")
    kinds = ("TD",) if args.skip_mtg else ("TD", "MTG")
    for kind in kinds:
        t0 = time.perf_counter()
        print(f"\ntracking {kind} ({args.scheme}) ...", flush=True)
        res = track(cycle, model, kind, cost="B", scheme=args.scheme, max_iter=3000)
        s = res.solution
        out["tracking"][kind] = res.summary()
        print(f"{kind}: {s.status}, {s.iterations} iterations, setup {s.setup_s:.2f} s, "
              f"solve {s.solve_s:.2f} s (thesis: {TABLE13[kind]['iterations']} iterations, "
              f"{TABLE13[kind]['time_s']} s); wall {time.perf_counter() - t0:.1f} s")
        head = " ".join(f"{j[:9]:>9s}" for j in TABLE_JOINTS) + f" {'mean':>7s}"
        print(f"{'':14s} {head}")
        ours_q = [res.q_rmse_deg[j] for j in TABLE_JOINTS] + [res.mean_q_rmse_deg]
        ours_t = [res.tau_rmse[j] for j in TABLE_JOINTS] + [res.mean_tau_rmse]
        for label, row in (("q [deg] ours", ours_q), ("q [deg] thesis", TABLE11_Q[kind]),
                           ("tau [Nm] ours", ours_t), ("tau [Nm] thesis", TABLE12_TAU[kind])):
            print(f"{label:14s} " + " ".join(f"{v:9.2f}" for v in row[:-1]) + f" {row[-1]:7.2f}")
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=2)
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
