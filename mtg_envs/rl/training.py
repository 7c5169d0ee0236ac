"""Training a stable-baselines3 agent from a configuration, with logs, checkpoints, resume.

A run lives in one folder (``out/train/<config>/seed<k>`` by default)::

    config.toml          the configuration trained, resolved (the run is self-describing)
    run.json             seed, steps done, wall time, versions, status
    progress.csv         stable-baselines3's training log (progress_from_<steps>.csv: each
                         resumed segment's, so that nothing before an interrupt is lost)
    events.out.tfevents.*  the same for TensorBoard (``tensorboard --logdir out/train``)
    eval.csv             periodic deterministic evaluations: the learning curve
    checkpoints/         model_<steps>.zip, vecnormalize_<steps>.pkl, latest.json
                         (and the replay buffer of off-policy algorithms, latest only)
    model.zip            the final model;  vecnormalize.pkl  its normalisation statistics

:func:`train` starts a run or, with ``resume=True``, continues the latest checkpoint of
an interrupted one to the configuration's ``total_timesteps``. Torch runs with one
thread by default: two made PPO about 10x slower on the project's 2-core machines; the
networks on the CPU unless ``device`` asks for a CUDA device (:func:`torch_device`).
"""

from __future__ import annotations

import csv
import json
import os
import sys
import time

import numpy as np

from .config import RunError, TrainConfig, load_config, to_toml  # noqa: F401  (RunError)

EVAL_SEED = 10_000  # the learning curve's episodes (eval.csv): never the training envs' seeds
#: The reported evaluation's first seed (``mtg-envs evaluate``): apart from the training
#: envs' and from eval.csv's, on which steps-to-criterion and any selection are decided.
REPORT_SEED = 20_000


def _versions() -> dict:
    import gymnasium
    import mujoco
    import stable_baselines3
    import torch

    return {"python": sys.version.split()[0], "torch": torch.__version__,
            "stable_baselines3": stable_baselines3.__version__,
            "gymnasium": gymnasium.__version__, "mujoco": mujoco.__version__}


def torch_device(name: str = "cpu") -> str:
    """The torch device ``name`` checked and normalised: ``cpu``, ``cuda`` or
    ``cuda:<index>``; a CUDA device must be present (:class:`RunError` otherwise, with what
    to pass instead)."""
    import torch

    text = str(name).strip().lower()
    kind, colon, index = text.partition(":")
    digits = index.isascii() and index.isdigit()  # not other scripts' digits int() reads
    if kind not in ("cpu", "cuda") or (colon and (kind == "cpu" or not digits)):
        raise RunError(f"device {name!r} is not cpu, cuda or cuda:<index>")
    if kind == "cuda":
        if not torch.cuda.is_available():
            build = " (a CPU-only build)" if torch.version.cuda is None else ""
            raise RunError(f"device {text}: no CUDA device is available to torch "
                           f"{torch.__version__}{build} here; use cpu (the default)")
        count = torch.cuda.device_count()
        if colon and int(index) >= count:
            raise RunError(f"device {text}: this machine has {count} CUDA device(s), "
                           f"cuda:0 to cuda:{count - 1}")
    return text


def _write_json(path, data):
    tmp = path + ".part"
    with open(tmp, "w") as f:
        json.dump(data, f, indent=1, default=float)
    os.replace(tmp, path)


