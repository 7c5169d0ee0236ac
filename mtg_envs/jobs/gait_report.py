"""The inverse-dynamics check of a HAT model on a trial, as a table and a figure.

``mtg-envs gait-id`` runs it: our CasADi inverse dynamics of the model (default
``assets/hat2d.xml``) with the trial's coordinates (6 Hz zero-lag low-pass) and measured
GRF, against OpenSim's ID results of the trial (default subject01; a trial without an ID
file: the pelvis residuals our ID leaves, and the joint torques), over the first full
right-foot gait cycle, or the ``window`` given, or (a trial without a full cycle) the
whole trial. Prints the RMSE per coordinate (thesis eq. 9), writes ``gait_id.json`` and
``gait_id.png`` (coordinates, our torques beside OpenSim's, GRF, with the gait events).
"""

from __future__ import annotations

import json
import os

import mujoco
import numpy as np

from ..assets_path import asset_path
from ..data import subject01_trial
from ..dynamics import compare_with_opensim, trial_inverse_dynamics
from ..dynamics.trial_id import dof_order


def run_gait_id(out_dir="out/gait_id", xml_file="hat2d.xml", plot=True, trial_files=None,
                window=None) -> dict:
    """``trial_files``: ``(coordinates, grf, external_loads[, inverse_dynamics])`` paths of
    another trial (OpenSim formats); ``window``: ``(t0, t1)`` in s."""
    from ..data import GaitTrial
    from ..dynamics.trial_id import in_model_coordinates

    model = mujoco.MjModel.from_xml_path(asset_path(xml_file))
    if trial_files is None:
        full, label = subject01_trial(), "subject01"
    else:
        full = GaitTrial.from_files(*trial_files)
        label = os.path.basename(trial_files[0])
    if window is not None:
        cycle, which = full.window(*window), "window"
    else:
        try:
            cycle, which = full.gait_cycle("calcn_r"), "right gait cycle"
        except ValueError:  # no full cycle in the data: the whole trial
            cycle, which = full, "whole trial (no full right gait cycle)"
    full = in_model_coordinates(full, model)
    cycle = in_model_coordinates(cycle, model)
    os.makedirs(out_dir, exist_ok=True)
    result = {"window_s": [float(cycle.time[0]), float(cycle.time[-1])],
              "frames": len(cycle.time),
              "events": {k: {"heel_strikes": v.heel_strikes, "toe_offs": v.toe_offs}
                         for k, v in full.events.items()}}
    head = (f"{label}, {which} {cycle.time[0]:.3f}-{cycle.time[-1]:.3f} s "
            f"({len(cycle.time)} frames), model {xml_file}")
    if cycle.id_torques is not None:
        errors = compare_with_opensim(cycle, model)
        print(f"{head}: RMSE of our ID against OpenSim's")
        for name, e in errors.items():
            unit = "N" if name in ("pelvis_tx", "pelvis_ty") else "N m"
            print(f"  {name:18s} {e:7.3f} {unit}")
        result["rmse"] = errors
        result["torque_source"] = cycle.torque_source
    else:  # no ID file: what our ID leaves at the pelvis is what the data do not explain
        ours = trial_inverse_dynamics(cycle, model)
        names = [model.joint(j).name for j in range(model.njnt)]
        print(f"{head}: no ID file; our ID's pelvis residuals (the loads the GRF leave "
              "unexplained) and joint torques")
        result["residuals"], result["torques"] = {}, {}
        for i, name in enumerate(names):
            col = ours[:, i]
            entry = {"rms": float(np.sqrt(np.mean(col ** 2))), "max_abs": float(np.abs(col).max())}
            unit = "N" if name in ("pelvis_tx", "pelvis_ty") else "N m"
            (result["residuals"] if name.startswith("pelvis") else result["torques"])[name] = entry
            print(f"  {name:18s} RMS {entry['rms']:8.2f} {unit}, max {entry['max_abs']:8.2f} {unit}")
        from ..dynamics.trial_id import OWN_ID_SOURCE

        result["torque_source"] = OWN_ID_SOURCE
    with open(os.path.join(out_dir, "gait_id.json"), "w") as f:
        json.dump(result, f, indent=2)
    if plot:
        path = os.path.join(out_dir, "gait_id.png")
        try:
            plot_gait_cycle(full, cycle, model, path, f"{label}, {which}",
                            os.path.basename(xml_file))
            print(f"saved {path}")
        except ImportError:
            print("note: figure skipped: matplotlib is not installed (pip install matplotlib, "
                  "or the `plot` extra)")
    return result


def plot_gait_cycle(full, cycle, model, path, title="subject01 right gait cycle",
                    model_name="hat2d.xml"):
    """Coordinates, ID torques (ours and OpenSim's) and GRF of the cycle, with events."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = dof_order(cycle, model)
    ours = trial_inverse_dynamics(cycle, model)
    names = [model.joint(j).name for j in range(model.njnt)]
    joints = ["lumbar_extension", "hip_flexion_r", "knee_angle_r", "ankle_angle_r",
              "hip_flexion_l", "knee_angle_l", "ankle_angle_l"]
    t = cycle.time
    fig, axes = plt.subplots(3, len(joints), figsize=(3.0 * len(joints), 8), sharex=True)
    for k, joint in enumerate(joints):
        i = names.index(joint)
        c = cycle.column(joint)
        axes[0, k].plot(t, np.degrees(cycle.q[:, c]), color="k")
        axes[0, k].set_title(joint)
        if cycle.id_torques is not None:
            axes[1, k].plot(t, cycle.id_torques[:, cols[i]], "k--", label="OpenSim ID")
        axes[1, k].plot(t, ours[:, i], color="tab:red", label=f"ours ({model_name})")
    axes[0, 0].set_ylabel("angle [deg]")
    axes[1, 0].set_ylabel("torque [N m]")
    axes[1, 0].legend(fontsize=7)
    for k, (body, load) in enumerate(cycle.loads.items()):
        ax = axes[2, k]
        ax.plot(t, load.force[:, 1], label="vertical")
        ax.plot(t, load.force[:, 0], label="fore-aft")
        ax.set_title(f"GRF on {body}")
        ax.set_ylabel("force [N]")
        ax.legend(fontsize=7)
    for ax in axes[2, len(cycle.loads):]:
        ax.axis("off")
    colours = {"calcn_r": "tab:blue", "calcn_l": "tab:green"}
    for body, ev in full.events.items():
        for kind, times, style in (("HS", ev.heel_strikes, "-"), ("TO", ev.toe_offs, ":")):
            for tt in times:
                if t[0] - 1e-9 <= tt <= t[-1] + 1e-9:
                    for ax in axes[:, :].ravel():
                        if ax.axison:
                            ax.axvline(tt, color=colours.get(body, "grey"), ls=style, lw=0.8)
    for ax in axes[-1]:
        if ax.axison:
            ax.set_xlabel("time [s]")
    fig.suptitle(f"{title}: coordinates, ID torques, GRF "
                 "(vertical lines: heel strike solid, toe off dotted; blue right, green left)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
