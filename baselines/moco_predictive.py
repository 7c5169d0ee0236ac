"""Anchor for predictive walking: OpenSim Moco's predictive 2D walking beside ours, one run.

Needs the optional extra: ``pip install -e ".[moco]"`` (the ``opensim`` package, with Moco).
Moco's side follows its ``example2DWalking`` (Falisse et al. 2019, PLoS One 14:e0217730;
Dembia et al. 2020, PLoS Comput Biol 16:e1008493): a MocoTrack of half a gait cycle gives
the guess, then a MocoStudy predicts the half cycle with left/right symmetry, a prescribed
average speed and effort over distance. What is the same on both sides:

* the subject: subject01's scaled gait10dof18musc (``subject01.osim``; ours its MJCF
  ``hat2d.xml``), its half cycle as the guess's reference, its right gait cycle as what
  both predictions are compared with, by the same code
  (:func:`mtg_envs.ocp.predictive.against_measured`);
* the contact: the MJCF's heel and toe spheres (bodies, centres, radii) and law
  parameters as OpenSim ``SmoothSphereHalfSpaceForce`` on a ``ContactHalfSpace`` floor
  (our law is Simbody's: :mod:`mtg_envs.contact.law`; it applies the force at the
  sphere's lowest point, Simbody half an indentation higher);
* the speed (subject01's over the belt, 1.12 m/s; Moco's example asks 1.2), the half
  cycle's duration bounds (0.4-0.7 s), the joint-angle bounds (the measured cycle's
  ranges widened by 10 deg, within the MJCF's joint ranges).

What differs, by design: ``--actuators muscles`` (default) is Moco's example: the 18
muscles as DeGrooteFregly2016 with rigid tendons, a lumbar torque actuator, effort
``10 sum u^3`` per distance, the OpenSim knee (CustomJoint, moving axis),
Hermite-Simpson on ``--intervals`` (50) intervals, tolerance 1e-4. ``--actuators
torque`` is the like-for-like anchor of our TD prediction: coordinate actuators of 100 N
m optimal force (controls within +-2.5) on the seven joints, effort ``sum u^2`` per
distance (ours: ``sum (tau / 100 N m)^2`` plus a small acceleration penalty). Each run
states which.

Ours (``--ours TD MTG-fitted ...``) is solved in the same run, in this process; Moco in a
child process (OpenSim bundles CasADi 3.7, which clashes with ours on import) with
``--threads`` threads (1: like ours). Prints both tables and the end-to-end ratio
(guess + prediction wall time), writes ``OUT/results.json``, Moco's predicted full stride
``OUT/moco_prediction.sto`` and its GRF ``OUT/moco_prediction_grf.sto`` (OpenSim's own
writers), and ``OUT/moco_predictive.png``.

Usage: ``MTG_ENVS_DATA=... python baselines/moco_predictive.py [--actuators muscles]
[--intervals 50] [--ours TD] [--fitted-table TABLE] [--out out/moco_predictive]``
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

def other_side(path):
    """``/jointset/hip_r/hip_flexion_r/value`` -> ``/jointset/hip_l/hip_flexion_l/value``:
    the library's side rule (the half-cycle mirror's) on each part of the path."""
    from mtg_envs.data.trial import _other_side

    return "/".join(_other_side(part) for part in path.split("/"))


def _symmetry_goal(osim, model, controls):
    """Moco's half-cycle symmetry: each state's end equals its other side's start
    (``pelvis_tx`` excepted), and the same for the actuators' controls."""
    goal = osim.MocoPeriodicityGoal("symmetry")
    states = model.getStateVariableNames()
    for name in (states.get(i) for i in range(states.getSize())):
        if name.endswith("pelvis_tx/value"):
            continue
        goal.addStatePair(osim.MocoPeriodicityGoalPair(name, other_side(name)))
    for name in controls:
        goal.addControlPair(osim.MocoPeriodicityGoalPair(name, other_side(name)))
    return goal


