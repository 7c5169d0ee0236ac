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
    p.add_argument("--random-tasks", type=int, default=None, metavar="N",
                   help="goal-conditioned pendulum policies: N episodes with start and goal "
                        "drawn from the training range (seeded) instead of the "
                        "configuration's tasks")
    p.add_argument("--out", default="out/evaluate", help="output folder")
    p.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    p.add_argument("--device", default="cpu",
                   help="torch device the policies run on: cpu, cuda or cuda:<index>")


def run(args) -> int:
    from ..jobs.evaluate import run_evaluation

    if args.episodes is not None and args.episodes < 1:
        raise UserError(f"--episodes must be positive, got {args.episodes}")
    if args.seed is not None and args.seed < 0:
        raise UserError(f"--seed must be >= 0, got {args.seed}")
    if args.random_tasks is not None:
        if args.random_tasks < 1:
            raise UserError(f"--random-tasks must be positive, got {args.random_tasks}")
        if args.episodes is not None:
            raise UserError("give --episodes or --random-tasks, not both")
    from ..rl.training import torch_device

    device = torch_device(args.device)
    for run in args.runs:
        check_policy_folder(run)
        require_run_data(run)
        if args.random_tasks is not None:
            _check_goal_conditioned(run)
    from ..rl.training import REPORT_SEED

    run_evaluation(args.runs, episodes=args.episodes, out_dir=args.out,
                   seed=REPORT_SEED if args.seed is None else args.seed,
                   figures=not args.no_figures, random_tasks=args.random_tasks,
                   device=device)
    return 0


def _check_goal_conditioned(run) -> None:
    import os

    from ..rl.config import load_config

    config = load_config(os.path.join(run, "config.toml"))
    if not (config.env_id.startswith("mtg_envs/Pendulum")
            and config.eval_kwargs().get("task_range")):
        raise UserError(f"{run}: --random-tasks needs a goal-conditioned pendulum policy "
                        f"(env_kwargs task_range), not one on {config.env_id}")
