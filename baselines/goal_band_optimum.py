"""A pendulum policy's cost against the optimum that ends anywhere in the goal band (issue 18).

The evaluation's ratio (``mtg-envs evaluate``) divides an episode's cost by the
fixed-horizon optimum that ends at rest exactly on the goal; the episode counts as
reaching the goal within 1 deg and 0.1 rad/s (:func:`mtg_envs.rl.evaluation.goal_reached`),
so a policy can end inside that band for less than the optimum. This script re-evaluates
each run (or committed policy folder) as ``evaluate`` does (the same tasks and seeds) and
prints, per run, both ratios: over the exact end's optimum and over the band's
(:func:`mtg_envs.rl.ocp_reference.pendulum_band_ocp`, the same mesh with the end free in
the band), each as mean and worst, and how much less the band's optimum is.

Usage: ``python baselines/goal_band_optimum.py baselines/policies/pendulum-td-goal-dagger-200ep-taper-cosine
[--random-tasks 100] [--seed 20000]`` (I-IV: seconds; 100 random tasks: about 1 min TD,
3 min MTG here).
"""

import argparse
import os

import numpy as np

import mtg_envs  # noqa: F401  (registers the envs)
from mtg_envs.envs import env_kinds
from mtg_envs.jobs.evaluate import REPORT_SEED, evaluate_run
from mtg_envs.rl.config import load_config
from mtg_envs.rl.envs import make_single_env
from mtg_envs.rl.ocp_reference import pendulum_band_ocp


def run_config(run_dir):
    """The run's resolved configuration; ``SystemExit`` unless it is a pendulum run."""
    path = os.path.join(run_dir, "config.toml")
    if not os.path.isfile(path):
        raise SystemExit(f"mtg-envs: {run_dir}: no config.toml (a run or committed policy "
                         "folder is needed)")
    config = load_config(path)
    if env_kinds(config.env_id)[0] != "pendulum":
        raise SystemExit(f"mtg-envs: {run_dir}: a pendulum run is needed, not {config.env_id}")
    return config


def band_ratios(run_dir, config, random_tasks=None, seed=REPORT_SEED):
    """Per task of the run's evaluation: ``(RL cost, exact optimum, band optimum, goal
    reached)``."""
    result, _, _ = evaluate_run(run_dir, seed=seed, random_tasks=random_tasks)
    kind = env_kinds(config.env_id)[1]
    env = make_single_env(config, evaluation=True)
    rows = []
    for t in result["tasks"]:
        band = pendulum_band_ocp(kind, t["task"], env)
        if not band.success:
            raise SystemExit(f"mtg-envs: the band's optimum of {t['task']} did not converge")
        rows.append((t["rl_cost"], t["ocp_cost"], band.cost, t["goal_reached"]))
    env.close()
    return np.array(rows, float)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", help="run or committed policy folders (pendulum)")
    ap.add_argument("--random-tasks", type=int, default=None,
                    help="N random tasks as evaluate --random-tasks (default: I-IV)")
    ap.add_argument("--seed", type=int, default=REPORT_SEED, help="the first task's seed")
    args = ap.parse_args(argv)
    if args.random_tasks is not None and args.random_tasks < 1:
        raise SystemExit(f"mtg-envs: --random-tasks must be positive, got {args.random_tasks}")
    configs = [run_config(run) for run in args.runs]  # every folder checked first
    for run, config in zip(args.runs, configs):
        rows = band_ratios(run, config, args.random_tasks, args.seed)
        rl, exact, band, reached = rows.T
        over_exact, over_band = rl / exact, rl / band
        tasks = "I-IV" if args.random_tasks is None else f"random, seeds {args.seed} on"
        print(f"{run}: {len(rows)} tasks ({tasks}), goal reached in {int(reached.sum())}")
        print(f"  over the exact end's optimum: mean {over_exact.mean():.4f}, worst "
              f"{over_exact.max():.4f}")
        print(f"  over the goal band's optimum: mean {over_band.mean():.4f}, worst "
              f"{over_band.max():.4f}; within 2 % of it in {int((over_band <= 1.02).sum())}")
        print(f"  the band's optimum / the exact end's: {(band / exact).min():.4f} to "
              f"{(band / exact).max():.4f}")
        if args.random_tasks is None:
            print("  per task (over exact, over band): " + ", ".join(
                f"{a:.4f} / {b:.4f}" for a, b in zip(over_exact, over_band)))


if __name__ == "__main__":
    main()
