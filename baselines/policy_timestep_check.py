"""A gait policy's report row at the env's physics step and at finer ones (a convergence check).

Plays a run or committed policy folder as ``mtg-envs evaluate`` does (deterministic, report
seeds 20000 on) in its own env at the default 2 ms physics step and at the steps given, the
``frame_skip`` scaled so that the env step (8 ms), the observations and the policy's clock
stay the same (the MJCF copied with another ``<option timestep>``:
:func:`mtg_envs.analysis.convergence.config_with_timestep`). Prints per step the share of
full episodes and the mean joint RMSE.

Usage: ``MTG_ENVS_DATA=... python baselines/policy_timestep_check.py FOLDER [FOLDER ...]
[--timesteps 0.001] [--episodes 10]`` (about 1 min per folder and step here).
"""

import argparse
import tempfile

import mtg_envs  # noqa: F401  (registers the envs)
from mtg_envs.analysis.convergence import config_with_timestep
from mtg_envs.jobs.evaluate import REPORT_SEED
from mtg_envs.rl.envs import make_single_env
from mtg_envs.rl.evaluation import Policy, run_episodes, summarise
from mtg_envs.rl.training import load_run


def play(env, model, normalizer, episodes):
    """Summary of ``episodes`` report episodes of the policy in ``env``."""
    records = run_episodes(Policy(model, normalizer), env, episodes, seed=REPORT_SEED,
                           keep_trajectories=False)
    return summarise(records)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", help="run or committed policy folders")
    ap.add_argument("--timesteps", type=float, nargs="+", default=[0.001])
    ap.add_argument("--episodes", type=int, default=10)
    args = ap.parse_args(argv)
    for folder in args.folders:
        config, model, normalizer, _ = load_run(folder)
        default = make_single_env(config, evaluation=True)
        for timestep in [None, *args.timesteps]:
            with tempfile.TemporaryDirectory() as tmp:
                env = default if timestep is None else make_single_env(
                    config_with_timestep(config, default, timestep, tmp), evaluation=True)
                step_s = env.unwrapped.model.opt.timestep
                s = play(env, model, normalizer, args.episodes)
                if env is not default:
                    env.close()
            print(f"{folder}: {step_s * 1e3:g} ms physics step, {100 * s['full_fraction']:.0f} % "
                  f"full, {s['mean_joint_tracking_rmse_deg']['mean']:.2f} deg mean joint RMSE, "
                  f"ended by {s['terminations'] or 'none'}", flush=True)
        default.close()


if __name__ == "__main__":
    main()
