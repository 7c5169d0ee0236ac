"""The pendulum OCP expert as a policy, and where an imitated policy's excess arises (issue 18).

``expert CONFIG``: :class:`mtg_envs.control.PendulumOCPExpert` plays the random tasks that
``mtg-envs evaluate --random-tasks N`` draws (seeds ``--seed`` on) in the configuration's
evaluation env, its actions mapped into the agent's as the imitation maps its labels
(``--two-activations``: the MTG env's own flexor and extensor activations instead of the
policy's one net command per pair; ``--timestep T``: the env's physics at step ``T`` s,
the env step kept; ``--frame-skip K``: env steps of ``K`` physics steps instead, the
expert's OCP with one interval per env step as always). Prints its cost over each task's
fixed-horizon optimum (mean, worst, goals reached, within 2 % with the goal reached, the
worst tasks): the floor an imitation of this expert can reach in that env.

``handover RUN --task-seeds S [S ...]``: on each of those random tasks, the policy of a run
or committed policy folder plays the first ``s`` env steps and the expert the rest, then
the other way round, for each ``s`` of ``--steps``: which part of the episode the policy's
excess over the optimum comes from.

Usage: ``python baselines/pendulum_expert_check.py expert pendulum-td-goal-dagger-200ep``
(about 2.5 min TD, 7 min MTG here); ``python baselines/pendulum_expert_check.py handover
baselines/policies/pendulum-td-goal-dagger-200ep --task-seeds 20027 20075`` (1 min).
"""

import argparse
import itertools
import tempfile

import numpy as np

import mtg_envs  # noqa: F401  (registers the envs)
from mtg_envs.control import PendulumOCPExpert
from mtg_envs.envs import env_kinds
from mtg_envs.jobs.evaluate import REPORT_SEED
from mtg_envs.rl.evaluation import goal_reached, run_episodes


def task_cost(env, play, seed):
    """One episode of random task ``seed`` (:func:`mtg_envs.rl.evaluation.run_episodes`)
    with ``play(step index, obs)`` choosing the action; ``(cost over the optimum, final
    angle error deg, final velocity rad/s, optimum)``."""
    from mtg_envs.rl.ocp_reference import pendulum_ocp

    steps = itertools.count()
    rec = run_episodes(lambda obs: play(next(steps), obs), env, 1, seed=seed,
                       keep_trajectories=False)[0]
    optimum = pendulum_ocp(env_kinds(env.unwrapped.spec.id)[1], rec["task"], env).cost
    return (rec["cost"] / optimum, rec["final_angle_error_deg"], rec["final_velocity"],
            optimum)


def expert_player(env):
    """``(expert, play)``: the expert and a ``play`` that answers with its action in the
    agent's units."""
    from mtg_envs.rl.imitation import agent_action_map

    expert, to_agent = PendulumOCPExpert(env), agent_action_map(env)
    return expert, lambda k, obs: to_agent(expert())


def expert_env(config, two_activations, timestep, folder, frame_skip=None):
    """The configuration's evaluation env (``two_activations``: without its wrappers; at
    physics step ``timestep`` s, or with ``frame_skip`` physics steps per env step, where
    given)."""
    import dataclasses

    import gymnasium as gym

    from mtg_envs.analysis.convergence import config_with_timestep
    from mtg_envs.rl.envs import make_single_env

    if frame_skip:
        config = dataclasses.replace(config, env_kwargs={**config.env_kwargs,
                                                         "frame_skip": frame_skip})
    if timestep:
        probe = make_single_env(config, evaluation=True)
        config = config_with_timestep(config, probe, timestep, folder)
        probe.close()
    if two_activations:
        if env_kinds(config.env_id)[1] != "MTG":
            raise SystemExit("--two-activations needs an MTG configuration")
        return gym.make(config.env_id, **config.eval_kwargs())
    return make_single_env(config, evaluation=True)


