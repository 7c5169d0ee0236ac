"""``mtg-envs reproduce``: the thesis' optimal control experiments, tables and figures.

Studies (thesis sections 3.1.3 and 3.2.3):

1. pendulum, simulations I-IV, torque-driven and MTG-driven (Table 1, Figures 17-20);
2. MTG tracking with cost functions A-D (Table 6 -> Tables 7, 8);
3. MTG tracking with the chosen cost function, with and without passive elements and
   joint damping (Tables 9, 10);
4. torque-driven vs MTG tracking (Tables 11-13, Figures 21, 22).

Window: the thesis' own, the first 80 % of subject01's right gait cycle (``fraction``
0.8, default; 1.0 for the full cycle). Tracking: trapezoidal collocation, one mesh
interval per 60 Hz data frame (``scheme``, ``intervals``).

Choices, by stated rules applied to the measured figures (printed and in report.md):

* the cost function: the converged one with the lowest mean torque RMSE (the thesis':
  B);
* passive elements and damping: kept only if they lower the mean torque RMSE by more
  than 5 % (the cost function's criterion) without raising the mean coordinate RMSE by
  more than 5 %; otherwise the simpler model without them (the thesis dropped them: more
  than twice the computing time for no better tracking).

Pendulum: each claim of the thesis' section 4.1 checked on our optima and on the
thesis-like solutions (:mod:`.pendulum_study`), and the optimum for the quantities
the thesis does not give (``qdot_max``, the final-time bounds).

Writes to the output folder: ``results.json`` (every study: RMSE per coordinate and
torque by eq. 9 and their means, cost, iterations, setup and solve time, status),
``tables.md`` (Tables 7-13 in the thesis' layout, ours beside the thesis' values),
``fig17..fig22*.png`` and ``report.md`` (targets met or not, the claims, the choices).
A solve that did not converge is marked in every table. Without matplotlib the
figures are skipped with a note.

``quick=True``: simulations I and III (with the same pendulum settings as the full
run, so the same optima), the TD tracking and cost function B only.
"""

from __future__ import annotations

import json
import os
import time

import mujoco
import numpy as np

from ..assets_path import asset_path
from ..data import subject01_trial
from ..ocp import predict, track
from ..ocp import thesis_tables as thesis
from ..ocp.tracking import default_mesh_intervals
from ..ocp.tracking import TABLE_JOINTS, TrackingData, capacity_shortfall

HEADER = ("Lumbar ext.", "Hip R", "Hip L", "Knee R", "Knee L", "Ankle R", "Ankle L", "Mean")


def _row(res, which):
    d = res.q_rmse_deg if which == "q" else res.tau_rmse
    vals = [d[j] for j in TABLE_JOINTS]
    return vals + [float(np.mean(vals))]


def _fmt(vals):
    return " | ".join(f"{v:.2f}" for v in vals)


def _table(title, unit, rows):
    """rows: (label, ours list or None, thesis tuple or None, converged)."""
    lines = [f"**{title}** [{unit}]", "",
             "| | " + " | ".join(HEADER) + " |", "|---" * (len(HEADER) + 1) + "|"]
    for label, ours, theirs, ok in rows:
        if ours is not None:
            mark = "" if ok else " (NOT CONVERGED)"
            lines.append(f"| {label}, ours{mark} | {_fmt(ours)} |")
        if theirs is not None:
            lines.append(f"| {label}, thesis | {_fmt(theirs)} |")
    return "\n".join(lines) + "\n"


class _Progress:
    def __init__(self, total):
        self.total, self.done, self.t0 = total, 0, time.perf_counter()

    def step(self, label):
        self.done += 1
        print(f"[{self.done}/{self.total} {time.perf_counter() - self.t0:6.1f} s] {label}",
              flush=True)


#: Targets of the reproduction (issues 5 and 11): (label, check on the results).
SPEED_TARGETS = {"TD solve [s]": 1.0, "MTG solve [s]": 2.0, "MTG setup [s]": 2.0,
                 "MTG iterations": 200}


