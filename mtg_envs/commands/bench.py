"""``mtg-envs bench``: environment steps per second, as ratios to Walker2d-v5 and raw
mj_step measured in the same run."""

from __future__ import annotations

from ._common import UserError, require_data


def add_arguments(p, parser_class) -> None:
    p.add_argument("--seconds", type=float, default=2.0, help="timed seconds per env")
    p.add_argument("--rounds", type=int, default=2, help="interleaved rounds (best kept)")


def run(args) -> int:
    if args.rounds < 1 or not args.seconds > 0:
        raise UserError(f"--rounds must be a positive integer and --seconds positive, got "
                        f"{args.rounds} and {args.seconds}")
    require_data("mtg_envs/GaitTrackMTG-v1")  # the gait envs it times need the data
    from ..jobs.bench import run_benchmark
    run_benchmark(seconds=args.seconds, rounds=args.rounds)
    return 0
