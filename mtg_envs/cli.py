"""Command line of mtg_envs.

``demo``: the pendulum demonstration; ``reproduce``: the thesis' optimal control
studies; ``bench``: env throughput; ``convergence``: timestep convergence of the MTG
envs; ``data fetch``/``data path``: the subject01 example data; ``convert-osim``: .osim
-> MJCF; ``track-contact``: tracking with the smooth contact model beside prescribed
GRF; ``predict-gait``: predictive walking with it; ``control-gait``: TVLQR around the
contact-tracking optimum in a gait env; ``gait-id``: our inverse dynamics of
the HAT model against OpenSim's on subject01; ``render``: GIFs of a gait env's reference motion and of a policy's rollout;
``train`` / ``evaluate``: stable-baselines3 agents and their comparison with the OCP;
``fit-mtg``: subject-specific MTG parameters, cross-validated by tracking.
"""

from __future__ import annotations

import argparse
import functools
import os
import sys


class UserError(Exception):
    """A mistake in the command line: printed as one line, exit status 2."""


def _check_fitted_table(option, models, fitted_table):
    """MTG-fitted needs an existing --fitted-table (one line otherwise)."""
    if "MTG-fitted" not in models:
        return
    if not fitted_table:
        raise UserError(f"{option} MTG-fitted needs --fitted-table (run `mtg-envs fit-mtg` "
                        "first: it writes out/fit_mtg/tables/hat2d-outside-cycle.json)")
    if not os.path.isfile(fitted_table):
        raise UserError(f"{fitted_table}: no such file (run `mtg-envs fit-mtg`)")


def _check_trial_files(model, trial):
    """--model and --trial (3 or 4 files) exist (one line otherwise)."""
    if trial is not None and len(trial) not in (3, 4):
        raise UserError(f"--trial takes 3 or 4 files (IK GRF LOADS_XML [ID]), got {len(trial)}")
    for path in [model] + list(trial or []):
        if path != "hat2d.xml" and not os.path.isfile(path):
            raise UserError(f"{path}: no such file")


def _registry():
    import gymnasium as gym  # mtg_envs/__init__ has registered the environments

    return gym.registry


def _mtg_env_ids():
    return sorted(k for k in _registry() if k.startswith("mtg_envs/"))


def _check_policy_folder(path):
    for f in ("config.toml", "model.zip"):
        if not os.path.exists(os.path.join(path, f)):
            raise UserError(f"{path}: no {f}: give a finished run folder "
                            "(out/train/<config>/seed<k>) or a policy folder")


def main(argv=None) -> int:
    from .data import (ChecksumError, DataNotFoundError, ExternalLoadsError, FetchError,
                       StorageFormatError, TRCFormatError)
    from .models import OsimFormatError
    from .rl.config import ConfigError

    try:
        return _main(argv)
    except (DataNotFoundError, ChecksumError, FetchError, ConfigError, UserError,
            OsimFormatError, StorageFormatError, TRCFormatError, ExternalLoadsError) as e:
        print(f"mtg-envs: {e}", file=sys.stderr)
        return 2
    except (FileNotFoundError, IsADirectoryError, PermissionError) as e:
        print(f"mtg-envs: {e.filename or e}: {e.strerror or e}", file=sys.stderr)
        return 2


