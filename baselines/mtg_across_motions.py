"""MTG parameters across motions and subjects: fit on one, track the other (issue 19.3).

Fits MTG tables on subject01's walking and subject02's running (each on the frames
outside its first right cycle, ``mtg_envs.mtg.identify``) and on both together, and
tracks each held-out cycle with each table (the MTG tracking OCP with the measured GRF
prescribed, trapezoidal, one interval per frame, each subject on its own converted
model), beside TD and thesis Table 3. A table used on the other subject is scaled to
that subject's body (``mtg_envs.mtg.scaling``, Hof 1996) and, for comparison, used as it
is. The fit on both scales running's torques and velocities to subject01's body first
(its table is subject01's; scaled again for subject02).

Tables: ``walk`` (ranges hat2d), ``run`` (hat2d), ``run-fast`` and ``both-fast``
(hat2d-fast: hat2d plus ranges of the maximal velocities). Costs: Table 6's cost B and
"B, no qddot" (w4 = 0: the tracking terms of the TD cost, Table 4 as read here, plus
the MTGs' adot term). Prints a markdown table (mean joint-angle RMSE deg / torque RMSE
N m) and writes ``out/mtg_across_motions/results.json``.

Usage: ``MTG_ENVS_DATA=... python baselines/mtg_across_motions.py`` (about 10 min here;
the running data are found as ``mtg-envs data`` finds them).
"""

import argparse
import json
import os
import time

import mujoco

from mtg_envs.assets_path import asset_path
from mtg_envs.data import subject01_trial
from mtg_envs.data.fetch import subject02_running_trial
from mtg_envs.jobs.fit_mtg import split_samples, trial_samples
from mtg_envs.models.examples import example_model
from mtg_envs.mtg import HAT2D
from mtg_envs.mtg.identify import TorqueSamples, identify
from mtg_envs.mtg.scaling import BodySize, scale_to_body, similarity_factors
from mtg_envs.ocp import track
from mtg_envs.ocp.tracking import COST_FUNCTIONS

COSTS = {"B": COST_FUNCTIONS["B"], "B, no qddot": COST_FUNCTIONS["B"][:3] + (0.0,)}


def to_body(samples: TorqueSamples, source: BodySize, target: BodySize) -> TorqueSamples:
    """Samples of one subject expressed on another's body (Hof 1996, as the tables)."""
    torque, speed = similarity_factors(source, target)
    return TorqueSamples(samples.joint_names, samples.theta, samples.theta_dot * speed,
                         samples.tau * torque, samples.time)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out/mtg_across_motions")
    ap.add_argument("--costs", nargs="+", default=list(COSTS), choices=list(COSTS))
    args = ap.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)

    subjects = {}
    for key, trial, xml in (("walking", subject01_trial(), asset_path("hat2d_mtg.xml")),
                            ("running", subject02_running_trial(),
                             example_model("subject02-running", "mtg"))):
        model = mujoco.MjModel.from_xml_path(xml)
        cycle = trial.gait_cycle("calcn_r")
        window = (float(cycle.time[0]), float(cycle.time[-1]))
        part, _, _ = split_samples(trial_samples(trial, model), window, "outside-cycle")
        subjects[key] = dict(model=model, cycle=cycle, window=window, fit_on=part,
                             size=BodySize.of_model(model))
        print(f"{key}: {trial.name}, held-out cycle {window[0]:.2f}-{window[1]:.2f} s, "
              f"{len(part)} fitting frames; {subjects[key]['size']}")
    walk, run = subjects["walking"], subjects["running"]

    fits = {}  # name -> (table, the subject whose body it is for)
    t = time.perf_counter()
    fits["walk"] = (identify(walk["fit_on"], HAT2D, "hat2d", name="walk").table, "walking")
    fits["run"] = (identify(run["fit_on"], HAT2D, "hat2d", name="run").table, "running")
    fits["run-fast"] = (identify(run["fit_on"], HAT2D, "hat2d-fast", name="run-fast").table,
                        "running")
    both = TorqueSamples.concat(walk["fit_on"], to_body(run["fit_on"], run["size"],
                                                        walk["size"]))
    fits["both-fast"] = (identify(both, HAT2D, "hat2d-fast", name="both-fast").table,
                         "walking")
    print(f"identified {list(fits)} in {time.perf_counter() - t:.0f} s")

    results = {"costs": {k: list(COSTS[k]) for k in args.costs}, "subjects": {
        k: {"window_s": list(s["window"]), "mass_kg": s["size"].mass,
            "leg_length_m": s["size"].leg_length} for k, s in subjects.items()}, "runs": []}

    def run_one(cycle_key, label, kind, table, cost):
        s = subjects[cycle_key]
        t0 = time.perf_counter()
        r = track(s["cycle"], s["model"], kind, cost="B", mtg_params=table, max_iter=3000,
                  weights=COSTS[cost] if kind == "MTG" else None)
        rec = {"cycle": cycle_key, "table": label, "cost": cost if kind == "MTG" else "Table 4",
               "status": r.status, "q_rmse_deg": r.mean_q_rmse_deg,
               "tau_rmse_Nm": r.mean_tau_rmse, "iterations": r.solution.iterations,
               "wall_s": time.perf_counter() - t0,
               "per_joint_q_rmse_deg": r.summary()["q_rmse_deg"]}
        results["runs"].append(rec)
        print(f"  [{cycle_key} | {label} | {rec['cost']}] {r.status}: "
              f"{rec['q_rmse_deg']:.2f} deg / {rec['tau_rmse_Nm']:.2f} N m, "
              f"{rec['iterations']} it, {rec['wall_s']:.0f} s", flush=True)

    for cycle_key in ("running", "walking"):
        run_one(cycle_key, "TD", "TD", HAT2D, "B")
        for cost in args.costs:
            run_one(cycle_key, "Table 3", "MTG", HAT2D, cost)
            for name, (table, body) in fits.items():
                if body == cycle_key:
                    run_one(cycle_key, name, "MTG", table, cost)
                else:
                    run_one(cycle_key, f"{name} (as is)", "MTG", table, cost)
                    scaled = scale_to_body(table, subjects[body]["size"],
                                           subjects[cycle_key]["size"])
                    run_one(cycle_key, f"{name} (scaled)", "MTG", scaled, cost)

    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump(results, f, indent=1)
    print("\n" + markdown(results, list(fits), args.costs))
    print(f"\nwrote {args.out}/results.json")


def markdown(results, fit_names, costs) -> str:
    """One row per tracked cycle and cost; a table used on the other subject shows
    'as is (scaled: x)'; deg / N m."""
    def cell(cycle, table, cost):
        got = {r["table"]: r for r in results["runs"] if r["cycle"] == cycle
               and (r["cost"] == cost or table == "TD")}
        fmt = "{q_rmse_deg:.2f} / {tau_rmse_Nm:.1f}".format
        if table in got:
            return fmt(**got[table])
        return f"{fmt(**got[table + ' (as is)'])} (scaled: {fmt(**got[table + ' (scaled)'])})"

    lines = ["mean joint RMSE, deg / N m (TD: Table 4's cost; tables used on the other "
             "subject: as is and scaled to its body)", "",
             "| tracked cycle | MTG cost | TD | Table 3 | " + " | ".join(fit_names) + " |",
             "| --- | --- |" + " --- |" * (len(fit_names) + 2)]
    for cycle in ("running", "walking"):
        for cost in costs:
            lines.append(f"| {cycle} | {cost} | " + " | ".join(
                cell(cycle, t, cost) for t in ["TD", "Table 3", *fit_names]) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