def _moco_child(spec_file, out_file):
    import opensim as osim

    with open(spec_file) as f:
        spec = json.load(f)
    started = time.perf_counter()
    model = osim.Model(spec["osim"])
    floor = osim.ContactHalfSpace(osim.Vec3(0, 0, 0), osim.Vec3(0, 0, -math.pi / 2),
                                  model.getGround(), "floor")
    model.addContactGeometry(floor)
    forces = {"r": [], "l": []}
    for s in spec["spheres"]:
        sphere = osim.ContactSphere(s["radius"], osim.Vec3(*s["centre"]),
                                    model.getBodySet().get(s["body"]), s["name"])
        model.addContactGeometry(sphere)
        force = osim.SmoothSphereHalfSpaceForce("contact_" + s["name"], sphere, floor)
        p = spec["contact"]
        force.set_stiffness(p["stiffness"])
        force.set_dissipation(p["dissipation"])
        force.set_static_friction(p["static_friction"])
        force.set_dynamic_friction(p["dynamic_friction"])
        force.set_viscous_friction(p["viscous_friction"])
        force.set_transition_velocity(p["transition_velocity"])
        force.set_constant_contact_force(p["constant_contact_force"])
        force.set_hertz_smoothing(p["hertz_smoothing"])
        force.set_hunt_crossley_smoothing(p["hunt_crossley_smoothing"])
        model.addForce(force)
        forces[s["name"][-1]].append("/forceset/contact_" + s["name"])
    torque_driven = spec["actuators"] == "torque"
    actuated = spec["joints"] if torque_driven else ["lumbar_extension"]
    for coord in actuated:
        act = osim.CoordinateActuator(coord)
        act.setName("act_" + coord)  # the side last: the symmetry pairs r with l
        act.setOptimalForce(100.0)
        act.setMinControl(-2.5)
        act.setMaxControl(2.5)
        model.addForce(act)
    model.finalizeConnections()
    built = os.path.abspath("moco_model.osim")
    model.printToXML(built)

    def processor():
        proc = osim.ModelProcessor(built)
        if torque_driven:
            proc.append(osim.ModOpRemoveMuscles())
        else:
            proc.append(osim.ModOpReplaceMusclesWithDeGrooteFregly2016())
            proc.append(osim.ModOpIgnoreTendonCompliance())
        return proc

    processed = processor().process()
    processed.initSystem()
    # the actuators' controls pair left with right (Moco's example: its lumbar actuator;
    # the muscles' activations are states, paired above)
    controls = ["/forceset/act_" + c for c in actuated]
    paths = {c: processed.getCoordinateSet().get(c).getAbsolutePathString()
             for c in spec["coordinates"]}

    def bounds(problem, fix_tx=None):
        for c, (lo, hi) in spec["bounds"].items():
            if c == "pelvis_tx" and fix_tx is not None:
                problem.setStateInfo(paths[c] + "/value", [lo, hi], fix_tx)
            else:
                problem.setStateInfo(paths[c] + "/value", [lo, hi])

    def configure(solver, guess=None):
        solver.set_num_mesh_intervals(spec["intervals"])
        solver.set_optim_convergence_tolerance(spec["tol"])
        solver.set_optim_constraint_tolerance(spec["tol"])
        solver.set_optim_max_iterations(spec["max_iterations"])
        solver.set_parallel(0 if spec["threads"] == 1 else spec["threads"])
        if guess is not None:
            solver.setGuess(guess)

    # 1. the guess: MocoTrack of the half cycle, GRF tracked (Moco's example's weights)
    t0, t1 = spec["t0"], spec["t1"]
    track = osim.MocoTrack()
    track.setName("guess_tracking")
    track.setModel(processor())
    table = osim.TableProcessor(spec["reference"])
    table.append(osim.TabOpLowPassFilter(6))
    table.append(osim.TabOpUseAbsoluteStateNames())
    track.setStatesReference(table)
    track.set_states_global_tracking_weight(1.0)
    track.set_allow_unused_references(True)
    track.set_track_reference_position_derivatives(True)
    track.set_apply_tracked_states_to_guess(True)
    track.set_initial_time(t0)
    track.set_final_time(t1)
    study = track.initialize()
    problem = study.updProblem()
    problem.addGoal(_symmetry_goal(osim, processed, controls))
    osim.MocoControlGoal.safeDownCast(problem.updGoal("control_effort")).setWeight(10.0)
    grf = osim.MocoContactTrackingGoal("contact", 1.0)
    grf.setExternalLoadsFile(spec["grf_xml"])
    for side, load in (("r", "right"), ("l", "left")):
        names = osim.StdVectorString()
        for n in forces[side]:
            names.append(n)
        toes = osim.StdVectorString()
        toes.append(f"/bodyset/toes_{side}")  # the toe spheres' body (welded to calcn)
        grf.addContactGroup(osim.MocoContactTrackingGoalGroup(names, load, toes))
    grf.setProjection("plane")
    grf.setProjectionVector(osim.Vec3(0, 0, 1))
    problem.addGoal(grf)
    bounds(problem)
    configure(osim.MocoCasADiSolver.safeDownCast(study.updSolver()))
    setup_track = time.perf_counter() - started
    tic = time.perf_counter()
    tracking = study.solve()
    track_s = time.perf_counter() - tic
    track_ok = bool(tracking.success())
    track_status, track_it = tracking.getStatus(), int(tracking.getNumIterations())
    if not track_ok:
        tracking.unseal()
    print(f"Moco guess tracking: {track_status}, {track_it} iterations, {track_s:.0f} s",
          flush=True)

    # 2. the prediction: symmetry, average speed, effort over distance; no data
    tic = time.perf_counter()
    study = osim.MocoStudy()
    study.setName("prediction")
    problem = study.updProblem()
    problem.setModelProcessor(processor())
    problem.addGoal(_symmetry_goal(osim, processed, controls))
    speed = osim.MocoAverageSpeedGoal("speed")
    speed.set_desired_average_speed(spec["speed"])
    problem.addGoal(speed)
    effort = osim.MocoControlGoal("effort", 10.0 if not torque_driven else 1.0)
    effort.setExponent(2 if torque_driven else 3)
    effort.setDivideByDisplacement(True)
    problem.addGoal(effort)
    d_lo, d_hi = spec["duration_bounds"]
    problem.setTimeBounds(osim.MocoInitialBounds(t0), osim.MocoFinalBounds(t0 + d_lo, t0 + d_hi))
    tx0 = float(np.asarray(tracking.getStateMat(paths["pelvis_tx"] + "/value")).ravel()[0])
    bounds(problem, fix_tx=tx0)
    configure(study.initCasADiSolver(), tracking)
    setup_pred = time.perf_counter() - tic
    tic = time.perf_counter()
    pred = study.solve()
    pred_s = time.perf_counter() - tic
    ok = bool(pred.success())
    if not ok:
        pred.unseal()
    print(f"Moco prediction: {pred.getStatus()}, {pred.getNumIterations()} iterations, "
          f"{pred_s:.0f} s", flush=True)

    t = np.asarray(pred.getTimeMat()).ravel()
    q = {c: np.asarray(pred.getStateMat(paths[c] + "/value")).ravel().tolist()
         for c in spec["coordinates"]}
    vr, vl = osim.StdVectorString(), osim.StdVectorString()
    for n in forces["r"]:
        vr.append(n)
    for n in forces["l"]:
        vl.append(n)
    loads = osim.createExternalLoadsTableForGait(processed, pred, vr, vl)
    grf_half = {side: np.column_stack([np.asarray(loads.getDependentColumn(
        f"ground_force_{side}_v{a}").to_numpy()) for a in "xyz"]).tolist()
        for side in "rl"}
    full = osim.createPeriodicTrajectory(pred)
    full.write(os.path.join(spec["out_dir"], "moco_prediction.sto"))
    osim.STOFileAdapter.write(osim.createExternalLoadsTableForGait(processed, full, vr, vl),
                              os.path.join(spec["out_dir"], "moco_prediction_grf.sto"))
    res = {"success": ok, "status": pred.getStatus(), "iterations": int(pred.getNumIterations()),
           "solve_s": pred_s, "setup_s": setup_pred, "cost": float(pred.getObjective()),
           "tracking": {"success": track_ok, "status": track_status, "iterations": track_it,
                        "solve_s": track_s, "setup_s": setup_track},
           "total_s": time.perf_counter() - started, "time": t.tolist(), "q": q,
           "grf": grf_half}
    with open(out_file, "w") as f:
        json.dump(res, f)