def _callbacks(config, run_dir, feedforward, eval_every, start_wall, start_steps):
    from stable_baselines3.common.callbacks import BaseCallback

    from .evaluation import Policy, run_episodes, summarise
    from .envs import make_single_env

    eval_env = make_single_env(config, evaluation=True, feedforward=feedforward)

    class RunCallback(BaseCallback):
        """Periodic evaluation (eval.csv), checkpoints, progress lines."""

        def __init__(self):
            super().__init__()
            self.next_eval = self._next(start_steps, eval_every)
            self.next_ckpt = self._next(start_steps, config.checkpoint_freq)
            self.next_line = self._next(start_steps, max(config.total_timesteps // 50, 1))
            self.t0 = time.perf_counter()
            self.last_evaluated = None

        @staticmethod
        def _next(done, every):
            return (done // every + 1) * every

        def _on_step(self) -> bool:
            n = self.num_timesteps
            if n >= self.next_eval:
                self.next_eval = self._next(n, eval_every)
                self.evaluate(n)
            if n >= self.next_ckpt:
                self.next_ckpt = self._next(n, config.checkpoint_freq)
                save_checkpoint(self.model, run_dir, n)
            if n >= self.next_line:
                self.next_line = self._next(n, max(config.total_timesteps // 50, 1))
                rate = (n - start_steps) / max(time.perf_counter() - self.t0, 1e-9)
                # a rollout can run past the budget (n_steps x n_envs): never over 100 %,
                # never a negative ETA
                shown = min(n, config.total_timesteps)
                eta = (config.total_timesteps - shown) / max(rate, 1e-9)
                print(f"[{config.name} seed {self._seed}] {shown}/{config.total_timesteps} "
                      f"steps ({100 * shown / config.total_timesteps:.0f} %), {rate:.0f} "
                      f"steps/s, ETA {eta / 60:.1f} min", flush=True)
                if shown == config.total_timesteps:  # once: the rollout's rest is in "done"
                    self.next_line = float("inf")
            return True

        @property
        def _seed(self):
            return self.model.seed

        def evaluate(self, n):
            if n == self.last_evaluated:  # the final point when a periodic one was there
                return
            self.last_evaluated = n
            venv = self.model.get_env()
            normalizer = venv if hasattr(venv, "normalize_obs") else None
            records = run_episodes(Policy(self.model, normalizer), eval_env,
                                   config.eval_episodes, seed=EVAL_SEED,
                                   options_list=config.eval_tasks or None,
                                   keep_trajectories=False)
            s = summarise(records)
            row = {"timesteps": n, "wall_s": round(start_wall + time.perf_counter() - self.t0, 2),
                   "return": s["return"]["mean"], "length": s["length"]["mean"]}
            for key in ("cost", "abs_final_angle_error_deg"):
                if key in s:
                    row[key] = s[key]["mean"]
            if "full_fraction" in s:
                row["full_fraction"] = s["full_fraction"]
                row["cycles"] = s["cycles"]["mean"]
                for key in ("mean_joint_tracking_rmse_deg", "mean_joint_torque_rmse"):
                    if key in s:
                        row[key] = s[key]["mean"]
            for key, v in row.items():
                if key not in ("timesteps", "wall_s"):
                    self.logger.record(f"eval/{key}", v)
            _append_csv(os.path.join(run_dir, "eval.csv"), row)
            shown = ", ".join(f"{k} {v:.4g}" for k, v in row.items() if k != "timesteps")
            print(f"[{config.name} seed {self._seed}] eval at {n}: {shown}", flush=True)

    return RunCallback()


def _append_csv(path, row):
    new = not os.path.exists(path)
    if not new:
        with open(path) as f:
            header = next(csv.reader(f), [])
        if header != list(row):  # columns changed: keep the file readable
            new = True
            os.replace(path, path + ".old")
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(row))
        if new:
            w.writeheader()
        w.writerow(row)


def save_checkpoint(model, run_dir, steps):
    ckpt = os.path.join(run_dir, "checkpoints")
    os.makedirs(ckpt, exist_ok=True)
    model.save(os.path.join(ckpt, f"model_{steps}.zip"))
    venv = model.get_env()
    files = {"model": f"model_{steps}.zip", "steps": int(steps)}
    if hasattr(venv, "obs_rms"):
        venv.save(os.path.join(ckpt, f"vecnormalize_{steps}.pkl"))
        files["vecnormalize"] = f"vecnormalize_{steps}.pkl"
    if getattr(model, "replay_buffer", None) is not None:
        model.save_replay_buffer(os.path.join(ckpt, "replay_buffer.pkl"))
        files["replay_buffer"] = "replay_buffer.pkl"
    _write_json(os.path.join(ckpt, "latest.json"), files)


def default_run_dir(config: TrainConfig, seed: int, root="out/train") -> str:
    return os.path.join(root, config.name, f"seed{seed}")


def train(config: TrainConfig | str, seed: int | None = None, run_dir: str | None = None,
          resume: bool = False, total_timesteps: int | None = None, threads: int = 1,
          progress_bar: bool | None = None, device: str = "cpu") -> str:
    """Train (or resume) one run on torch ``device`` (:func:`torch_device`); returns its
    folder. See the module docstring."""
    import torch

    from .algorithms import algorithm_class
    from .envs import make_feedforward, make_vec_env, normalize

    if isinstance(config, str):
        config = load_config(config)
    if total_timesteps is not None:
        config = config.replace(total_timesteps=int(total_timesteps))
    seed = config.seed if seed is None else int(seed)
    device = torch_device(device)
    run_dir = run_dir or default_run_dir(config, seed)
    algo = algorithm_class(config.algo)
    latest = os.path.join(run_dir, "checkpoints", "latest.json")
    if resume and not os.path.exists(latest):
        raise RunError(f"{run_dir}: nothing to resume (no checkpoints/latest.json)")
    if resume and (config.imitation or {}).get("bc_replay"):
        raise RunError(f"{config.name}: a run with [imitation] bc_replay cannot be resumed "
                       "(the imitation's labels it replays are not saved): train it anew")
    if not resume and os.path.exists(os.path.join(run_dir, "run.json")):
        raise RunError(f"{run_dir} holds a run already: resume it (--resume) or choose "
                       "another --out")
    os.makedirs(run_dir, exist_ok=True)
    torch.set_num_threads(int(threads))
    if not resume:  # the resolved configuration: the run does not depend on base files
        with open(os.path.join(run_dir, "config.toml"), "w") as f:
            f.write(to_toml(config))

    t_start = time.perf_counter()
    feedforward = make_feedforward(config)
    venv = make_vec_env(config, seed, feedforward=feedforward)
    start_steps, wall_before, resumed = 0, 0.0, []
    info_path = os.path.join(run_dir, "run.json")
    if resume:
        with open(latest) as f:
            ck = json.load(f)
        ckpt = os.path.join(run_dir, "checkpoints")
        stats = os.path.join(ckpt, ck["vecnormalize"]) if "vecnormalize" in ck else None
        venv = normalize(venv, config, stats_path=stats)
        model = algo.load(os.path.join(ckpt, ck["model"]), env=venv, device=device)
        if "replay_buffer" in ck:
            model.load_replay_buffer(os.path.join(ckpt, ck["replay_buffer"]))
        start_steps = int(ck["steps"])
        with open(info_path) as f:
            before = json.load(f)
        wall_before = float(before.get("wall_s", 0.0))
        # each resume, with the budget it ran to (a larger one extends a finished run)
        resumed = before.get("resumed", []) + [{"at_steps": start_steps,
                                                "total_timesteps": config.total_timesteps,
                                                "device": device}]
        print(f"[{config.name} seed {seed}] resuming at {start_steps} steps", flush=True)
    else:
        venv = normalize(venv, config)
        model = new_model(config, venv, seed, device)
    from stable_baselines3.common.logger import (CSVOutputFormat, Logger,
                                                 TensorBoardOutputFormat)

    # SB3's CSV log is opened for writing: a resumed segment gets a file of its own
    # (progress_from_<steps>.csv) instead of overwriting the rows before the interrupt
    csv_name = f"progress_from_{start_steps}.csv" if resume else "progress.csv"
    model.set_logger(Logger(run_dir, [CSVOutputFormat(os.path.join(run_dir, csv_name)),
                                      TensorBoardOutputFormat(run_dir)]))
    info = {"config": config.name, "env_id": config.env_id, "algo": config.algo,
            "seed": seed, "total_timesteps": config.total_timesteps, "n_envs": config.n_envs,
            "threads": int(threads), "device": device, "versions": _versions(),
            "status": "running",
            "wall_s": wall_before, "timesteps": start_steps}
    if resumed:
        info["resumed"] = resumed
    _write_json(info_path, info)
    if config.imitation and not resume:  # DAgger from the expert: its steps count
        from .imitation import pretrain

        labels = []
        info["imitation"] = pretrain(model, model.get_env(), config, seed, labels=labels)
        start_steps = model.num_timesteps = int(info["imitation"]["steps"])
        wall_before = info["imitation"]["wall_s"]
        info["wall_s"], info["timesteps"] = wall_before, start_steps
        _write_json(info_path, info)
        t_start = time.perf_counter()  # the imitation's wall time is in wall_before
    callback = run_callback = _callbacks(config, run_dir, feedforward, config.eval_freq,
                                         wall_before, start_steps)
    if config.imitation and not resume:  # the learning curve's first point: after DAgger
        from stable_baselines3.common.callbacks import CallbackList

        from .imitation import critic_warmup

        callback.init_callback(model)
        callback.evaluate(start_steps)
        save_checkpoint(model, run_dir, start_steps)  # the imitated policy, before RL
        from .imitation import bc_replay

        extra = [c for c in (critic_warmup(model, config, start_steps),
                             bc_replay(model, config, labels, seed)) if c is not None]
        if extra:
            callback = CallbackList([callback, *extra])
    if progress_bar is None:
        progress_bar = sys.stdout.isatty()
    remaining = config.total_timesteps - start_steps
    try:
        if remaining > 0:
            model.learn(remaining, callback=callback,
                        reset_num_timesteps=not (resume or config.imitation),
                        progress_bar=progress_bar)
    except KeyboardInterrupt:
        info["status"] = "interrupted"
        save_checkpoint(model, run_dir, model.num_timesteps)
        raise
    finally:
        info["wall_s"] = wall_before + time.perf_counter() - t_start
        info["timesteps"] = int(model.num_timesteps)
        if info["status"] == "running":
            info["status"] = "done" if model.num_timesteps >= config.total_timesteps \
                else "stopped"
        _write_json(info_path, info)
    if run_callback.model is not None:  # learn() ran: a last point on the learning curve
        run_callback.evaluate(model.num_timesteps)
    model.save(os.path.join(run_dir, "model.zip"))
    if hasattr(model.get_env(), "obs_rms"):
        model.get_env().save(os.path.join(run_dir, "vecnormalize.pkl"))
    save_checkpoint(model, run_dir, model.num_timesteps)
    print(f"[{config.name} seed {seed}] done: {model.num_timesteps} steps in "
          f"{info['wall_s'] / 60:.1f} min -> {run_dir}", flush=True)
    return run_dir


def new_model(config: TrainConfig, venv, seed: int, device: str = "cpu"):
    """A fresh model of ``config``'s algorithm, policy and settings on ``venv``, its
    networks on torch ``device``."""
    from .algorithms import algo_kwargs, algorithm_class, policy_kwargs

    return algorithm_class(config.algo)(config.policy, venv, seed=seed, device=device, verbose=0,
                                        policy_kwargs=policy_kwargs(config.policy_kwargs),
                                        **algo_kwargs(config.algo_kwargs))


def load_run(run_dir: str, checkpoint: int | None = None, device: str = "cpu"):
    """``(config, model, obs_normalizer, run_info)`` of a run folder (or a policy folder),
    the model on torch ``device`` (:func:`torch_device`); ``checkpoint`` (env steps): the
    run's checkpoint at that step instead of its final model (the run may still be going
    on)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from .algorithms import algorithm_class
    from .config import load_config
    from .envs import make_single_env

    cfg_path = os.path.join(run_dir, "config.toml")
    if not os.path.exists(cfg_path):
        raise RunError(f"{run_dir}: no config.toml (not a run or policy folder)")
    info = {}
    if os.path.exists(os.path.join(run_dir, "run.json")):
        try:
            with open(os.path.join(run_dir, "run.json")) as f:
                info = json.load(f)
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise RunError(f"{run_dir}/run.json is not valid JSON ({e}); restore it from the "
                           "run or its policy export") from None
        if not isinstance(info, dict):
            raise RunError(f"{run_dir}/run.json must hold a JSON object")
    config = load_config(cfg_path)
    config = config.replace(name=info.get("config", os.path.basename(os.path.abspath(run_dir))))
    model_path = os.path.join(run_dir, "model.zip")
    stats = os.path.join(run_dir, "vecnormalize.pkl")
    if checkpoint is not None:
        model_path = os.path.join(run_dir, "checkpoints", f"model_{checkpoint}.zip")
        stats = os.path.join(run_dir, "checkpoints", f"vecnormalize_{checkpoint}.pkl")
        if not os.path.exists(model_path):
            raise RunError(f"{run_dir}: no checkpoint at {checkpoint} steps "
                           f"(checkpoints/model_{checkpoint}.zip)")
    elif not os.path.exists(model_path):
        raise RunError(f"{run_dir}: no model.zip (the run has not finished; its "
                       "checkpoints can be resumed with --resume)")
    device = torch_device(device)
    try:
        model = algorithm_class(config.algo).load(model_path, device=device)
    except Exception as e:  # a truncated or foreign file: SB3 raises ValueError, zip errors
        raise RunError(f"{model_path} could not be loaded as a {config.algo} model ({e}); "
                       "the file is damaged or not the run's") from None
    env = DummyVecEnv([lambda: make_single_env(config, evaluation=True,
                                               feedforward=_zero_feedforward(config))])
    for what, model_space, env_space in (
            ("observation", model.observation_space, env.observation_space),
            ("action", model.action_space, env.action_space)):
        if model_space.shape != env_space.shape:
            raise RunError(f"{run_dir}: the model's {what} space {model_space.shape} is not "
                           f"the {what} space {env_space.shape} of {config.env_id} with the "
                           "config's env_kwargs: config.toml is not the one it was trained with")
    normalizer = None
    if os.path.exists(stats):
        try:
            normalizer = VecNormalize.load(stats, env)
        except Exception as e:  # a damaged or foreign pickle
            raise RunError(f"{stats} could not be loaded as VecNormalize statistics ({e})") \
                from None
        if normalizer.obs_rms.mean.shape != env.observation_space.shape:
            raise RunError(f"{stats}: statistics of shape {normalizer.obs_rms.mean.shape}, "
                           f"not the env's observations {env.observation_space.shape}")
        normalizer.training = False
        normalizer.norm_reward = False
    elif config.normalize_obs:
        raise RunError(f"{run_dir}: no vecnormalize.pkl, but the configuration normalises "
                       "observations (normalize_obs = true): without the statistics the "
                       "policy would act on unnormalised inputs; copy the run's file back")
    return config, model, normalizer, info


def _zero_feedforward(config):
    """A placeholder table for envs whose only use is holding normalisation stats."""
    if not config.warm_start:
        return None
    from .envs import make_base_env

    env = make_base_env(config)
    base = env.unwrapped
    table = np.zeros((base.steps_per_cycle, base.action_space.shape[0]))
    env.close()
    return table
