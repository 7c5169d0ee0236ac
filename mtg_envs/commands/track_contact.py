"""``mtg-envs track-contact``: tracking OCP with the smooth contact model beside prescribed
GRF (TD, MTG, MTG with a fitted table): results.json, tables.md."""

from __future__ import annotations

from ._common import UserError, check_fitted_table


def add_arguments(p, parser_class) -> None:
    p.add_argument("--out", default="out/track_contact", help="output folder")
    p.add_argument("--models", nargs="+", default=["TD", "MTG"], metavar="MODEL",
                   help="TD, MTG (Table 3), MTG-fitted (needs --fitted-table)")
    p.add_argument("--windows", nargs="+", default=["thesis", "cycle"], metavar="WINDOW",
                   help="thesis (80 %% of the right gait cycle), cycle (the full cycle)")
    p.add_argument("--scheme", default="trapezoidal",
                   choices=["trapezoidal", "hermite-simpson", "radau"], help="collocation")
    p.add_argument("--fitted-table", default=None,
                   help="MTG table for MTG-fitted (mtg-envs fit-mtg writes "
                        "out/fit_mtg/tables/hat2d-outside-cycle.json)")


def run(args) -> int:
    from ..jobs.contact_track import MODELS, WINDOWS, run_contact_tracking

    for name, given, known in (("--models", args.models, MODELS),
                               ("--windows", args.windows, tuple(WINDOWS))):
        bad = [g for g in given if g not in known]
        if bad:
            raise UserError(f"unknown {name} {bad[0]!r}; choose from {', '.join(known)}")
    check_fitted_table("--models", args.models, args.fitted_table)
    from ..data import subject01_trial

    subject01_trial()  # the data are there, before any solve
    run_contact_tracking(args.out, tuple(dict.fromkeys(args.models)),
                         tuple(dict.fromkeys(args.windows)), args.scheme,
                         args.fitted_table)
    return 0
