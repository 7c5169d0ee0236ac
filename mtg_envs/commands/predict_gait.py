"""``mtg-envs predict-gait``: predictive walking (half cycle, mirrored; smooth contact;
effort cost) compared with subject01's cycle: results.json, prediction.sto,
prediction.png."""

from __future__ import annotations

from ._common import UserError, add_model_arguments, check_model


def add_arguments(p, parser_class) -> None:
    add_model_arguments(p)
    p.add_argument("--out", default="out/predict_gait", help="output folder")
    p.add_argument("--speed", type=float, default=None,
                   help="average speed, m/s (None: subject01's, 1.12)")
    p.add_argument("--duration", nargs=2, type=float, default=None, metavar=("MIN", "MAX"),
                   help="bounds of the half cycle's duration, s (default 0.4 0.7)")
    p.add_argument("--intervals", type=int, default=None,
                   help="mesh intervals of the half cycle (None: 100, converged in the mesh "
                        "study of docs/contact.md; Moco's example uses 50)")
    p.add_argument("--starts", nargs="+", default=["tracking"], metavar="START",
                   help="initial guesses of a multi-start, the lowest cost kept: 'tracking' "
                        "(the contact tracking; default), 'td' (MTG models: the TD "
                        "prediction)")


def run(args) -> int:
    from ..jobs.predict_gait import MODELS, run_predict_gait

    check_model(args, MODELS)
    if args.duration is not None and not 0 < args.duration[0] < args.duration[1]:
        raise UserError(f"--duration MIN MAX contradict each other: need 0 < MIN < MAX, "
                        f"got {args.duration[0]:g} {args.duration[1]:g}")
    if args.speed is not None and not 0 < args.speed <= 3.0:
        raise UserError(f"--speed {args.speed:g} m/s is outside walking's (0, 3] m/s")
    if args.intervals is not None and args.intervals < 10:
        raise UserError(f"--intervals must be at least 10, got {args.intervals}")
    from ..jobs.predict_gait import check_starts

    try:
        starts = check_starts(args.model, args.starts)
    except ValueError as e:
        raise UserError(f"--starts: {e}") from None
    from ..data import subject01_trial

    subject01_trial()  # the data are there, before any solve
    run_predict_gait(args.out, args.model, args.fitted_table, args.speed,
                     tuple(args.duration) if args.duration else None, args.intervals,
                     starts=starts)
    return 0
