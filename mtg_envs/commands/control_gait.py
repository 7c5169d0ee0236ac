"""``mtg-envs control-gait``: TVLQR around the periodic contact-tracking optimum, driving a
gait env (no assist): open-loop drift and seeded 1000-step episodes; results.json,
episodes.png."""

from __future__ import annotations

from ._common import UserError, add_model_arguments, check_model


def add_arguments(p, parser_class) -> None:
    add_model_arguments(p)
    p.add_argument("--motion", default="walking",
                   help="walking (subject01, GaitTrack*-v1) or running (subject02, "
                        "GaitRun*-v1; its data beside MTG_ENVS_DATA's or fetched with "
                        "`mtg-envs data fetch --dataset subject02-running`)")
    p.add_argument("--episodes", type=int, default=10, help="seeded episodes (default 10)")
    p.add_argument("--seed", type=int, default=1000,
                   help="first episode seed (default 1000; the controller's weights were "
                        "chosen on seeds 200-219)")
    p.add_argument("--initial-activation", default="zero", metavar="{zero,reference}",
                   help="MTG models: the env's initial_activation (default zero: the MTGs "
                        "off at each reset; reference: the activations of the trial's "
                        "torques)")
    p.add_argument("--excitation-margin", type=float, default=0.0, metavar="M",
                   help="MTG models: the nominal's excitations in [M, 1 - M], the headroom "
                        "the feedback has (default 0)")
    p.add_argument("--ocp-weights", type=float, nargs="+", default=None, metavar="W",
                   help="the nominal's tracking cost weights: w1-w4 of thesis Table 6 for "
                        "the MTG models, w_q w_tau w_qddot for TD (default: cost B, Table 4; "
                        "running with MTGs: 1 0.1 0.001 0, docs/your-own-data.md)")
    p.add_argument("--reset-on-ground", action="store_true",
                   help="the env's reset_on_ground: each reset raised until its lowest "
                        "contact sphere touches the floor (default: the measured pose)")
    p.add_argument("--out", default="out/control_gait", help="output folder")


def run(args) -> int:
    from ..jobs.control_gait import MODELS, MOTIONS, run_control_gait

    check_model(args, MODELS)
    if args.motion not in MOTIONS:
        raise UserError(f"unknown --motion {args.motion!r}; known: {', '.join(MOTIONS)}")
    if args.episodes < 1:
        raise UserError(f"--episodes must be at least 1, got {args.episodes}")
    if args.seed < 0:
        raise UserError(f"--seed must be >= 0, got {args.seed}")
    from ..envs.gait_track import INITIAL_ACTIVATIONS

    if args.initial_activation not in INITIAL_ACTIVATIONS:
        raise UserError(f"unknown --initial-activation {args.initial_activation!r}; known: "
                        f"{', '.join(INITIAL_ACTIVATIONS)}")
    if args.model == "TD" and args.initial_activation != "zero":
        raise UserError("--initial-activation is for the MTG models (TD has no activations)")
    if not 0.0 <= args.excitation_margin < 0.5:
        raise UserError(f"--excitation-margin must be in [0, 0.5), got {args.excitation_margin}")
    if args.model == "TD" and args.excitation_margin:
        raise UserError("--excitation-margin is for the MTG models (TD has no excitations)")
    if args.ocp_weights is not None:
        from ..ocp.tracking import WEIGHT_NAMES

        n = len(WEIGHT_NAMES["TD" if args.model == "TD" else "MTG"])
        if len(args.ocp_weights) != n or min(args.ocp_weights) < 0:
            raise UserError(f"--ocp-weights takes {n} non-negative weights for {args.model}, "
                            f"got {' '.join(f'{w:g}' for w in args.ocp_weights)}")
    from ..data import subject01_trial, subject02_running_trial

    # the data are there, before any solve
    (subject02_running_trial if args.motion == "running" else subject01_trial)()
    from ..control import NominalCycleError

    try:
        run_control_gait(args.out, args.model, args.fitted_table, args.episodes, args.seed,
                         motion=args.motion, initial_activation=args.initial_activation,
                         excitation_margin=args.excitation_margin,
                         reset_on_ground=args.reset_on_ground, ocp_weights=args.ocp_weights)
    except NominalCycleError as e:  # the model cannot follow the cycle: say so in one line
        raise UserError(f"{e} (the MTG table may lack the capacity for this motion: "
                        "docs/your-own-data.md)") from None
    return 0
