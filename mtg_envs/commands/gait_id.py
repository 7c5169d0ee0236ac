"""``mtg-envs gait-id``: inverse dynamics of hat2d.xml on subject01 against OpenSim's ID:
RMSE table, JSON and figure."""

from __future__ import annotations

from ._common import UserError, check_trial_files


def add_arguments(p, parser_class) -> None:
    p.add_argument("--out", default="out/gait_id", help="output folder")
    p.add_argument("--model", default="hat2d.xml",
                   help="MJCF of the HAT model (e.g. convert-osim's output)")
    p.add_argument("--trial", nargs="+", metavar="FILE",
                   help="another trial: coordinates, GRF, ExternalLoads .xml and, if it "
                        "has one, ID files (without: our ID's pelvis residuals)")
    p.add_argument("--window", nargs=2, type=float, metavar=("T0", "T1"),
                   help="a time window, s (None: the first right gait cycle, or the "
                        "whole trial if it holds none)")


def run(args) -> int:
    from ..jobs.gait_report import run_gait_id

    check_trial_files(args.model, args.trial)
    if args.window is not None and not args.window[0] < args.window[1]:
        raise UserError(f"--window must have T0 < T1, got {args.window}")
    try:  # the trial's own checks (implausible values, missing columns, a window outside)
        run_gait_id(args.out, xml_file=args.model, trial_files=args.trial,
                    window=args.window)
    except ValueError as e:
        raise UserError(str(e)) from None
    return 0