def run_expert(args):
    from mtg_envs.rl.config import load_config

    config = load_config(args.config)
    if not config.eval_kwargs().get("task_range"):
        raise SystemExit(f"{config.name}: not a goal-conditioned pendulum configuration")
    with tempfile.TemporaryDirectory() as tmp:
        env = expert_env(config, args.two_activations, args.timestep, tmp, args.frame_skip)
        base = env.unwrapped
        expert, play = expert_player(env)
        rows = []
        for k in range(args.tasks):
            expert.reset()
            ratio, err, vel, optimum = task_cost(env, play, args.seed + k)
            rows.append((ratio, args.seed + k, optimum, err, vel, goal_reached(err, vel),
                         dict(base.task)))
        step_ms, env_ms = base.model.opt.timestep * 1e3, base.dt * 1e3
        env.close()
    ratios = np.array([r[0] for r in rows])
    goals = sum(r[5] for r in rows)
    within = sum(r[5] and r[0] <= 1.02 for r in rows)
    print(f"{config.name}, the OCP expert alone ({'two activations per pair' if args.two_activations else 'the agent actions'}"
          f", {step_ms:g} ms physics step, {env_ms:g} ms env step), {args.tasks} random tasks from seed {args.seed}: "
          f"mean {ratios.mean():.4f}, worst {ratios.max():.4f}, best {ratios.min():.4f}; goal "
          f"reached in {goals}, within 2 % with it in {within}; expert {expert.stats['solves']} "
          f"solves, {expert.stats['failed']} failed")
    for r in sorted(rows, key=lambda r: -r[0])[:args.worst]:
        print(f"  seed {r[1]}: {r[0]:.4f} (optimum {r[2]:.5f}, excess {r[0] * r[2] - r[2]:.6f}; "
              f"{np.degrees(r[6]['q_ini']):+.1f} -> {np.degrees(r[6]['q_fin']):+.1f} deg; final "
              f"{r[3]:+.2f} deg, {r[4]:+.3f} rad/s)")


def run_handover(args):
    from mtg_envs.rl.envs import make_single_env
    from mtg_envs.rl.evaluation import Policy
    from mtg_envs.rl.training import load_run

    config, model, normalizer, _ = load_run(args.run)
    env = make_single_env(config, evaluation=True)
    policy = Policy(model, normalizer)
    expert, expert_play = expert_player(env)
    for seed in args.task_seeds:
        for first in ("policy", "expert"):
            out = []
            for s in args.steps:
                expert.reset()

                def play(k, obs, s=s, first=first):
                    u = expert_play(k, obs)  # asked every step: its warm start follows on
                    return policy(obs) if (k < s) == (first == "policy") else u

                ratio, err, vel, _ = task_cost(env, play, seed)
                out.append(f"{s}: {ratio:.4f} ({err:+.2f} deg, {vel:+.3f} rad/s)")
            print(f"task seed {seed}, the {first} first for s steps, then the "
                  f"{'expert' if first == 'policy' else 'policy'}: " + "; ".join(out), flush=True)
    env.close()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="job", required=True)
    e = sub.add_parser("expert", help="the expert alone on random tasks")
    e.add_argument("config")
    e.add_argument("--tasks", type=int, default=100)
    e.add_argument("--seed", type=int, default=REPORT_SEED)
    e.add_argument("--two-activations", action="store_true")
    e.add_argument("--timestep", type=float, default=None)
    e.add_argument("--frame-skip", type=int, default=None)
    e.add_argument("--worst", type=int, default=5)
    h = sub.add_parser("handover", help="policy then expert, expert then policy")
    h.add_argument("run")
    h.add_argument("--task-seeds", type=int, nargs="+", required=True)
    h.add_argument("--steps", type=int, nargs="+", default=[0, 30, 60, 80, 90, 95, 98, 100])
    args = ap.parse_args(argv)
    (run_expert if args.job == "expert" else run_handover)(args)


if __name__ == "__main__":
    main()
