"""What the CLI's commands share: the one-line user error and the checks of paths."""

from __future__ import annotations

import os


class UserError(Exception):
    """A mistake in the command line: printed as one line, exit status 2."""


def check_fitted_table(option, models, fitted_table):
    """MTG-fitted needs an existing --fitted-table (one line otherwise)."""
    if "MTG-fitted" not in models:
        return
    if not fitted_table:
        raise UserError(f"{option} MTG-fitted needs --fitted-table (run `mtg-envs fit-mtg` "
                        "first: it writes out/fit_mtg/tables/hat2d-outside-cycle.json)")
    if not os.path.isfile(fitted_table):
        raise UserError(f"{fitted_table}: no such file (run `mtg-envs fit-mtg`)")


def add_model_arguments(p) -> None:
    """``--model`` (TD, MTG, MTG-fitted) and ``--fitted-table``, as the gait jobs take them."""
    p.add_argument("--model", default="TD", help="TD, MTG (Table 3), MTG-fitted (needs "
                   "--fitted-table)")
    p.add_argument("--fitted-table", default=None,
                   help="MTG table for MTG-fitted (mtg-envs fit-mtg writes "
                        "out/fit_mtg/tables/hat2d-outside-cycle.json)")


def check_model(args, models) -> None:
    """``--model`` is one of ``models``; MTG-fitted has its table."""
    if args.model not in models:
        raise UserError(f"unknown --model {args.model!r}; choose from {', '.join(models)}")
    check_fitted_table("--model", [args.model], args.fitted_table)


def check_trial_files(model, trial):
    """--model and --trial (3 or 4 files) exist (one line otherwise)."""
    if trial is not None and len(trial) not in (3, 4):
        raise UserError(f"--trial takes 3 or 4 files (IK GRF LOADS_XML [ID]), got {len(trial)}")
    for path in [model] + list(trial or []):
        if path != "hat2d.xml" and not os.path.isfile(path):
            raise UserError(f"{path}: no such file")


def require_run_data(folder):
    """:func:`require_data` of a run or policy folder's environment."""
    from ..rl.config import load_config

    config = load_config(os.path.join(folder, "config.toml"))
    require_data(config.env_id, config.env_kwargs)


def require_data(env_id, env_kwargs=None):
    """The example data an env needs are there (a one-line error before any long work)."""
    if env_id not in registry() or (env_kwargs or {}).get("trial") is not None:
        return
    from ..envs import env_dataset

    dataset = env_dataset(env_id)
    if dataset is None:
        return
    from ..data import DATASETS, data_path

    for name in DATASETS[dataset][2]:
        data_path(name, verify=False)


def registry():
    import gymnasium as gym  # mtg_envs/__init__ has registered the environments

    return gym.registry


def mtg_env_ids():
    return sorted(k for k in registry() if k.startswith("mtg_envs/"))


def check_output_folder(path, option="--out") -> None:
    """``path`` is, or can become, a folder this process may write into (one line otherwise).

    Nothing is created: the nearest existing ancestor must be a writable folder
    (``os.access`` also answers for root on a read-only file system)."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise UserError(f"{option} {path}: is a file, not a folder: choose another {option}")
    existing = os.path.abspath(path)
    while not os.path.exists(existing):
        existing = os.path.dirname(existing)
    if not os.path.isdir(existing):
        raise UserError(f"{option} {path}: {existing} is a file, so the folder cannot be "
                        f"made: choose another {option}")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise UserError(f"{option} {path}: {existing} is not writable (read-only or "
                        f"permissions): choose another {option}")


def check_policy_folder(path):
    for f in ("config.toml", "model.zip"):
        if not os.path.exists(os.path.join(path, f)):
            raise UserError(f"{path}: no {f}: give a finished run folder "
                            "(out/train/<config>/seed<k>) or a policy folder")
