"""``mtg-envs train``: train stable-baselines3 agents from configurations (logs,
evaluations, checkpoints under --out)."""

from __future__ import annotations

from ._common import UserError, require_data


def add_arguments(p, parser_class) -> None:
    p.add_argument("configs", nargs="*", help="bundled configuration names or TOML paths")
    p.add_argument("--list", action="store_true", help="list the bundled configurations")
    p.add_argument("--seeds", type=int, nargs="+", default=[0], help="seeds, one run each")
    p.add_argument("--out", default="out/train", help="runs go to OUT/<config>/seed<k>")
    p.add_argument("--resume", action="store_true",
                   help="continue the runs from their latest checkpoints")
    p.add_argument("--timesteps", type=int, default=None,
                   help="override the configurations' total_timesteps (with --resume, a "
                        "larger budget extends a finished run; run.json records it)")
    p.add_argument("--threads", type=int, default=1,
                   help="torch threads (one: two made PPO about 10x slower on 2 cores)")
    p.add_argument("--device", default="cpu",
                   help="torch device of the networks: cpu, cuda or cuda:<index> (a CUDA "
                        "device must be present)")


def run(args) -> int:
    from ..rl.config import available_configs, load_config

    if args.list:
        print("\n".join(available_configs()))
        return 0
    if not args.configs:
        raise UserError("name at least one configuration (mtg-envs train --list)")
    if args.threads < 1:
        raise UserError(f"--threads must be positive, got {args.threads}")
    from ..rl.training import torch_device

    device = torch_device(args.device)  # RunError: one line, before anything is loaded
    for name in args.configs:  # the data are there, before any training
        config = load_config(name)
        require_data(config.env_id, config.env_kwargs)
    from ..jobs.train import check_train_args, run_training

    try:
        check_train_args(args.configs, args.seeds, args.out, args.resume, args.timesteps)
    except ValueError as e:
        raise UserError(str(e)) from None
    run_training(args.configs, args.seeds, args.out, args.resume, args.timesteps,
                 args.threads, device=device)
    return 0
