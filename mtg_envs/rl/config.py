"""Training configurations: one versioned TOML file per environment task and algorithm.

A configuration names the environment (``env_id``, ``env_kwargs``), the algorithm
(``algo``: any stable-baselines3 or sb3-contrib class by name, with ``algo_kwargs`` and
``policy_kwargs``), the budget (``total_timesteps``, ``n_envs``), normalisation,
warm start, evaluation and checkpoint cadence, and ``source``: where the
hyperparameters came from. The bundled files live in ``mtg_envs/rl/configs/`` and are
found by name (``pendulum-td-I-ppo``) or by path.

Keys (TOML, top level unless noted)::

    base = "pendulum-td-ppo"        # optional: start from that configuration; the
                                    # tables below are merged key by key into its
    source = "..."                  # where the hyperparameters came from (required)
    env_id = "mtg_envs/..."         # a registered environment
    algo = "PPO"                    # stable-baselines3 / sb3-contrib class name
    total_timesteps = 300000
    n_envs = 8                      # DummyVecEnv (in-process: fastest on 2 cores)
    vec_env = "batch"               # optional: one mujoco.batch.Batch of the
                                    # n_envs (the plugin backends; rl/vector.py)
    seed = 0                        # default seed (the CLI's --seed overrides)
    normalize_obs = true            # VecNormalize statistics, saved with the model
    normalize_reward = true
    rescale_actions = true          # present a [-1, 1] box to the agent
    action_wrapper = "reciprocal"   # optional: one net command per MTG pair (envs.py)
    eval_freq = 50000               # env steps between evaluations (learning curves)
    eval_episodes = 10
    checkpoint_freq = 100000        # env steps between checkpoints (resume)
    [env_kwargs]                    # constructor kwargs of the environment
    [eval_env_kwargs]               # overrides for the evaluation environment
    [algo_kwargs]                   # algorithm kwargs (learning_rate, n_steps, ...)
    [policy_kwargs]                 # net_arch, activation_fn ("tanh", "relu", "elu"), ...
    [warm_start]                    # optional: feedforward = "ocp", residual_scale = 0.3
    [imitation]                     # optional: DAgger from the TVLQR expert first
                                    # (expert = "tvlqr", iterations, steps, ...: imitation.py)
    eval_tasks = [{preset = "I"}]   # optional: reset options evaluated one by one
"""

from __future__ import annotations

import copy
import json
import os
import sys
from dataclasses import dataclass, field, fields

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

CONFIG_DIR = os.path.join(os.path.dirname(__file__), "configs")


class RunError(RuntimeError):
    """A run folder is not in the state asked for (resume without a checkpoint, a damaged
    or mismatched model, missing normalisation statistics); the message says which."""


class ConfigError(ValueError):
    """A configuration file is missing, malformed or inconsistent (the message says how)."""


@dataclass(frozen=True)
class TrainConfig:
    name: str
    source: str
    env_id: str
    algo: str
    total_timesteps: int
    n_envs: int = 8
    seed: int = 0
    normalize_obs: bool = True
    normalize_reward: bool = True
    rescale_actions: bool = True
    eval_freq: int = 50_000
    eval_episodes: int = 10
    checkpoint_freq: int = 100_000
    env_kwargs: dict = field(default_factory=dict)
    eval_env_kwargs: dict = field(default_factory=dict)
    algo_kwargs: dict = field(default_factory=dict)
    policy_kwargs: dict = field(default_factory=dict)
    policy: str = "MlpPolicy"
    warm_start: dict = field(default_factory=dict)
    imitation: dict = field(default_factory=dict)
    eval_tasks: list = field(default_factory=list)
    action_wrapper: str = ""
    vec_env: str = "dummy"
    path: str = ""

    def replace(self, **changes) -> "TrainConfig":
        data = {f.name: copy.deepcopy(getattr(self, f.name)) for f in fields(self)}
        data.update(changes)
        return TrainConfig(**data)

    @property
    def gamma(self) -> float:
        return float(self.algo_kwargs.get("gamma", 0.99))

    def eval_kwargs(self) -> dict:
        """Environment kwargs of the evaluation environment."""
        return {**self.env_kwargs, **self.eval_env_kwargs}


_INT = ("total_timesteps", "n_envs", "seed", "eval_freq", "eval_episodes", "checkpoint_freq")
_BOOL = ("normalize_obs", "normalize_reward", "rescale_actions")
_TABLES = ("env_kwargs", "eval_env_kwargs", "algo_kwargs", "policy_kwargs", "warm_start",
           "imitation")
_WARM_KEYS = {"feedforward", "residual_scale"}


def config_path(name_or_path: str) -> str:
    """The file of a bundled configuration name, or the path itself if it is a file."""
    if os.path.isfile(name_or_path):
        return os.path.abspath(name_or_path)
    path = os.path.join(CONFIG_DIR, f"{name_or_path}.toml")
    if os.path.isfile(path):
        return path
    raise ConfigError(f"no configuration {name_or_path!r}: neither a file nor one of the "
                      f"bundled {available_configs()}")


def available_configs() -> list[str]:
    return sorted(f[:-5] for f in os.listdir(CONFIG_DIR) if f.endswith(".toml"))


def load_config(name_or_path: str) -> TrainConfig:
    """Read and check a configuration (see the module docstring for its keys)."""
    path = config_path(name_or_path)
    raw = _read_with_base(path, seen=())
    return parse_config(raw, name=os.path.basename(path)[:-5], path=path)


