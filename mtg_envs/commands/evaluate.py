"""``mtg-envs evaluate``: trained policies against the optimal control solutions of the same
tasks (tables, JSON, figures)."""

from __future__ import annotations

from ._common import UserError, check_policy_folder, require_run_data


def add_arguments(p, parser_class) -> None:
    p.add_argument("runs", nargs="+", help="run folders (out/train/<config>/seed<k>) or "
                   "policy folders (baselines/policies/<name>)")
    p.add_argument("--episodes", type=int, default=None,
                   help="evaluation episodes per run (None: the configuration's)")
    p.add_argument("--seed", type=int, default=None,
                   help="first episode seed (default 20000: apart from the training envs' "
                        "and from the learning curve's 10000 on)")
    p.add_argument("--out", default="out/evaluate", help="output folder")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")


def run(args) -> int:
    from ..jobs.evaluate import run_evaluation

    if args.episodes is not None and args.episodes < 1:
        raise UserError(f"--episodes must be positive, got {args.episodes}")
    if args.seed is not None and args.seed < 0:
        raise UserError(f"--seed must be >= 0, got {args.seed}")
    for run in args.runs:
        check_policy_folder(run)
        require_run_data(run)
    from ..rl.training import REPORT_SEED

    run_evaluation(args.runs, episodes=args.episodes, out_dir=args.out,
                   seed=REPORT_SEED if args.seed is None else args.seed,
                   figures=not args.no_figures)
    return 0
