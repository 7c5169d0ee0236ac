"""``mtg-envs convergence``: timestep convergence and stability of the MTG environments
(implicit and explicit MTG integration)."""

from __future__ import annotations

from ._common import UserError


def add_arguments(p, parser_class) -> None:
    p.add_argument("--out", default="out/convergence", help="output folder")
    p.add_argument("--seed", type=int, default=0, help="seed of the reset and the actions")


def run(args) -> int:
    if args.seed < 0:
        raise UserError(f"--seed must be >= 0, got {args.seed}")
    from ..jobs.convergence import run_convergence

    run_convergence(args.out, seed=args.seed)
    return 0
