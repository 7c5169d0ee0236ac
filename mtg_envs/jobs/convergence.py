"""``mtg-envs convergence``: timestep convergence and stability of the MTG environments.

For each MTG environment, one seeded episode (random excitations, held over each env
step) at 2, 1 and 0.5 ms against a converged 0.1 ms run: free floating (contact and
gravity off), with contact and gravity, and with either alone, the MTGs' velocity
dependence integrated implicitly (the default) and, free floating and with both,
explicitly (``mtg_implicit=False``, for comparison). Prints per-dof tables and a
summary; then how far the torque each 2 ms step integrates is from the MTG model's
torque after the step (``linearisation_residual``); writes ``convergence.json``.
"""

from __future__ import annotations

import json
import os

from ..analysis.convergence import (GAIT_NO_TERMINATION, linearisation_residual,
                                timestep_convergence)

CASES = (
    # label, env id, kwargs, reset phase, env steps
    ("gait", "mtg_envs/GaitTrackMTG-v1", GAIT_NO_TERMINATION, 0.3, 40),
    ("pendulum", "mtg_envs/PendulumMTG-v1", {}, None, 100),
)
#: MuJoCo's own sensitivity to the timestep with contact: the torque-driven twin, no
#: torques at all, from the same state (the baseline for the MTG env's contact case).
TD_BASELINE = ("mtg_envs/GaitTrackTorque-v1", GAIT_NO_TERMINATION, 0.3, 40)


def run_convergence(out_dir="out/convergence", seed=0, timesteps=(0.002, 0.001, 0.0005)):
    """Run every case, print the tables, write ``convergence.json``; returns the summary."""
    os.makedirs(out_dir, exist_ok=True)
    summary = []
    for label, env_id, kwargs, phase, steps in CASES:
        for contact, gravity, implicit in ((False, False, True), (True, True, True),
                                           (False, True, True), (True, False, True),
                                           (False, False, False), (True, True, False)):
            if label == "pendulum" and contact:  # the pendulum's model has no contacts
                continue
            result = timestep_convergence(
                env_id, timesteps=timesteps, contact=contact, gravity=gravity, seed=seed,
                phase=phase, steps=steps, env_kwargs={**kwargs, "mtg_implicit": implicit})
            scheme = "implicit" if implicit else "explicit"
            print(f"\n[{scheme}] " + "\n".join(result.table()), flush=True)
            for run in result.runs:
                rms, peak = result.rms_error(run), result.peak_ratio(run)
                summary.append({
                    "env": env_id, "case": result.case,
                    "scheme": scheme, "timestep_ms": run.timestep * 1e3,
                    "worst_rms_rad_s": float(rms.max()),
                    "worst_rms_dof": result.dof_names[int(rms.argmax())],
                    "worst_peak_ratio": float(peak.max()),
                    "worst_angle_rms_deg": float(result.angle_rms_deg(run).max()),
                    "rms_rad_s": dict(zip(result.dof_names, map(float, rms))),
                    "peak_ratio": dict(zip(result.dof_names, map(float, peak))),
                    "stability_number": float(run.stability) if implicit else None,
                })
    env_id, kwargs, phase, steps = TD_BASELINE
    result = timestep_convergence(env_id, timesteps=timesteps, contact=True, seed=seed,
                                  phase=phase, steps=steps, env_kwargs=kwargs, action_scale=0.0)
    print("\n[torque-driven twin, zero torques] " + "\n".join(result.table()), flush=True)
    for run in result.runs:
        rms = result.rms_error(run)
        summary.append({"env": env_id + " (zero torque)", "case": result.case,
                        "scheme": "-", "timestep_ms": run.timestep * 1e3,
                        "worst_rms_rad_s": float(rms.max()),
                        "worst_rms_dof": result.dof_names[int(rms.argmax())],
                        "worst_peak_ratio": float(result.peak_ratio(run).max()),
                        "worst_angle_rms_deg": float(result.angle_rms_deg(run).max()),
                        "stability_number": None})
    print(f"\nsummary (seed {seed}; worst dof RMS velocity error against 0.1 ms, "
          "worst peak ratio)")
    print(f"{'env':<42}{'case':<22}{'scheme':<10}{'step':>7}{'rms rad/s':>11}  "
          f"{'dof':<18}{'peak':>7}{'angle deg':>10}{'h eig(M^-1 B)':>15}")
    for row in summary:
        stab = "" if row["stability_number"] is None else f"{row['stability_number']:.1f}"
        print(f"{row['env']:<42}{row['case']:<22}{row['scheme']:<10}"
              f"{row['timestep_ms']:>5g}ms{row['worst_rms_rad_s']:>11.3f}  "
              f"{row['worst_rms_dof']:<18}{row['worst_peak_ratio']:>6.2f}x"
              f"{row['worst_angle_rms_deg']:>10.2f}{stab:>15}")
    residual = linearisation_residual(seed=seed)
    print(f"\nintegrated MTG torque against the MTG torque after the step, "
          f"{residual['env']}, {residual['physics_steps']} physics steps of 2 ms, N m:")
    print(f"  {'joint':<18}{'implicit rms':>13}{'max':>8}{'explicit rms':>14}{'max':>8}")
    for j in residual["implicit_rms"]:
        print(f"  {j:<18}{residual['implicit_rms'][j]:>13.2f}{residual['implicit_max'][j]:>8.1f}"
              f"{residual['explicit_rms'][j]:>14.2f}{residual['explicit_max'][j]:>8.1f}")
    path = os.path.join(out_dir, "convergence.json")
    with open(path, "w") as f:
        json.dump({"seed": seed, "reference_timestep_ms": 0.1, "rows": summary,
                   "linearisation_residual": residual}, f, indent=1)
    print(f"wrote {path}")
    return summary
