"""``mtg-envs export-policy``: copy a finished run's policy into a folder small enough to
commit (model without optimiser state, normalisation, config, credit)."""

from __future__ import annotations

import os

from ._common import UserError, check_output_folder, check_policy_folder


def add_arguments(p, parser_class) -> None:
    p.add_argument("run", help="run folder (out/train/<config>/seed<k>)")
    p.add_argument("dest", help="target folder, e.g. baselines/policies/<name>")
    p.add_argument("--checkpoint", type=int, default=None, metavar="STEPS",
                   help="export the run's checkpoint at STEPS env steps instead of its final "
                        "policy (e.g. the imitated policy before RL)")
    p.add_argument("--force", action="store_true",
                   help="replace the files of a policy already in DEST")


def run(args) -> int:
    if args.checkpoint is None:
        check_policy_folder(args.run)
    elif not os.path.exists(os.path.join(args.run, "config.toml")):
        raise UserError(f"{args.run}: no config.toml: give a run folder (out/train/<config>/"
                        "seed<k>)")
    check_output_folder(args.dest, "DEST")
    if os.path.isdir(args.dest) and os.listdir(args.dest) and not args.force:
        raise UserError(f"{args.dest} holds files already (a policy?): choose another folder, "
                        "or --force to replace them")
    if os.path.abspath(args.dest) == os.path.abspath(args.run):
        raise UserError(f"{args.dest} is the run folder itself")
    from ..jobs.train import export_policy

    if args.checkpoint is not None and not os.path.exists(os.path.join(
            args.run, "checkpoints", f"model_{args.checkpoint}.zip")):
        raise UserError(f"{args.run}: no checkpoint at {args.checkpoint} steps "
                        "(checkpoints/model_<steps>.zip)")
    print(f"wrote {export_policy(args.run, args.dest, args.checkpoint)}")
    return 0