def _read_with_base(path, seen):
    try:
        with open(path, "rb") as f:
            raw = tomllib.load(f)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: not valid TOML ({e})") from None
    base = raw.pop("base", None)
    if base is None:
        return raw
    if not isinstance(base, str):
        raise ConfigError(f"{path}: base must be a configuration name")
    base_path = config_path(base) if not os.path.isabs(base) else base
    if base_path in seen or base_path == path:
        raise ConfigError(f"{path}: base configurations form a cycle through {base!r}")
    merged = _read_with_base(base_path, seen + (path,))
    for key, value in raw.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = {**merged[key], **value}
        else:
            merged[key] = value
    return merged


def _check_env_id(env_id: str, where: str) -> None:
    """A registered id; the library's -v0 ids were renamed -v1 (the same envs)."""
    import gymnasium as gym

    import mtg_envs  # noqa: F401  (registers the ids)

    if env_id in gym.registry:
        return
    renamed = env_id[:-3] + "-v1" if env_id.endswith("-v0") else None
    if env_id.startswith("mtg_envs/") and renamed in gym.registry:
        raise ConfigError(f"{where}: env_id {env_id} is now {renamed} (the same env, with "
                          "its max_episode_steps registered and flat reward_* info keys): "
                          f"write env_id = \"{renamed}\" in the configuration")
    known = sorted(i for i in gym.registry if i.startswith("mtg_envs/"))
    hint = "" if env_id.startswith("mtg_envs/") else " (or an id Gymnasium knows)"
    raise ConfigError(f"{where}: env_id {env_id!r} is not registered; the library's: "
                      f"{known}{hint}")


def parse_config(raw: dict, name: str, path: str = "") -> TrainConfig:
    where = path or name
    known = {f.name for f in fields(TrainConfig)} - {"name", "path"}
    unknown = set(raw) - known
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}; known: {sorted(known)}")
    for key in ("source", "env_id", "algo", "total_timesteps"):
        if key not in raw:
            raise ConfigError(f"{where}: missing required key {key!r}")
    for key in ("source", "env_id", "algo", "policy"):
        if key in raw and not (isinstance(raw[key], str) and raw[key]):
            raise ConfigError(f"{where}: {key} must be a non-empty string")
    _check_env_id(raw["env_id"], where)
    for key in _INT:
        if key in raw:
            v = raw[key]
            if isinstance(v, bool) or not isinstance(v, int) or v < (0 if key == "seed" else 1):
                raise ConfigError(f"{where}: {key} must be a "
                                  f"{'non-negative' if key == 'seed' else 'positive'} "
                                  f"integer, got {v!r}")
    for key in _BOOL:
        if key in raw and not isinstance(raw[key], bool):
            raise ConfigError(f"{where}: {key} must be true or false, got {raw[key]!r}")
    for key in _TABLES:
        if key in raw and not isinstance(raw[key], dict):
            raise ConfigError(f"{where}: [{key}] must be a table")
    warm = raw.get("warm_start", {})
    if set(warm) - _WARM_KEYS:
        raise ConfigError(f"{where}: [warm_start] keys are {sorted(_WARM_KEYS)}, got "
                          f"{sorted(warm)}")
    if warm and warm.get("feedforward") != "ocp":
        raise ConfigError(f"{where}: [warm_start] feedforward must be \"ocp\"")
    if raw.get("imitation"):
        from .imitation import check

        try:
            check(raw["imitation"], where)
        except ValueError as e:
            raise ConfigError(str(e)) from None
    if raw.get("action_wrapper", "") not in ("", "reciprocal"):
        raise ConfigError(f"{where}: action_wrapper must be \"reciprocal\" or absent, got "
                          f"{raw['action_wrapper']!r}")
    if raw.get("vec_env", "dummy") not in ("dummy", "batch"):
        raise ConfigError(f"{where}: vec_env must be \"dummy\" or \"batch\", got "
                          f"{raw['vec_env']!r}")
    if raw.get("vec_env") == "batch" and (raw.get("warm_start") or raw.get("action_wrapper")):
        raise ConfigError(f"{where}: vec_env = \"batch\" takes no warm_start or "
                          "action_wrapper (they wrap single envs)")
    tasks = raw.get("eval_tasks", [])
    if not (isinstance(tasks, list) and all(isinstance(t, dict) for t in tasks)):
        raise ConfigError(f"{where}: eval_tasks must be a list of tables (reset options)")
    return TrainConfig(name=name, path=path, **raw)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v) if not isinstance(v, float) or v == v else "nan"
    if isinstance(v, str):  # a JSON string is a TOML basic string (same escapes)
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise ConfigError(f"cannot write {v!r} ({type(v).__name__}) to TOML")


def _provenance(path: str | None) -> str:
    """Where a configuration came from, for a run folder's header: a bundled one by its
    path inside the package (no machine's absolute path in a shipped file), others as given."""
    if not path:
        return "memory"
    if os.path.dirname(os.path.abspath(path)) == os.path.abspath(CONFIG_DIR):
        return f"mtg_envs/rl/configs/{os.path.basename(path)}"
    return path


def to_toml(config: TrainConfig) -> str:
    """The configuration, resolved (no ``base``), as TOML: what a run folder keeps."""
    lines = [f"# {config.name}, resolved by mtg_envs.rl.config from {_provenance(config.path)}"]
    tables = []
    for f in fields(TrainConfig):
        if f.name in ("name", "path"):
            continue
        v = getattr(config, f.name)
        if isinstance(v, dict):
            tables.append((f.name, v))
        else:
            lines.append(f"{f.name} = {_toml_value(v)}")
    for name, table in tables:
        lines.append(f"\n[{name}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"