def solve_moco(spec, out_dir):
    """Moco in a child process, in a temporary folder (OpenSim writes its log and Moco
    its solutions to the working directory); returns its result dictionary."""
    with tempfile.TemporaryDirectory() as tmp:
        spec = {**spec, "out_dir": os.path.abspath(out_dir)}
        spec_file, out = os.path.join(tmp, "spec.json"), os.path.join(tmp, "moco.json")
        with open(spec_file, "w") as f:
            json.dump(spec, f)
        subprocess.run([sys.executable, os.path.abspath(__file__), "--moco-child", spec_file,
                        out], check=True, cwd=tmp)
        with open(out) as f:
            return json.load(f)


def write_reference(path, trial, v_belt, t0, t1, x0, pad=6):
    """The trial's coordinates in the belt's frame (rad, m; OpenSim names; ``pelvis_tx``
    at ``x0`` at ``t0``), from ``pad`` frames before ``t0`` to ``pad`` after ``t1`` (the
    6 Hz filter's edges stay outside the window)."""
    from mtg_envs.data.storage import write_storage

    belt = trial.in_belt_frame(v_belt)
    k0 = max(int(np.searchsorted(belt.time, t0 - 1e-9)) - pad, 0)
    k1 = min(int(np.searchsorted(belt.time, t1 + 1e-9)) + pad, len(belt.time))
    q = belt.q[k0:k1].copy()
    tx = belt.coordinate_names.index("pelvis_tx")
    q[:, tx] += x0 - np.interp(t0, belt.time, belt.q[:, tx])
    write_storage(path, belt.time[k0:k1], q, list(belt.coordinate_names),
                  title="subject01 half cycle, belt frame")


