"""``mtg-envs demo``: roll out both pendulum envs through the thesis' four simulations with
a computed-torque controller; print costs, save a rendered frame of each."""

from __future__ import annotations

from ._common import UserError


def add_arguments(p, parser_class) -> None:
    p.add_argument("--out", default="out/demo", help="output folder")
    p.add_argument("--presets", nargs="+", default=["I", "II", "III", "IV"],
                   help="thesis simulations to run (I II III IV)")
    p.add_argument("--no-gait", action="store_true",
                   help="skip the HAT inverse-dynamics check on subject01")


def run(args) -> int:
    from ..envs.pendulum import PRESETS_DEG

    bad = [p for p in args.presets if p not in PRESETS_DEG]
    if bad:
        raise UserError(f"unknown --presets {bad[0]!r}; the thesis' simulations are "
                        f"{' '.join(PRESETS_DEG)}")
    from ..jobs.demo import run_demo

    run_demo(args.out, tuple(args.presets), gait=not args.no_gait)
    return 0
