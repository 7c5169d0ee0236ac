"""``mtg-envs convert-osim``: write <name>_body.xml, <name>.xml (torque driven) and
<name>_mtg.xml from a gait10dof18musc-family .osim."""

from __future__ import annotations

import os

from ._common import UserError


def add_arguments(p, parser_class) -> None:
    p.add_argument("osim", help="the .osim file")
    p.add_argument("--out", default=".", help="output folder")
    p.add_argument("--name", default="hat2d", help="model name (file prefix)")


def run(args) -> int:
    from ..models import convert

    if not os.path.isfile(args.osim):
        raise UserError(f"{args.osim}: no such .osim file")
    for path in convert(args.osim, args.out, name=args.name):
        print(f"wrote {path}")
    return 0