def _pe_rule(without, with_pe):
    """The passive-elements decision (see the module docstring): (keep?, reason)."""
    tau_gain = 1 - with_pe.mean_tau_rmse / without.mean_tau_rmse
    q_loss = with_pe.mean_q_rmse_deg / without.mean_q_rmse_deg - 1
    keep = with_pe.success and tau_gain > 0.05 and q_loss <= 0.05
    reason = (f"with PE+DAMP the mean torque RMSE is {with_pe.mean_tau_rmse:.2f} against "
              f"{without.mean_tau_rmse:.2f} N m without ({-100 * tau_gain:+.1f} %), the "
              f"coordinate RMSE {with_pe.mean_q_rmse_deg:.2f} against "
              f"{without.mean_q_rmse_deg:.2f} deg ({100 * q_loss:+.1f} %), the solve "
              f"{with_pe.solution.solve_s:.1f} against {without.solution.solve_s:.1f} s: "
              + ("kept (more than 5 % better torques, coordinates within 5 %)" if keep else
                 "not kept (the rule asks for more than 5 % lower torque RMSE with the "
                 "coordinates within 5 %)"))
    return keep, reason


def run_reproduction(out_dir="out/reproduce", quick=False, fraction=0.8,
                     scheme="trapezoidal", plots=True, intervals=None) -> dict:
    from . import pendulum_study

    os.makedirs(out_dir, exist_ok=True)
    sims = ("I", "III") if quick else ("I", "II", "III", "IV")
    costs = ("B",) if quick else ("A", "B", "C", "D")
    n_tracking = len(costs) + (0 if quick else 1) + 1
    prog = _Progress(2 * len(sims) + n_tracking + (0 if quick else 1))
    results = {"settings": {"quick": quick, "fraction_of_gait_cycle": fraction,
                            "scheme": scheme}, "pendulum": {}, "tracking": {}}

    # 1. pendulum (the same settings with and without --quick: the same optima)
    pend, like = {}, {}
    for sim in sims:
        for kind in ("TD", "MTG"):
            sol = predict(kind, sim, intervals=50)
            pend[(sim, kind)] = sol
            like[(sim, kind)] = pendulum_study.thesis_like(sol, sim)
            t = like[(sim, kind)]
            results["pendulum"][f"{sim}/{kind}"] = {
                **sol.summary(), "reversals": pendulum_study.reversals(sol),
                "thesis_like": None if t is None else {
                    "cost": t.cost, "final_time_s": t.T,
                    "reversals": pendulum_study.reversals(t)},
                "starts": sol.extra["starts"]}
            prog.step(f"pendulum {sim} {kind}: {sol.status}, cost {sol.cost:.4f}, "
                      f"T {sol.T:.3f} s, {sol.iterations} it, {sol.solve_s:.3f} s")
    results["pendulum_claims"] = {
        "optima": pendulum_study.claims(pend),
        "thesis_like": pendulum_study.claims({k: v for k, v in like.items() if v is not None})}
    if not quick:
        results["pendulum_invented_quantities"] = pendulum_study.invented_quantities(sims)
        prog.step("pendulum: the optimum for each assumed qdot_max and final-time bound")

    # 2-4. tracking
    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    trial = subject01_trial()
    cycle = trial.gait_cycle("calcn_r", fraction=fraction)
    mesh = intervals or default_mesh_intervals(float(cycle.time[-1] - cycle.time[0]))
    results["settings"]["tracking_mesh_intervals"] = mesh
    results["settings"]["window_s"] = [float(cycle.time[0]), float(cycle.time[-1])]
    runs = {}

    def run(key, kind, cost="B", passive=False):
        res = track(cycle, model, kind, cost=cost, passive_and_damping=passive, scheme=scheme,
                    mesh_intervals=mesh, max_iter=3000)
        runs[key] = res
        results["tracking"][key] = res.summary()
        s = res.solution
        prog.step(f"tracking {key}: {s.status}, {s.iterations} it, setup {s.setup_s:.2f} s, "
                  f"solve {s.solve_s:.2f} s, mean {res.mean_q_rmse_deg:.2f} deg / "
                  f"{res.mean_tau_rmse:.2f} N m")
        return res

    for c in costs:
        run(f"MTG/{c}", "MTG", cost=c)
    converged = [c for c in costs if runs[f"MTG/{c}"].success]
    best = min(converged or costs, key=lambda c: runs[f"MTG/{c}"].mean_tau_rmse)
    results["chosen_cost_function"] = best
    results["chosen_cost_function_reason"] = (
        "lowest mean torque RMSE among the converged cost functions: " + ", ".join(
            f"{c} {runs[f'MTG/{c}'].mean_tau_rmse:.2f} N m" for c in costs))
    final = f"MTG/{best}"
    if not quick:
        with_key = f"MTG/{best}+PE+DAMP"
        run(with_key, "MTG", cost=best, passive=True)
        keep, reason = _pe_rule(runs[f"MTG/{best}"], runs[with_key])
        results["passive_elements_kept"] = keep
        results["passive_elements_reason"] = reason
        print(f"passive elements and damping: {reason}", flush=True)
        if keep:
            final = with_key
    results["final_mtg_model"] = final
    run("TD", "TD")
    results["mtg_capacity_shortfall"] = capacity_shortfall(TrackingData(cycle, model))
    results["targets"] = _targets(runs, final, pend, results)

    with open(os.path.join(out_dir, "results.json"), "w") as f:
        json.dump(results, f, indent=2, default=_json_default)
    tables = _write_tables(out_dir, runs, pend, costs, best, quick, final, results)
    figures, note = [], ""
    if plots:
        try:
            figures = _write_figures(out_dir, pend, like, runs, final, results)
        except ImportError:
            note = ("figures skipped: matplotlib is not installed "
                    "(pip install matplotlib, or the `plot` extra)")
            print(f"note: {note}")
    _write_report(out_dir, results, tables, figures, note)
    print(f"wrote {out_dir}/results.json, tables.md, report.md and {len(figures)} figures")
    return results


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.bool_):
        return bool(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _targets(runs, final, pend, results):
    """Each target: label, ours, the target, met."""
    td, mtg = runs["TD"], runs[final]
    rows = [
        ("TD mean coordinate RMSE <= thesis' [deg]", td.mean_q_rmse_deg, thesis.TABLE11_Q["TD"][-1]),
        ("TD mean torque RMSE <= thesis' [N m]", td.mean_tau_rmse, thesis.TABLE12_TAU["TD"][-1]),
        ("MTG mean coordinate RMSE <= thesis' [deg]", mtg.mean_q_rmse_deg,
         thesis.TABLE11_Q["MTG"][-1]),
        ("MTG mean torque RMSE <= thesis' [N m]", mtg.mean_tau_rmse, thesis.TABLE12_TAU["MTG"][-1]),
        ("TD solve < 1 s", td.solution.solve_s, SPEED_TARGETS["TD solve [s]"]),
        ("MTG (cost B) solve < 2 s", runs["MTG/B"].solution.solve_s,
         SPEED_TARGETS["MTG solve [s]"]),
        ("MTG (cost B) setup < 2 s", runs["MTG/B"].solution.setup_s,
         SPEED_TARGETS["MTG setup [s]"]),
        ("MTG (cost B) iterations < 200", runs["MTG/B"].solution.iterations,
         SPEED_TARGETS["MTG iterations"]),
    ]
    out = [{"target": label, "ours": float(ours), "limit": float(limit),
            "met": bool(ours <= limit if "<=" in label else ours < limit)}
           for label, ours, limit in rows]
    out.append({"target": "every solve converged", "ours": float(sum(
        not r.success for r in runs.values()) + sum(not s.success for s in pend.values())),
        "limit": 0.0, "met": all(r.success for r in runs.values())
        and all(s.success for s in pend.values())})
    return out


def _window_words(results):
    st = results["settings"]
    frac = st["fraction_of_gait_cycle"]
    which = ("the thesis' window, the first 80 %" if abs(frac - 0.8) < 1e-9 else
             "the full cycle" if abs(frac - 1.0) < 1e-9 else f"the first {100 * frac:.0f} %")
    t0, t1 = st["window_s"]
    return (f"{which} of subject01's right gait cycle ({t0:.3f}-{t1:.3f} s), "
            f"{st['scheme']} collocation, {st['tracking_mesh_intervals']} mesh intervals")


def _write_tables(out_dir, runs, pend, costs, best, quick, final, results):
    ok = {k: r.success for k, r in runs.items()}
    parts = ["# Reproduced tables (ours beside the thesis')", "",
             f"Tracking: {_window_words(results)}. Thesis values: its own subject and model, "
             "on its 80 % window. Columns: RMSE by thesis eq. 9 per joint, then the mean of "
             "the seven.", ""]
    parts.append("Pendulum (Table 1 problem, free final time in [0.2, 4] s; the thesis gives "
                 "figures, not numbers). Columns: IPOPT's status, the optimum's cost "
                 "(integral of Table 1's running cost), its final time, IPOPT iterations and "
                 "solve time of the best start, and the velocity reversals of the motion:\n")
    parts.append("| simulation | model | status | cost | final time [s] | iterations | "
                 "solve [s] | reversals |\n|---|---|---|---|---|---|---|---|")
    from .pendulum_study import reversals

    for (sim, kind), s in pend.items():
        parts.append(f"| {sim} | {kind} | {s.status} | {s.cost:.4f} | {s.T:.3f} | "
                     f"{s.iterations} | {s.solve_s:.3f} | {reversals(s)} |")
    parts.append("")
    parts.append(_table("Table 7: RMSE of coordinates, cost functions", "deg",
                        [(c, _row(runs[f"MTG/{c}"], "q"), thesis.TABLE7_Q[c], ok[f"MTG/{c}"])
                         for c in costs]))
    parts.append(_table("Table 8: RMSE of torques, cost functions", "N m",
                        [(c, _row(runs[f"MTG/{c}"], "tau"), thesis.TABLE8_TAU[c],
                          ok[f"MTG/{c}"]) for c in costs]))
    if not quick:
        with_key = f"MTG/{best}+PE+DAMP"
        parts.append(_table("Table 9: RMSE of coordinates with/without PE and DAMP", "deg",
                            [("With", _row(runs[with_key], "q"), thesis.TABLE9_Q["with"],
                              ok[with_key]),
                             ("Without", _row(runs[f"MTG/{best}"], "q"),
                              thesis.TABLE9_Q["without"], ok[f"MTG/{best}"])]))
        parts.append(_table("Table 10: RMSE of torques with/without PE and DAMP", "N m",
                            [("With", _row(runs[with_key], "tau"),
                              thesis.TABLE10_TAU["with"], ok[with_key]),
                             ("Without", _row(runs[f"MTG/{best}"], "tau"),
                              thesis.TABLE10_TAU["without"], ok[f"MTG/{best}"])]))
    mtg = runs[final]
    label = "MTG" + (" (with PE+DAMP)" if final.endswith("PE+DAMP") else "")
    parts.append(_table("Table 11: RMSE of coordinates, TD and MTG", "deg",
                        [("TD", _row(runs["TD"], "q"), thesis.TABLE11_Q["TD"], ok["TD"]),
                         (label, _row(mtg, "q"), thesis.TABLE11_Q["MTG"], ok[final])]))
    parts.append(_table("Table 12: RMSE of torques, TD and MTG", "N m",
                        [("TD", _row(runs["TD"], "tau"), thesis.TABLE12_TAU["TD"], ok["TD"]),
                         (label, _row(mtg, "tau"), thesis.TABLE12_TAU["MTG"], ok[final])]))
    parts.append("**Table 13: computational time and iterations** (ours: IPOPT's solve, and "
                 "the setup that builds the NLP and its derivatives; the thesis: GPOPS-II's "
                 "time)\n")
    parts.append("| model | solve [s], ours | setup [s], ours | iterations, ours | time [s], "
                 "thesis | iterations, thesis |\n|---|---|---|---|---|---|")
    for kind, res in (("TD", runs["TD"]), (label, mtg)):
        s = res.solution
        t = thesis.TABLE13["MTG" if kind.startswith("MTG") else "TD"]
        mark = "" if res.success else " (NOT CONVERGED)"
        parts.append(f"| {kind}{mark} | {s.solve_s:.2f} | {s.setup_s:.2f} | {s.iterations} | "
                     f"{t['time_s']} | {t['iterations']} |")
    text = "\n".join(parts) + "\n"
    with open(os.path.join(out_dir, "tables.md"), "w") as f:
        f.write(text)
    print(text)
    return text


def _write_figures(out_dir, pend, like, runs, final, results):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    window = _window_words(results)

    paths = []
    fig_no = {"I": 17, "II": 18, "III": 19, "IV": 20}
    for sim in sorted({s for s, _ in pend}, key=lambda s: fig_no[s]):
        fig, axes = plt.subplots(1, 4, figsize=(15, 3.4))
        for kind, colour in (("TD", "tab:blue"), ("MTG", "tab:red")):
            s = pend[(sim, kind)]
            axes[0].plot(s.t, np.degrees(s.x[:, 0]), color=colour, label=kind)
            axes[1].plot(s.t, s.x[:, 1], color=colour)
            axes[2].plot(s.t, s.extra["tau"][:, 0], color=colour)
            if kind == "MTG":
                axes[3].plot(s.t, s.extra["mtg"][:, 0], color="tab:green", label="flexor")
                axes[3].plot(s.t, s.extra["mtg"][:, 1], color="tab:purple", label="extensor")
                axes[3].plot(s.t, s.extra["reserve"][:, 0], color="grey", ls="--",
                             label="reserve")
                t = like.get((sim, kind))
                if t is not None and abs(t.cost - s.cost) > 1e-6:  # the thesis-like shape
                    axes[0].plot(t.t, np.degrees(t.x[:, 0]), color=colour, ls=":",
                                 label=f"MTG, thesis-like ({t.cost:.3f}, {t.T:.2f} s)")
                    axes[1].plot(t.t, t.x[:, 1], color=colour, ls=":")
                    axes[2].plot(t.t, t.extra["tau"][:, 0], color=colour, ls=":")
        for ax, lab in zip(axes, ("q [deg]", "qdot [rad/s]", "joint torque [N m]",
                                  "MTG torques [N m]")):
            ax.set_xlabel("time [s]")
            ax.set_ylabel(lab)
        axes[0].legend(fontsize=7)
        axes[3].legend(fontsize=8)
        s0 = pend[(sim, "TD")]
        fig.suptitle(f"Figure {fig_no[sim]}: simulation {sim}, {s0.extra['q_ini_deg']:.0f} -> "
                     f"{s0.extra['q_fin_deg']:.0f} deg: the optima, torque-driven (blue, cost "
                     f"{s0.cost:.3f}) and MTG (red, {pend[(sim, 'MTG')].cost:.3f}); dotted: the "
                     "cheapest MTG motion of the thesis' shape", fontsize=9)
        fig.tight_layout()
        path = os.path.join(out_dir, f"fig{fig_no[sim]}_pendulum_{sim}.png")
        fig.savefig(path, dpi=80)
        plt.close(fig)
        paths.append(path)

    td, mtg = runs["TD"], runs[final]
    joints = ("hip_flexion_l", "knee_angle_l", "ankle_angle_l", "lumbar_extension")
    fig, axes = plt.subplots(2, len(joints), figsize=(14, 6), sharex=True)
    for k, j in enumerate(joints):
        qi, ti = td.coordinate_names.index(j), td.joint_names.index(j)
        axes[0, k].plot(td.time, np.degrees(td.q_exp[:, qi]), "k--", label="experiment")
        axes[0, k].plot(td.time, np.degrees(td.q[:, qi]), color="tab:blue", label="TD")
        axes[0, k].plot(mtg.time, np.degrees(mtg.q[:, qi]), color="tab:red", label="MTG")
        axes[1, k].plot(td.time, td.tau_exp[:, ti], "k--")
        axes[1, k].plot(td.time, td.tau[:, ti], color="tab:blue")
        axes[1, k].plot(mtg.time, mtg.tau[:, ti], color="tab:red")
        axes[0, k].set_title(j)
        axes[1, k].set_xlabel("time [s]")
    axes[0, 0].set_ylabel("coordinate [deg]")
    axes[1, 0].set_ylabel("torque [N m]")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Figure 21: tracking of coordinates and torques, TD (blue), MTG (red), "
                 f"experiment (dashed); {window}", fontsize=9)
    fig.tight_layout()
    path = os.path.join(out_dir, "fig21_tracking.png")
    fig.savefig(path, dpi=80)
    plt.close(fig)
    paths.append(path)

    from ..mtg import HAT2D

    fig, axes = plt.subplots(1, len(joints), figsize=(14, 3.4))
    for k, j in enumerate(joints):
        h = HAT2D.joint_names.index(j)
        axes[k].plot(mtg.time, mtg.mtg_torques[:, 2 * h], color="tab:green", label="flexor")
        axes[k].plot(mtg.time, mtg.mtg_torques[:, 2 * h + 1], color="tab:purple",
                     label="extensor")
        axes[k].set_title(j)
        axes[k].set_xlabel("time [s]")
    axes[0].set_ylabel("torque about the coordinate [N m]")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Figure 22: MTG pairs ({final}), left joints and lumbar; {window}",
                 fontsize=9)
    fig.tight_layout()
    path = os.path.join(out_dir, "fig22_mtg_pairs.png")
    fig.savefig(path, dpi=80)
    plt.close(fig)
    paths.append(path)
    return paths