def _main(argv=None) -> int:
    # every (sub)command's --help shows its defaults
    parser_class = functools.partial(argparse.ArgumentParser,
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser = parser_class(prog="mtg-envs", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=parser_class)
    demo = sub.add_parser("demo", help="roll out both pendulum envs through the thesis' "
                          "four simulations with a computed-torque controller; print costs, "
                          "save a rendered frame of each")
    demo.add_argument("--out", default="out/demo", help="output folder")
    demo.add_argument("--presets", nargs="+", default=["I", "II", "III", "IV"],
                      help="thesis simulations to run (I II III IV)")
    demo.add_argument("--no-gait", action="store_true",
                      help="skip the HAT inverse-dynamics check on subject01")
    bench = sub.add_parser("bench", help="environment steps per second, as ratios to "
                           "Walker2d-v5 and raw mj_step measured in the same run")
    bench.add_argument("--seconds", type=float, default=2.0, help="timed seconds per env")
    bench.add_argument("--rounds", type=int, default=2, help="interleaved rounds (best kept)")
    cvg = sub.add_parser("convergence", help="timestep convergence and stability of the MTG "
                         "environments (implicit and explicit MTG integration)")
    cvg.add_argument("--out", default="out/convergence", help="output folder")
    cvg.add_argument("--seed", type=int, default=0, help="seed of the reset and the actions")
    data = sub.add_parser("data", help="the subject01 example data")
    data_sub = data.add_subparsers(dest="data_command", required=True,
                                 parser_class=parser_class)
    fetch = data_sub.add_parser("fetch", help="download the files (sha256-checked) into the "
                                "cache, or into --dest")
    fetch.add_argument("--dest", help="target folder (None: the user cache)")
    fetch.add_argument("--base-url", help="download from this URL prefix instead of the "
                       "pinned upstream (e.g. a mirror)")
    fetch.add_argument("--force", action="store_true", help="download even if present")
    data_sub.add_parser("path", help="print the folder the data are read from")
    conv = sub.add_parser("convert-osim", help="write <name>_body.xml, <name>.xml (torque "
                          "driven) and <name>_mtg.xml from a gait10dof18musc-family .osim")
    conv.add_argument("osim", help="the .osim file")
    conv.add_argument("--out", default=".", help="output folder")
    conv.add_argument("--name", default="hat2d", help="model name (file prefix)")
    rep = sub.add_parser("reproduce", help="the thesis' optimal control experiments: "
                         "results.json, Tables 7-13 beside the thesis', figures, report")
    rep.add_argument("--out", default="out/reproduce", help="output folder")
    rep.add_argument("--quick", action="store_true", help="a subset (about a minute)")
    rep.add_argument("--fraction", type=float, default=0.8,
                     help="fraction of the gait cycle tracked, from the heel strike "
                          "(0.8: the thesis' window; 1.0: the full cycle)")
    rep.add_argument("--scheme", default="trapezoidal",
                     choices=["trapezoidal", "hermite-simpson", "radau"],
                     help="tracking collocation")
    rep.add_argument("--intervals", type=int, default=None,
                     help="tracking mesh intervals (None: 60 per second, one per frame "
                          "of subject01)")
    gid = sub.add_parser("gait-id", help="inverse dynamics of hat2d.xml on subject01 "
                         "against OpenSim's ID: RMSE table, JSON and figure")
    gid.add_argument("--out", default="out/gait_id", help="output folder")
    gid.add_argument("--model", default="hat2d.xml",
                     help="MJCF of the HAT model (e.g. convert-osim's output)")
    gid.add_argument("--trial", nargs="+", metavar="FILE",
                     help="another trial: coordinates, GRF, ExternalLoads .xml and, if it "
                          "has one, ID files (without: our ID's pelvis residuals)")
    gid.add_argument("--window", nargs=2, type=float, metavar=("T0", "T1"),
                     help="a time window, s (None: the first right gait cycle, or the "
                          "whole trial if it holds none)")
    tc = sub.add_parser("track-contact", help="tracking OCP with the smooth contact model "
                        "beside prescribed GRF (TD, MTG, MTG with a fitted table): "
                        "results.json, tables.md")
    tc.add_argument("--out", default="out/track_contact", help="output folder")
    tc.add_argument("--models", nargs="+", default=["TD", "MTG"], metavar="MODEL",
                    help="TD, MTG (Table 3), MTG-fitted (needs --fitted-table)")
    tc.add_argument("--windows", nargs="+", default=["thesis", "cycle"], metavar="WINDOW",
                    help="thesis (80 %% of the right gait cycle), cycle (the full cycle)")
    tc.add_argument("--scheme", default="trapezoidal",
                    choices=["trapezoidal", "hermite-simpson", "radau"], help="collocation")
    tc.add_argument("--fitted-table", default=None,
                    help="MTG table for MTG-fitted (mtg-envs fit-mtg writes "
                         "out/fit_mtg/tables/hat2d-outside-cycle.json)")
    pg = sub.add_parser("predict-gait", help="predictive walking (half cycle, mirrored; "
                        "smooth contact; effort cost) compared with subject01's cycle: "
                        "results.json, prediction.sto, prediction.png")
    pg.add_argument("--model", default="TD", help="TD, MTG (Table 3), MTG-fitted (needs "
                    "--fitted-table)")
    pg.add_argument("--out", default="out/predict_gait", help="output folder")
    pg.add_argument("--fitted-table", default=None,
                    help="MTG table for MTG-fitted (mtg-envs fit-mtg writes "
                         "out/fit_mtg/tables/hat2d-outside-cycle.json)")
    pg.add_argument("--speed", type=float, default=None,
                    help="average speed, m/s (None: subject01's, 1.12)")
    pg.add_argument("--duration", nargs=2, type=float, default=None, metavar=("MIN", "MAX"),
                    help="bounds of the half cycle's duration, s (default 0.4 0.7)")
    pg.add_argument("--intervals", type=int, default=None,
                    help="mesh intervals of the half cycle (default 50, as Moco's example)")
    cg = sub.add_parser("control-gait", help="TVLQR around the periodic contact-tracking "
                        "optimum, driving a gait env (no assist): open-loop drift and "
                        "seeded 1000-step episodes; results.json, episodes.png")
    cg.add_argument("--model", default="TD", help="TD, MTG (Table 3), MTG-fitted (needs "
                    "--fitted-table)")
    cg.add_argument("--fitted-table", default=None,
                    help="MTG table for MTG-fitted (mtg-envs fit-mtg writes "
                         "out/fit_mtg/tables/hat2d-outside-cycle.json)")
    cg.add_argument("--episodes", type=int, default=10, help="seeded episodes (default 10)")
    cg.add_argument("--seed", type=int, default=1000,
                    help="first episode seed (default 1000; the controller's weights were "
                         "chosen on seeds 200-219)")
    cg.add_argument("--out", default="out/control_gait", help="output folder")
    fit = sub.add_parser("fit-mtg", help="subject-specific MTG parameters from subject01's ID "
                         "torques, cross-validated by MTG tracking beside Table 3 and TD")
    fit.add_argument("--out", default="out/fit_mtg", help="output folder")
    fit.add_argument("--split", nargs="+", default=["outside-cycle", "left-leg", "cycle"],
                     metavar="SPLIT", help="what to identify on: outside-cycle (frames "
                     "outside the tracked cycle), left-leg (left leg; test the right), "
                     "cycle (in-sample)")
    fit.add_argument("--a-max", type=float, default=0.9,
                     help="activation at which the MTGs must produce the ID torques")
    fit.add_argument("--no-track", action="store_true",
                     help="identify only (skip the tracking OCPs, about 2 minutes)")
    fit.add_argument("--trial", nargs="+", metavar="FILE", default=None,
                     help="another trial: coordinates, GRF, ExternalLoads .xml and, if it "
                          "has one, ID files (without: our inverse dynamics' torques)")
    fit.add_argument("--model", default="hat2d.xml",
                     help="MJCF of the HAT model of that trial (convert-osim's output)")
    ren = sub.add_parser("render", help="GIF of a gait env's reference motion and of a "
                         "policy's rollout")
    ren.add_argument("--env", default="mtg_envs/GaitTrackTorque-v0", help="environment id")
    ren.add_argument("--out", default="out/render", help="output folder")
    ren.add_argument("--policy", default="zero",
                     help="'zero', 'random' or a run / policy folder of mtg-envs train (its "
                          "environment replaces --env)")
    ren.add_argument("--steps", type=int, default=250, help="rollout length limit")
    tr = sub.add_parser("train", help="train stable-baselines3 agents from configurations "
                        "(logs, evaluations, checkpoints under --out)")
    tr.add_argument("configs", nargs="*", help="bundled configuration names or TOML paths")
    tr.add_argument("--list", action="store_true", help="list the bundled configurations")
    tr.add_argument("--seeds", type=int, nargs="+", default=[0], help="seeds, one run each")
    tr.add_argument("--out", default="out/train", help="runs go to OUT/<config>/seed<k>")
    tr.add_argument("--resume", action="store_true",
                    help="continue the runs from their latest checkpoints")
    tr.add_argument("--timesteps", type=int, default=None,
                    help="override the configurations' total_timesteps (with --resume, a "
                         "larger budget extends a finished run; run.json records it)")
    tr.add_argument("--threads", type=int, default=1,
                    help="torch threads (one: two made PPO about 10x slower on 2 cores)")
    ex = sub.add_parser("export-policy", help="copy a finished run's policy into a folder "
                        "small enough to commit (model without optimiser state, normalisation, "
                        "config, credit)")
    ex.add_argument("run", help="run folder (out/train/<config>/seed<k>)")
    ex.add_argument("dest", help="target folder, e.g. baselines/policies/<name>")
    ev = sub.add_parser("evaluate", help="trained policies against the optimal control "
                        "solutions of the same tasks (tables, JSON, figures)")
    ev.add_argument("runs", nargs="+", help="run folders (out/train/<config>/seed<k>) or "
                    "policy folders (baselines/policies/<name>)")
    ev.add_argument("--episodes", type=int, default=None,
                    help="evaluation episodes per run (None: the configuration's)")
    ev.add_argument("--seed", type=int, default=None,
                    help="first episode seed (default 20000: apart from the training envs' "
                         "and from the learning curve's 10000 on)")
    ev.add_argument("--out", default="out/evaluate", help="output folder")
    ev.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    args = parser.parse_args(argv)

    if args.command == "demo":
        from .jobs.demo import run_demo

        run_demo(args.out, tuple(args.presets), gait=not args.no_gait)
    elif args.command == "bench":
        from .jobs.bench import run_benchmark

        if args.rounds < 1 or not args.seconds > 0:
            raise UserError(f"--rounds must be a positive integer and --seconds positive, got "
                            f"{args.rounds} and {args.seconds}")
        run_benchmark(seconds=args.seconds, rounds=args.rounds)
    elif args.command == "convergence":
        from .jobs.convergence import run_convergence

        run_convergence(args.out, seed=args.seed)
    elif args.command == "data":
        from . import data as data_mod

        if args.data_command == "fetch":
            if os.environ.get(data_mod.ENV_VAR) and not args.dest:
                # the setting names a local folder: verify it instead of downloading
                for name in data_mod.SUBJECT01:
                    data_mod.data_path(name)
                print(f"{data_mod.ENV_VAR}={data_mod.data_dir()}: all files present, "
                      "checksums ok (nothing downloaded)")
                return 0
            kwargs = {"base_url": args.base_url} if args.base_url else {}
            paths = data_mod.fetch(args.dest, force=args.force, **kwargs)
            print(os.path.dirname(next(iter(paths.values()))))
        else:
            print(data_mod.data_dir())
    elif args.command == "convert-osim":
        from .models import convert

        if not os.path.isfile(args.osim):
            raise UserError(f"{args.osim}: no such .osim file")
        for path in convert(args.osim, args.out, name=args.name):
            print(f"wrote {path}")
    elif args.command == "render":
        from .jobs.render import render_reference, render_rollout

        if args.steps < 1:
            raise UserError(f"--steps must be positive, got {args.steps}")
        if args.policy not in ("zero", "random"):
            _check_policy_folder(args.policy)
        elif args.env not in _registry():
            raise UserError(f"unknown --env {args.env!r}; registered: {_mtg_env_ids()}")
        roll = os.path.join(args.out, "rollout.gif")
        res = render_rollout(roll, args.env, policy=args.policy, steps=args.steps)
        print(f"wrote {roll} ({res['steps']} steps, return {res['return']:.3f})")
        if "Gait" in res["env_id"]:
            ref = os.path.join(args.out, "reference.gif")
            print(f"wrote {ref} ({render_reference(ref, res['env_id'])} frames)")
    elif args.command == "train":
        from .jobs.train import check_train_args, run_training
        from .rl.config import available_configs

        if args.list:
            print("\n".join(available_configs()))
            return 0
        if not args.configs:
            raise UserError("name at least one configuration (mtg-envs train --list)")
        if args.threads < 1:
            raise UserError(f"--threads must be positive, got {args.threads}")
        try:
            check_train_args(args.configs, args.seeds, args.out, args.resume, args.timesteps)
        except ValueError as e:
            raise UserError(str(e)) from None
        run_training(args.configs, args.seeds, args.out, args.resume, args.timesteps,
                     args.threads)
    elif args.command == "export-policy":
        from .jobs.train import export_policy

        _check_policy_folder(args.run)
        print(f"wrote {export_policy(args.run, args.dest)}")
    elif args.command == "evaluate":
        from .jobs.evaluate import run_evaluation

        if args.episodes is not None and args.episodes < 1:
            raise UserError(f"--episodes must be positive, got {args.episodes}")
        if args.seed is not None and args.seed < 0:
            raise UserError(f"--seed must be >= 0, got {args.seed}")
        for run in args.runs:
            _check_policy_folder(run)
        from .rl.training import REPORT_SEED

        run_evaluation(args.runs, episodes=args.episodes, out_dir=args.out,
                       seed=REPORT_SEED if args.seed is None else args.seed,
                       figures=not args.no_figures)
    elif args.command == "reproduce":
        from .jobs.reproduce import run_reproduction

        if not 0 < args.fraction <= 1:
            raise UserError(f"--fraction must be in (0, 1], got {args.fraction}")
        if args.intervals is not None and args.intervals < 1:
            raise UserError(f"--intervals must be a positive integer, got {args.intervals}")
        run_reproduction(args.out, quick=args.quick, fraction=args.fraction,
                         scheme=args.scheme, intervals=args.intervals)
    elif args.command == "fit-mtg":
        from .jobs.fit_mtg import SPLITS, run_fit_mtg

        bad = [s for s in args.split if s not in SPLITS]
        if bad:
            raise UserError(f"unknown --split {bad[0]!r}; choose from {', '.join(SPLITS)}")
        if not 0 < args.a_max <= 1:
            raise UserError(f"--a-max must be in (0, 1], got {args.a_max}")
        _check_trial_files(args.model, args.trial)
        trial = None
        if args.trial is not None:
            from .data import GaitTrial

            trial = GaitTrial.from_files(*args.trial)
        run_fit_mtg(args.out, splits=tuple(dict.fromkeys(args.split)), a_max=args.a_max,
                    track_window=not args.no_track, trial=trial, xml_file=args.model)
    elif args.command == "predict-gait":
        from .jobs.predict_gait import MODELS, run_predict_gait

        if args.model not in MODELS:
            raise UserError(f"unknown --model {args.model!r}; choose from {', '.join(MODELS)}")
        _check_fitted_table("--model", [args.model], args.fitted_table)
        if args.duration is not None and not 0 < args.duration[0] < args.duration[1]:
            raise UserError(f"--duration MIN MAX contradict each other: need 0 < MIN < MAX, "
                            f"got {args.duration[0]:g} {args.duration[1]:g}")
        if args.speed is not None and not 0 < args.speed <= 3.0:
            raise UserError(f"--speed {args.speed:g} m/s is outside walking's (0, 3] m/s")
        if args.intervals is not None and args.intervals < 10:
            raise UserError(f"--intervals must be at least 10, got {args.intervals}")
        from .data import subject01_trial

        subject01_trial()  # the data are there, before any solve
        run_predict_gait(args.out, args.model, args.fitted_table, args.speed,
                         tuple(args.duration) if args.duration else None, args.intervals)
    elif args.command == "control-gait":
        from .jobs.control_gait import MODELS, run_control_gait

        if args.model not in MODELS:
            raise UserError(f"unknown --model {args.model!r}; choose from {', '.join(MODELS)}")
        _check_fitted_table("--model", [args.model], args.fitted_table)
        if args.episodes < 1:
            raise UserError(f"--episodes must be at least 1, got {args.episodes}")
        if args.seed < 0:
            raise UserError(f"--seed must be >= 0, got {args.seed}")
        from .data import subject01_trial

        subject01_trial()  # the data are there, before any solve
        run_control_gait(args.out, args.model, args.fitted_table, args.episodes, args.seed)
    elif args.command == "track-contact":
        from .jobs.contact_track import MODELS, WINDOWS, run_contact_tracking

        for name, given, known in (("--models", args.models, MODELS),
                                   ("--windows", args.windows, tuple(WINDOWS))):
            bad = [g for g in given if g not in known]
            if bad:
                raise UserError(f"unknown {name} {bad[0]!r}; choose from {', '.join(known)}")
        _check_fitted_table("--models", args.models, args.fitted_table)
        from .data import subject01_trial

        subject01_trial()  # the data are there, before any solve
        run_contact_tracking(args.out, tuple(dict.fromkeys(args.models)),
                             tuple(dict.fromkeys(args.windows)), args.scheme,
                             args.fitted_table)
    elif args.command == "gait-id":
        from .jobs.gait_report import run_gait_id

        _check_trial_files(args.model, args.trial)
        if args.window is not None and not args.window[0] < args.window[1]:
            raise UserError(f"--window must have T0 < T1, got {args.window}")
        run_gait_id(args.out, xml_file=args.model, trial_files=args.trial,
                    window=args.window)
    return 0


if __name__ == "__main__":
    sys.exit(main())
