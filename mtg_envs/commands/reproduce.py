"""``mtg-envs reproduce``: the thesis' optimal control experiments: results.json, Tables
7-13 beside the thesis', figures, report."""

from __future__ import annotations

from ._common import UserError

#: The coarsest tracking mesh reproduce accepts (the default is 58 on the thesis' window).
MIN_INTERVALS = 20


def add_arguments(p, parser_class) -> None:
    p.add_argument("--out", default="out/reproduce", help="output folder")
    p.add_argument("--quick", action="store_true", help="a subset (about a minute)")
    p.add_argument("--fraction", type=float, default=0.8,
                   help="fraction of the gait cycle tracked, from the heel strike "
                        "(0.8: the thesis' window; 1.0: the full cycle)")
    p.add_argument("--scheme", default="trapezoidal",
                   choices=["trapezoidal", "hermite-simpson", "radau"],
                   help="tracking collocation")
    p.add_argument("--intervals", type=int, default=None,
                   help="tracking mesh intervals (None: 60 per second, one per frame "
                        "of subject01)")


def run(args) -> int:
    from ..jobs.reproduce import run_reproduction

    if not 0 < args.fraction <= 1:
        raise UserError(f"--fraction must be in (0, 1], got {args.fraction}")
    if args.intervals is not None and args.intervals < MIN_INTERVALS:
        # the errors are measured on the mesh's nodes: on a handful of them the tracking
        # "meets" every target while saying nothing about the motion between them
        raise UserError(f"--intervals must be at least {MIN_INTERVALS} (the RMSE is taken "
                        f"on the mesh nodes), got {args.intervals}")
    run_reproduction(args.out, quick=args.quick, fraction=args.fraction,
                     scheme=args.scheme, intervals=args.intervals)
    return 0
