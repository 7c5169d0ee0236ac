"""``mtg-envs fit-mtg``: subject-specific MTG parameters from subject01's ID torques, cross-
validated by MTG tracking beside Table 3 and TD."""

from __future__ import annotations

from ._common import UserError, check_trial_files


def add_arguments(p, parser_class) -> None:
    p.add_argument("--out", default="out/fit_mtg", help="output folder")
    p.add_argument("--split", nargs="+", default=["outside-cycle", "left-leg", "cycle"],
                   metavar="SPLIT", help="what to identify on: outside-cycle (frames "
                   "outside the tracked cycle), left-leg (left leg; test the right), "
                   "cycle (in-sample)")
    p.add_argument("--a-max", type=float, default=0.9,
                   help="activation at which the MTGs must produce the ID torques")
    p.add_argument("--no-track", action="store_true",
                   help="identify only (skip the tracking OCPs, about 2 minutes)")
    p.add_argument("--trial", nargs="+", metavar="FILE", default=None,
                   help="another trial: coordinates, GRF, ExternalLoads .xml and, if it "
                        "has one, ID files (without: our inverse dynamics' torques)")
    p.add_argument("--model", default="hat2d.xml",
                   help="MJCF of the HAT model of that trial (convert-osim's output)")
    p.add_argument("--ranges", default="hat2d",
                   help="identification ranges: a bundled name (hat2d; hat2d-fast adds "
                        "ranges of the maximal velocities, for running) or a JSON path")
    p.add_argument("--cost-weights", nargs=4, type=float, default=None,
                   metavar=("W1", "W2", "W3", "W4"),
                   help="the MTG tracking's weights of q, tau, adot and qddot errors "
                        "(default: thesis Table 6's cost B, 1 1 0.001 0.01)")


def run(args) -> int:
    from ..jobs.fit_mtg import SPLITS, run_fit_mtg

    bad = [s for s in args.split if s not in SPLITS]
    if bad:
        raise UserError(f"unknown --split {bad[0]!r}; choose from {', '.join(SPLITS)}")
    if not 0 < args.a_max <= 1:
        raise UserError(f"--a-max must be in (0, 1], got {args.a_max}")
    check_trial_files(args.model, args.trial)
    if args.cost_weights is not None and not all(
            w >= 0 and w < float("inf") for w in args.cost_weights):
        raise UserError(f"--cost-weights must be 4 finite numbers >= 0, got "
                        f"{' '.join(map(str, args.cost_weights))}")
    from ..mtg.identify import load_ranges

    try:
        ranges = load_ranges(args.ranges)
    except (ValueError, FileNotFoundError) as e:
        raise UserError(f"--ranges: {e}") from None
    trial = None
    if args.trial is not None:
        from ..data import GaitTrial

        try:  # the trial's own checks, one line
            trial = GaitTrial.from_files(*args.trial)
        except ValueError as e:
            raise UserError(str(e)) from None
    try:  # the trial mapped onto the model: its checks, one line
        run_fit_mtg(args.out, splits=tuple(dict.fromkeys(args.split)), a_max=args.a_max,
                    track_window=not args.no_track, trial=trial, xml_file=args.model,
                    ranges=ranges, weights=args.cost_weights)
    except ValueError as e:
        raise UserError(str(e)) from None
    return 0