def main():
    import mujoco

    from mtg_envs.assets_path import asset_path
    from mtg_envs.contact.spheres import read_spheres
    from mtg_envs.data import data_path, subject01_trial
    from mtg_envs.ocp import predictive
    from mtg_envs.ocp.tracking import TABLE_JOINTS, body_weight

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--actuators", choices=("muscles", "torque"), default="muscles")
    ap.add_argument("--intervals", type=int, default=50, help="Moco's mesh intervals")
    ap.add_argument("--tol", type=float, default=1e-4, help="Moco's IPOPT tolerances")
    ap.add_argument("--max-iterations", type=int, default=1000)
    ap.add_argument("--threads", type=int, default=1, help="Moco's threads (ours: one)")
    ap.add_argument("--ours", nargs="*", default=["TD"], choices=("TD", "MTG", "MTG-fitted"),
                    help="our predictions to solve beside it (100 intervals, trapezoidal)")
    ap.add_argument("--fitted-table", help="the fitted MTG table for --ours MTG-fitted")
    ap.add_argument("--out", default="out/moco_predictive")
    args = ap.parse_args()
    if args.intervals < 4 or args.threads < 1 or args.max_iterations < 1:
        ap.error("--intervals >= 4, --threads >= 1 and --max-iterations >= 1")
    if "MTG-fitted" in args.ours and not args.fitted_table:
        ap.error("--ours MTG-fitted needs --fitted-table (e.g. out/fit_mtg/tables/"
                 "hat2d-outside-cycle.json from `mtg-envs fit-mtg --split outside-cycle`)")
    os.makedirs(args.out, exist_ok=True)

    td_model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    trial = subject01_trial()
    half = trial.half_cycle("calcn_r")
    meas = predictive.measured_cycle(trial, td_model)
    bw = body_weight(td_model)
    names = list(meas.names)

    ours = {}
    for label in args.ours:
        kind = "TD" if label == "TD" else "MTG"
        mj = td_model if kind == "TD" else mujoco.MjModel.from_xml_path(
            asset_path("hat2d_mtg.xml"))
        table = args.fitted_table if label == "MTG-fitted" else "hat2d"
        print(f"ours: {label} prediction ...", flush=True)
        tic = time.perf_counter()
        r = predictive.predict(trial, mj, kind, mtg_params=table)
        wall = time.perf_counter() - tic
        ours[label] = {**r.summary(), "end_to_end_s": wall}
        print(f"ours {label}: {r.status}, {r.iterations} it, solve {r.solve_s:.1f} s, end to "
              f"end {wall:.1f} s, {r.mean_q_rmse_deg:.2f} deg", flush=True)

    # the angle bounds ours uses (the measured cycle's ranges widened, within the joint
    # ranges); the pelvis' travel and height below
    lo, hi = predictive.angle_bounds(meas, td_model)
    tx, ty = names.index("pelvis_tx"), names.index("pelvis_ty")
    t0, t1 = float(half.time[0]), float(half.time[-1])
    d_lo, d_hi = predictive.DURATION_BOUNDS
    x0 = float(meas.q[0, tx])  # the measured cycle and the half cycle start together
    lo[tx], hi[tx] = x0 - 0.1, x0 + meas.speed * d_hi + 0.1
    lo[ty], hi[ty] = meas.q[:, ty].min() - 0.1, meas.q[:, ty].max() + 0.1
    spheres = read_spheres(td_model)
    with tempfile.TemporaryDirectory() as tmp:
        ref = os.path.join(tmp, "reference.sto")
        write_reference(ref, trial, meas.belt_speed, t0, t1, x0)
        spec = {"osim": os.path.abspath(data_path("subject01.osim")),
                "grf_xml": os.path.abspath(data_path("subject01_walk_grf.xml")),
                "reference": ref, "actuators": args.actuators, "intervals": args.intervals,
                "tol": args.tol, "max_iterations": args.max_iterations,
                "threads": args.threads, "t0": t0, "t1": t1, "speed": meas.speed,
                "duration_bounds": [d_lo, d_hi], "coordinates": names,
                "joints": list(TABLE_JOINTS),
                "bounds": {n: [float(lo[k]), float(hi[k])] for k, n in enumerate(names)},
                "spheres": [{"name": n, "body": b, "centre": c.tolist(), "radius": float(r)}
                            for n, b, c, r in zip(spheres.names, spheres.body_names,
                                                  spheres.centres, spheres.radii)],
                "contact": spheres.params.as_dict()}
        print(f"Moco ({args.actuators}, {args.intervals} intervals, {args.threads} thread(s)):"
              " guess tracking, then the prediction ...", flush=True)
        moco = solve_moco(spec, args.out)

    t = np.asarray(moco["time"])
    q_half = np.column_stack([moco["q"][n] for n in names])
    from mtg_envs.models.osim_to_mjcf import R_WORLD
    feet = ("calcn_r", "calcn_l")
    grf_half = np.stack([np.asarray(moco["grf"][s]) @ R_WORLD.T for s in "rl"], axis=1)
    cmp = predictive.against_measured(meas, t, q_half, grf_half, feet, meas.speed,
                                      half.threshold, bw)
    mean = float(np.mean(list(cmp["q_rmse_deg"].values())))
    T = float(t[-1] - t[0])
    moco_row = {"actuators": args.actuators, "success": moco["success"],
                "status": moco["status"], "iterations": moco["iterations"],
                "solve_s": moco["solve_s"], "setup_s": moco["setup_s"], "cost": moco["cost"],
                "tracking": moco["tracking"], "end_to_end_s": moco["total_s"],
                "mean_q_rmse_deg": mean, "q_rmse_deg": cmp["q_rmse_deg"],
                "pelvis_tilt_rmse_deg": cmp["pelvis_tilt_rmse_deg"],
                "stride_duration_s": 2 * T, "stride_length_m": 2 * meas.speed * T,
                "vgrf_peaks_bw": cmp["vgrf_peaks_bw"], "intervals": args.intervals,
                "threads": args.threads}
    print(f"\n{'':22s}" + "".join(f"{j[:10]:>11s}" for j in TABLE_JOINTS)
          + f"{'mean':>8s}{'stride s':>10s}{'it':>6s}{'e2e s':>8s}")
    rows = [(f"Moco {args.actuators}", moco_row)] + [(f"ours {k}", v) for k, v in ours.items()]
    for label, r in rows:
        print(f"{label:22s}" + "".join(f"{r['q_rmse_deg'][j]:11.2f}" for j in TABLE_JOINTS)
              + f"{r['mean_q_rmse_deg']:8.2f}{r['stride_duration_s']:10.2f}"
              f"{r['iterations']:6d}{r['end_to_end_s']:8.0f}")
    print(f"(measured stride {meas.duration:.2f} s; joint-angle RMSE in deg against "
          "subject01's right cycle; e2e: guess and prediction, wall)")
    ratios = {k: moco_row["end_to_end_s"] / v["end_to_end_s"] for k, v in ours.items()}
    for k, v in ratios.items():
        print(f"end to end: Moco {moco_row['end_to_end_s']:.0f} s / ours {k} "
              f"{ours[k]['end_to_end_s']:.0f} s = {v:.1f}x")
    if not moco["success"]:
        print(f"Moco's prediction did NOT converge ({moco['status']}): its row is where IPOPT "
              "stopped, not a prediction")
    out = {"moco": moco_row, "ours": ours, "end_to_end_ratio_moco_over_ours": ratios,
           "measured_stride_duration_s": meas.duration, "speed_m_s": meas.speed}
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump(out, f, indent=1)
    _plot(os.path.join(args.out, "moco_predictive.png"), cmp, names, args.actuators)
    print(f"wrote {args.out}/results.json, moco_prediction.sto, moco_prediction_grf.sto, "
          "moco_predictive.png")


def _plot(path, cmp, names, actuators):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from mtg_envs.ocp.tracking import TABLE_JOINTS

    phase = 100 * cmp["time"] / cmp["time"][-1]
    fig, axes = plt.subplots(2, 4, figsize=(13, 5.5), sharex=True)
    for ax, j in zip(axes.flat, TABLE_JOINTS):
        k = names.index(j)
        ax.plot(phase, np.degrees(cmp["q_measured"][:, k]), "k", label="subject01")
        ax.plot(phase, np.degrees(cmp["q"][:, k]), "C3", label=f"Moco ({actuators})")
        ax.set_title(f"{j} ({cmp['q_rmse_deg'][j]:.1f} deg)", fontsize=9)
    ax = axes.flat[-1]
    ax.plot(phase, cmp["grf_measured"][:, 0, 2], "k")
    ax.plot(phase, cmp["grf"][:, 0, 2], "C3")
    ax.set_title("right vertical GRF [N]", fontsize=9)
    axes.flat[0].legend(fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("% gait cycle")
    fig.suptitle("OpenSim Moco's predictive walking against subject01's measured cycle")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "--moco-child":
        _moco_child(sys.argv[2], sys.argv[3])
    else:
        main()