def _write_report(out_dir, results, tables, figures, note=""):
    s = results["settings"]
    lines = ["# mtg_envs: reproduction of the thesis' optimal control experiments", "",
             f"Tracking window and settings: {_window_words(results)}"
             + (" (the --quick subset)" if s["quick"] else "") + ". Numbers in "
             "`results.json`; the tables below are also in `tables.md`.", "",
             "## Targets", "", "| target | ours | limit | met |", "|---|---|---|---|"]
    for t in results["targets"]:
        lines.append(f"| {t['target']} | {t['ours']:.3g} | {t['limit']:.3g} | "
                     f"{'yes' if t['met'] else 'no'} |")
    lines += ["", "## Choices", "",
              f"* Cost function {results['chosen_cost_function']}: "
              f"{results['chosen_cost_function_reason']}."]
    if "passive_elements_reason" in results:
        lines.append(f"* Passive elements and damping: {results['passive_elements_reason']}.")
    lines.append(f"* MTG model of Tables 11-13 and Figures 21-22: {results['final_mtg_model']}.")
    lines += ["", "## The thesis' pendulum claims (section 4.1)", "",
              "Checked on our optima and on the cheapest solution of the shape the thesis "
              "describes (one swing through positive angles in I and II, a direct motion in "
              "III and IV). Pendulum qdot_max 10 rad/s and final time in [0.2, 4] s: neither "
              "is given by the thesis (see the next table).", "",
              "| claim | our optima | thesis-like solutions |", "|---|---|---|"]
    like = {c["claim"]: c for c in results["pendulum_claims"]["thesis_like"]}
    for c in results["pendulum_claims"]["optima"]:
        t = like.get(c["claim"])
        cell = "-" if t is None else \
            f"{'holds' if t['holds'] else 'does not hold'}: {t['because']}"
        lines.append(f"| {c['claim']} | {'holds' if c['holds'] else 'does not hold'}: "
                     f"{c['because']} | {cell} |")
    if "pendulum_invented_quantities" in results:
        lines += ["", "### Quantities the thesis does not give, and the MTG optimum they give", "",
                  "Columns: the pendulum MTGs' maximum velocity (rad/s), the final time's "
                  "upper bound (s), the optimum's cost and final time, and its velocity "
                  "reversals (1: the thesis' single swing in I and II).", "",
                  "| simulation | qdot_max | T_max | cost | T [s] | reversals |",
                  "|---|---|---|---|---|---|"]
        for r in results["pendulum_invented_quantities"]:
            mark = " (ours)" if r["default"] else ""
            ok = "" if r["success"] else " (NOT CONVERGED)"
            lines.append(f"| {r['simulation']} | {r['qdot_max']:g}{mark} | {r['T_max']:g} | "
                         f"{r['cost']:.4f}{ok} | {r['T']:.2f} | {r['reversals']} |")
    lines += ["", tables, "## Figures", ""]
    if note:
        lines.append(f"({note})")
    lines += [f"![{os.path.basename(p)}]({os.path.basename(p)})" for p in figures]
    lines += ["", "## Where the MTGs fall short of the experimental torques", "",
              "Table 3's MTGs at full activation on the experimental motion against OpenSim's "
              "ID torques. Columns: the share of frames where the MTG pulling the right way "
              "cannot produce the torque, the RMS of the shortfall over those frames, and that "
              "MTG with its mean torque-angle (fA) and torque-velocity (fV) factors there.", "",
              "| joint | frames short | RMS shortfall [N m] | limiting MTG (fA, fV) |",
              "|---|---|---|---|"]
    for j, r in results["mtg_capacity_shortfall"].items():
        why = f"{r['mtg']} ({r['fA']:.2f}, {r['fV']:.2f})" if r["mtg"] else "-"
        lines.append(f"| {j} | {100 * r['frames_short']:.0f} % | {r['rms_shortfall']:.1f} | "
                     f"{why} |")
    with open(os.path.join(out_dir, "report.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
