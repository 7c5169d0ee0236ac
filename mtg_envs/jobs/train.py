"""``mtg-envs train``: train stable-baselines3 agents from versioned configurations.

Each ``CONFIG`` (a bundled name, see ``mtg-envs train --list``, or a TOML path) is
trained for each ``--seeds`` seed, one run after the other, into
``<out>/<config>/seed<k>/`` (see :mod:`mtg_envs.rl.training` for what a run folder
holds). ``--resume`` continues interrupted runs from their latest checkpoint. Every
configuration and seed is checked before the first run starts.
"""

from __future__ import annotations

import os


def check_train_args(configs, seeds, out, resume, timesteps):
    """Load every configuration and check the run folders; raise ValueError if not ok."""
    from ..rl.algorithms import algorithm_class
    from ..rl.config import load_config
    from ..rl.training import default_run_dir

    loaded = [load_config(c) for c in configs]
    for cfg in loaded:
        algorithm_class(cfg.algo)
        import gymnasium as gym

        if cfg.env_id not in gym.registry:
            raise ValueError(f"{cfg.name}: unknown env_id {cfg.env_id!r}")
    if timesteps is not None and timesteps < 1:
        raise ValueError(f"--timesteps must be positive, got {timesteps}")
    if any(s < 0 for s in seeds):
        raise ValueError(f"--seeds must be non-negative integers, got {seeds}")
    for cfg in loaded:
        for seed in seeds:
            run = default_run_dir(cfg, seed, out)
            done = os.path.exists(os.path.join(run, "run.json"))
            ckpt = os.path.exists(os.path.join(run, "checkpoints", "latest.json"))
            if resume and not ckpt:
                raise ValueError(f"{run}: nothing to resume (no checkpoint)")
            if not resume and done:
                raise ValueError(f"{run} holds a run already: pass --resume, or another --out")
    return loaded


def run_training(configs, seeds, out="out/train", resume=False, timesteps=None, threads=1,
                 progress_bar=None, device="cpu"):
    from ..rl.training import default_run_dir, train

    loaded = check_train_args(configs, seeds, out, resume, timesteps)
    dirs = []
    for cfg in loaded:
        for seed in seeds:
            dirs.append(train(cfg, seed=seed, run_dir=default_run_dir(cfg, seed, out),
                              resume=resume, total_timesteps=timesteps, threads=threads,
                              progress_bar=progress_bar, device=device))
    return dirs


CREDIT = """Trained by mtg_envs (`mtg-envs train {config}`, seed {seed}, {steps} env steps,
{minutes:.0f} min) on the environment {env_id}.{data}

Files: config.toml (the resolved training configuration), model.zip (the policy and
value networks; the optimiser state is left out), vecnormalize.pkl (the observation
normalisation statistics), run.json (how it was trained), eval.csv (its learning
curve: periodic deterministic evaluations).
Evaluate: `mtg-envs evaluate <this folder>`; watch: `mtg-envs render --policy <this folder>`.
"""

GAIT_DATA_CREDIT = """ Its reference motion is OpenSim's gait10dof18musc example of
subject01 walking (opensim-org/opensim-models, CC BY 3.0; credit: Ajay Seth, Delp et al.
1990, Anderson & Pandy 1999, 2001, Yamaguchi & Zajac 1989, the OpenSim project). The
weights are not a time series of the data; no data are here."""

RUN_DATA_CREDIT = """ Its reference motion is OpenSim's Hamner 2010 example of subject02
running (opensim-org/opensim-models, Pipelines/Hamner, CC BY 3.0; credit: Hamner, Seth &
Delp 2010, J Biomech 43:2709; Delp et al. 1990; Holzbaur et al. 2005; the OpenSim
project). The weights are not a time series of the data; no data are here."""


def _data_credit(env_id: str) -> str:
    """The credit of the example data an env's reference motion comes from (its class's
    ``dataset``), or ''."""
    from ..envs import env_dataset

    return {"subject01": GAIT_DATA_CREDIT, "subject02-running": RUN_DATA_CREDIT}.get(
        env_dataset(env_id), "")


def export_policy(run_dir, dest, checkpoint=None):
    """Copy a finished run's policy into ``dest`` (small enough to commit): the model
    without its optimiser state, the normalisation statistics, config and run info.
    ``checkpoint`` (env steps): the run's checkpoint at that step instead (e.g. the
    imitated policy before RL), with the learning curve up to it."""
    import json
    import shutil

    from ..rl.training import load_run

    sources = {name: os.path.join(run_dir, name)
               for name in ("config.toml", "vecnormalize.pkl", "eval.csv")}
    config, model, _, info = load_run(run_dir, checkpoint)
    if checkpoint is not None:  # the run as of then (it may still be going on)
        info = {**info, "timesteps": int(checkpoint), "wall_s": _wall_at(run_dir, checkpoint),
                "status": "checkpoint", "checkpoint": int(checkpoint)}
        sources["vecnormalize.pkl"] = os.path.join(run_dir, "checkpoints",
                                                   f"vecnormalize_{int(checkpoint)}.pkl")
    os.makedirs(dest, exist_ok=True)
    # the optimiser's moments are for further training only: a fresh optimiser has none
    model.policy.optimizer = type(model.policy.optimizer)(model.policy.parameters())
    model.save(os.path.join(dest, "model.zip"))
    for name, src in sources.items():
        if os.path.exists(src):
            shutil.copyfile(src, os.path.join(dest, name))
    if checkpoint is not None and os.path.exists(sources["eval.csv"]):
        rows = open(sources["eval.csv"]).read().splitlines()
        kept = [rows[0]] + [r for r in rows[1:] if int(r.split(",")[0]) <= int(checkpoint)]
        with open(os.path.join(dest, "eval.csv"), "w") as f:
            f.write("\n".join(kept) + "\n")
    with open(os.path.join(dest, "run.json"), "w") as f:
        json.dump({**info, "exported_from": os.path.normpath(run_dir)}, f, indent=1)
    with open(os.path.join(dest, "README.md"), "w") as f:
        f.write(CREDIT.format(config=config.name, seed=info.get("seed"),
                              steps=info.get("timesteps"), env_id=config.env_id,
                              minutes=(info.get("wall_s") or 0) / 60,
                              data=_data_credit(config.env_id)))
        for r in info.get("resumed", []):
            if r["total_timesteps"] > config.total_timesteps:
                f.write(f"Trained to its configuration's {config.total_timesteps} steps, then "
                        f"resumed at {r['at_steps']} to {r['total_timesteps']} (`mtg-envs train "
                        f"{config.name} --seeds {info.get('seed')} --resume --timesteps "
                        f"{r['total_timesteps']}`).\n")
        if checkpoint is not None:
            f.write(f"This is the run's checkpoint at {int(checkpoint)} env steps, not its final "
                    f"policy (`mtg-envs export-policy <run> <dest> --checkpoint "
                    f"{int(checkpoint)}`).\n")
        from ..mtg import PARAMETER_SETS

        table = config.env_kwargs.get("mtg_params")
        if isinstance(table, str) and table not in PARAMETER_SETS:  # a file, not bundled
            f.write(f"Needs the MTG table {table} (relative to the working directory), which "
                    "`mtg-envs fit-mtg` writes: it is derived from the data, so not shipped.\n")
    return dest


def _wall_at(run_dir, steps):
    """The run's wall time (s) at its learning curve's point ``steps`` (None if absent)."""
    from ..rl.report import learning_curve

    return next((float(r["wall_s"]) for r in learning_curve(run_dir)
                 if int(r["timesteps"]) == int(steps)), None)
