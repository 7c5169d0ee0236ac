"""``mtg-envs export-policy``: copy a finished run's policy into a folder small enough to
commit (model without optimiser state, normalisation, config, credit)."""

from __future__ import annotations

from ._common import check_policy_folder


def add_arguments(p, parser_class) -> None:
    p.add_argument("run", help="run folder (out/train/<config>/seed<k>)")
    p.add_argument("dest", help="target folder, e.g. baselines/policies/<name>")


def run(args) -> int:
    from ..jobs.train import export_policy

    check_policy_folder(args.run)
    print(f"wrote {export_policy(args.run, args.dest)}")
    return 0
