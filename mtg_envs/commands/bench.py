"""``mtg-envs bench``: environment steps per second, as ratios to Walker2d-v5 and raw
mj_step measured in the same run."""

from __future__ import annotations

from ._common import UserError, require_data


def add_arguments(p, parser_class) -> None:
    p.add_argument("--seconds", type=float, default=2.0, help="timed seconds per env")
    p.add_argument("--rounds", type=int, default=2, help="interleaved rounds (best kept)")
    p.add_argument("--vector-envs", type=int, default=16,
                   help="envs of the vector-env and PPO comparisons (0: skip them)")
    p.add_argument("--ppo-steps", type=int, default=16384,
                   help="PPO env steps per throughput run (0: skip; needs the rl extra)")


def run(args) -> int:
    if args.rounds < 1 or not args.seconds > 0:
        raise UserError(f"--rounds must be a positive integer and --seconds positive, got "
                        f"{args.rounds} and {args.seconds}")
    if args.vector_envs < 0 or args.ppo_steps < 0 or (args.ppo_steps and not args.vector_envs):
        raise UserError(f"--vector-envs and --ppo-steps must be >= 0 (PPO needs vector envs), "
                        f"got {args.vector_envs} and {args.ppo_steps}")
    require_data("mtg_envs/GaitTrackMTG-v1")  # the gait envs it times need the data
    from ..jobs.bench import run_benchmark
    run_benchmark(seconds=args.seconds, rounds=args.rounds, vector_envs=args.vector_envs,
                  ppo_steps=args.ppo_steps)
    return 0
