"""Reinforcement-learning jobs: configurations, short trainings, save/load/evaluate, resume.

Smoke tests only (a few hundred steps): no training to a result runs in CI.
"""

import json
import os

import gymnasium as gym
import numpy as np
import pytest

import mtg_envs  # noqa: F401
from mtg_envs.rl.config import (ConfigError, available_configs, load_config, parse_config,
                                to_toml)

pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")  # stable-baselines3's


def tiny(config, **changes):
    """A configuration cut to a smoke test's size."""
    kw = dict(total_timesteps=256, n_envs=2, eval_freq=128, eval_episodes=1,
              checkpoint_freq=128)
    algo = dict(config.algo_kwargs)
    if config.algo.upper() == "PPO":
        algo.update(n_steps=64, batch_size=64, n_epochs=1)
    else:
        algo.update(learning_starts=64, buffer_size=1000, batch_size=32)
    kw.update(algo_kwargs=algo)
    kw.update(changes)
    return config.replace(**kw)


def test_every_bundled_configuration_loads_and_names_its_source():
    names = available_configs()
    assert names, "no bundled configurations"
    for name in names:
        cfg = load_config(name)
        assert cfg.source and cfg.env_id.startswith("mtg_envs/")
        assert cfg.total_timesteps > 0


def test_configuration_errors_say_what_is_wrong(tmp_path):
    base = {"source": "test", "env_id": "mtg_envs/PendulumTorque-v1", "algo": "PPO",
            "total_timesteps": 10}
    with pytest.raises(ConfigError, match="unknown key"):
        parse_config({**base, "n_env": 4}, "x")
    with pytest.raises(ConfigError, match="missing required key 'source'"):
        parse_config({k: v for k, v in base.items() if k != "source"}, "x")
    with pytest.raises(ConfigError, match="n_envs must be a positive integer"):
        parse_config({**base, "n_envs": 0}, "x")
    with pytest.raises(ConfigError, match="must be a table"):
        parse_config({**base, "env_kwargs": 3}, "x")
    with pytest.raises(ConfigError, match='is now mtg_envs/GaitTrackTorque-v1.*write env_id'):
        parse_config({**base, "env_id": "mtg_envs/GaitTrackTorque-v0"}, "x")
    with pytest.raises(ConfigError, match="not registered; the library's"):
        parse_config({**base, "env_id": "mtg_envs/NoSuch-v1"}, "x")
    bad = tmp_path / "bad.toml"
    bad.write_text("source = \n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(str(bad))
    with pytest.raises(ConfigError, match="no configuration"):
        load_config("no-such-config")


def test_base_configurations_merge_tables_and_resolve_to_toml(tmp_path):
    (tmp_path / "parent.toml").write_text(
        'source = """p, "quoted"\nand a second line"""\nenv_id = "mtg_envs/PendulumTorque-v1"\nalgo = "PPO"\n'
        'total_timesteps = 100\n[env_kwargs]\npreset = "I"\nhorizon = 1.0\n')
    (tmp_path / "child.toml").write_text(
        f'base = "{tmp_path / "parent.toml"}"\ntotal_timesteps = 200\n'
        '[env_kwargs]\npreset = "II"\n')
    cfg = load_config(str(tmp_path / "child.toml"))
    assert cfg.total_timesteps == 200 and cfg.env_kwargs == {"preset": "II", "horizon": 1.0}
    import tomllib

    again = parse_config(tomllib.loads(to_toml(cfg)), cfg.name)
    assert again.replace(path="") == cfg.replace(path="")
    header = to_toml(cfg).splitlines()[0]
    assert header.endswith(str(tmp_path / "child.toml"))  # a user's own file: named as given


def test_a_bundled_configuration_resolves_without_the_machine_s_path():
    header = to_toml(load_config("pendulum-td-I-ppo")).splitlines()[0]
    assert header == ("# pendulum-td-I-ppo, resolved by mtg_envs.rl.config from "
                      "mtg_envs/rl/configs/pendulum-td-I-ppo.toml")


def test_algorithms_by_name_from_sb3_and_contrib():
    from mtg_envs.rl.algorithms import algo_kwargs, algorithm_class

    assert algorithm_class("ppo").__name__ == "PPO"
    assert algorithm_class("SAC").__name__ == "SAC"
    pytest.importorskip("sb3_contrib")
    assert algorithm_class("TQC").__name__ == "TQC"
    with pytest.raises(ValueError, match="unknown algorithm 'XYZ'.*PPO"):
        algorithm_class("XYZ")
    lr = algo_kwargs({"learning_rate": "linear:1e-3"})["learning_rate"]
    assert lr(1.0) == pytest.approx(1e-3) and lr(0.5) == pytest.approx(5e-4)
    with pytest.raises(ValueError, match="linear:<start>"):
        algo_kwargs({"learning_rate": "cosine:1e-3"})


def _train_evaluate_twice(cfg, tmp_path):
    from mtg_envs.jobs.evaluate import evaluate_run
    from mtg_envs.rl.training import train

    run = train(cfg, seed=3, run_dir=str(tmp_path / "run"))
    for f in ("config.toml", "model.zip", "run.json", "eval.csv", "progress.csv"):
        assert os.path.exists(os.path.join(run, f)), f
    info = json.loads(open(os.path.join(run, "run.json")).read())
    assert info["status"] == "done" and info["timesteps"] >= cfg.total_timesteps
    a, rec_a, _ = evaluate_run(run, episodes=2)
    b, rec_b, _ = evaluate_run(run, episodes=2)
    assert [r["return"] for r in rec_a] == [r["return"] for r in rec_b]
    a["records"] = rec_a
    return run, a


@pytest.mark.parametrize("algo", ["PPO", "SAC"])
def test_pendulum_training_smoke(tmp_path, algo):
    base = load_config("pendulum-mtg-I-ppo")
    cfg = tiny(base.replace(algo=algo, algo_kwargs={"gamma": 0.99}))
    run, result = _train_evaluate_twice(cfg, tmp_path)
    task = result["tasks"][0]
    assert task["ocp_cost"] == pytest.approx(0.5995, rel=2e-3)  # the fixed-horizon optimum
    assert task["ratio"] == pytest.approx(task["rl_cost"] / task["ocp_cost"])
    # a smoke test's policy ends far from the goal: flagged beside its ratio
    assert abs(task["final_angle_error_deg"]) > 1 and task["goal_reached"] is False
    assert result["goal_reached_fraction"] == 0.0


def test_a_missed_goal_is_flagged_beside_the_cost_ratio(capsys):
    """Within 1 deg and 0.1 rad/s of rest at the goal counts as reached (the bounds
    included); the console and the Markdown table say so beside the ratio."""
    from mtg_envs.rl.evaluation import goal_reached
    from mtg_envs.rl.report import aggregate, print_group, results_markdown

    assert goal_reached(1.0, -0.1) and goal_reached(-0.3, 0.0)
    assert not goal_reached(1.01, 0.0) and not goal_reached(0.0, 0.11)
    assert not goal_reached(float("nan"), 0.0)

    def task(q_fin, ratio, err, vel):
        return {"task": {"q_ini": 0.0, "q_fin": q_fin, "horizon": 1.0}, "rl_cost": ratio,
                "ocp_cost": 1.0, "ratio": ratio, "final_angle_error_deg": err,
                "final_velocity": vel, "goal_reached": goal_reached(err, vel)}

    tasks = [task(0.5, 1.01, 0.4, 0.02), task(1.0, 0.81, 23.0, 0.0)]
    result = {"family": "pendulum", "seed": 0, "timesteps": 10, "train_wall_s": 60.0,
              "task_set": "evaluation tasks", "tasks": tasks, "mean_cost_ratio": 0.91,
              "worst_cost_ratio": 1.01, "max_abs_final_angle_error_deg": 23.0,
              "goal_reached_fraction": 0.5}
    agg = aggregate([result])
    print_group("x", [result], agg)
    out = capsys.readouterr().out
    assert "= 0.8100; final angle error +23.00 deg, velocity +0.000 rad/s: GOAL MISSED" in out
    assert "= 1.0100; final angle error +0.40 deg, velocity +0.020 rad/s: goal reached" in out
    assert "goal reached (within 1 deg and 0.1 rad/s) in 50% of the episodes" in out
    table = results_markdown({"x": {"aggregate": agg}})
    assert "| goal reached (1 deg, 0.1 rad/s) |" in table and "| 50% | 1 (0) |" in table
    # random tasks: one line per seed, with the tasks both within 2 % and at the goal and
    # the worst task (here the cheaper ratio's goal was missed: it does not count)
    tasks = [task(0.5, 1.01, 0.4, 0.02), task(0.1, 0.99, 0.2, 0.3), task(-0.2, 1.30, 0.1, 0.0)]
    random = {**result, "task_set": "3 random tasks", "tasks": tasks, "mean_cost_ratio": 1.1,
              "worst_cost_ratio": 1.3, "goal_reached_fraction": 2 / 3}
    print_group("x", [random], aggregate([random]))
    out = capsys.readouterr().out
    assert ("goal reached in 2 of 3, within 2 % of the optimum with the goal reached in 1; "
            "worst task +0.0 -> "
            "-11.5 deg (optimum 1): goal reached") in out


def test_progress_lines_end_once_at_100_percent_with_the_steps_done(tmp_path, capsys):
    """A budget that is not a whole number of rollouts (128 steps each here): the last
    rollout runs past it; the progress lines never pass 100 % nor show a negative ETA,
    reach 100 % once, and the closing line gives the steps really done."""
    from mtg_envs.rl.training import train

    train(tiny(load_config("pendulum-td-I-ppo"), total_timesteps=200), seed=0,
          run_dir=str(tmp_path / "run"))
    out = capsys.readouterr().out.splitlines()
    progress = [line for line in out if " steps (" in line]
    shares = [int(line.split(" steps (")[1].split(" %")[0]) for line in progress]
    assert shares == sorted(shares) and shares.count(100) == 1 and max(shares) == 100
    assert "/200 steps (100 %)" in progress[-1] and "ETA -" not in " ".join(progress)
    assert "done: 256 steps" in out[-1]


def test_resume_continues_a_run_to_its_budget(tmp_path):
    from mtg_envs.rl.training import RunError, train

    cfg = tiny(load_config("pendulum-td-I-ppo"))
    run = train(cfg, seed=0, run_dir=str(tmp_path / "run"))
    with pytest.raises(RunError, match="holds a run already"):
        train(cfg, seed=0, run_dir=run)
    train(cfg, seed=0, run_dir=run, resume=True, total_timesteps=512)  # extended
    info = json.loads(open(os.path.join(run, "run.json")).read())
    assert info["timesteps"] >= 512 and info["status"] == "done"
    [resumed] = info["resumed"]
    assert resumed["total_timesteps"] == 512 and 256 <= resumed["at_steps"] < 512
    from mtg_envs.jobs.train import export_policy

    readme = open(os.path.join(export_policy(run, str(tmp_path / "policy")), "README.md")).read()
    assert f"then resumed at {resumed['at_steps']} to 512" in readme
    steps = [int(line.split(",")[0]) for line in open(os.path.join(run, "eval.csv"))
             .read().splitlines()[1:]]
    assert steps == sorted(steps) and steps[-1] >= 512
    assert len(set(steps)) == len(steps)  # no point twice (the final one on a periodic one)
    # the first segment's training log is kept; the resumed one has its own
    first = open(os.path.join(run, "progress.csv")).read().splitlines()
    later = open(os.path.join(run, f"progress_from_{resumed['at_steps']}.csv")).read()
    assert len(first) > 1 and len(later.splitlines()) > 1


@pytest.mark.parametrize("name", ["gait-td-assist-warm-ppo", "gait-mtg-ppo"])
def test_gait_training_smoke(tmp_path, subject01, name, capsys):
    cfg = tiny(load_config(name), eval_env_kwargs={"reset_noise_scale": 0.0})
    run, result = _train_evaluate_twice(cfg, tmp_path)
    s = result["summary"]
    # the summary is the records' (an independent recount of the episodes it played)
    records = result["records"]
    assert s["full_fraction"] == pytest.approx(np.mean([r["length"] == 1000 for r in records]))
    assert s["cycles"]["mean"] == pytest.approx(s["length"]["mean"] / run_steps_per_cycle(run))
    # every episode that did not reach the time limit says why it ended
    assert sum(s["terminations"].values()) == round(s["episodes"] * (1 - s["full_fraction"]))
    assert set(s["terminations"]) <= {"non-finite state", "pelvis height", "pelvis tilt",
                                      "pelvis position", "pose"}
    # beside the env's default smooth contact, the contact-consistent tracking optimum
    # (0.31 deg with the measured GRF prescribed, beside MuJoCo's contact)
    assert result["ocp"]["TD"]["mean_q_rmse_deg"] == pytest.approx(0.67, abs=0.05)
    assert set(s["tracking_rmse_deg"]) >= {"knee_angle_r", "lumbar_extension"}
    # the README row: beside the agent, the OCP of the run's own model and MTG table
    from mtg_envs.jobs.evaluate import run_evaluation

    run_evaluation([run], episodes=1, out_dir=str(tmp_path / "evaluation"), figures=False)
    # it prints the paths it wrote, as they are
    written = capsys.readouterr().out.strip().splitlines()[-1]
    json_path = tmp_path / "evaluation" / name / "evaluation.json"
    assert json_path.is_file() and str(json_path) in written and "<config>" not in written
    row = (tmp_path / "evaluation" / "results.md").read_text().splitlines()[-1]
    ocp = result["ocp"][result["model"]]
    assisted = "assist" in name
    assert row.startswith(f"| {name} (assisted) |" if assisted else f"| {name} |")
    assert ("% at cap" in row) == assisted
    if assisted:  # the assist's figures, per pelvis actuator, in every assisted record
        a = result["summary"]["assist"]
        assert set(a["mean_abs"]) == {"pelvis_tx", "pelvis_ty", "pelvis_tilt"}
        assert set(a["mean_abs_bw_pct"]) == {"pelvis_tx", "pelvis_ty"}
    assert f"| {ocp['mean_q_rmse_deg']:.2f} / {ocp['mean_tau_rmse']:.2f}" in row
    assert ("(hat2d) |" in row) == (result["model"] == "MTG")


def test_feedforward_residual_starts_from_the_ocp(subject01):
    import gymnasium as gym

    from mtg_envs.rl.feedforward import FeedforwardResidual, ocp_feedforward

    env = gym.make("mtg_envs/GaitTrackTorque-v1", reset_noise_scale=0.0)
    table = ocp_feedforward(env)
    base = env.unwrapped
    assert table.shape == (base.steps_per_cycle, 7)
    wrapped = FeedforwardResidual(env, table, residual_scale=0.2)
    wrapped.reset(seed=0, options={"phase": 0.25})
    i = base.reference_index
    np.testing.assert_allclose(wrapped.action(np.zeros(7)), table[i])
    np.testing.assert_allclose(wrapped.action(np.ones(7)), np.clip(table[i] + 0.2, -1, 1))
    with pytest.raises(ValueError, match="finite"):
        wrapped.action(np.full(7, np.nan))
    with pytest.raises(ValueError, match="table has shape"):
        FeedforwardResidual(env, table[:-1], 0.2)


def test_cli_errors_are_one_line(capsys, tmp_path):
    from mtg_envs.cli import main

    assert main(["train", "no-such-config"]) == 2
    assert main(["train"]) == 2
    assert main(["evaluate", str(tmp_path)]) == 2
    assert main(["train", "pendulum-td-I-ppo", "--seeds", "-1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 4 and all(line.startswith("mtg-envs: ") for line in err)


def test_the_torch_device_is_checked_before_any_work(capsys, tmp_path):
    from mtg_envs.cli import main
    from mtg_envs.rl.config import RunError
    from mtg_envs.rl.training import torch_device

    assert torch_device("cpu") == "cpu" and torch_device(" CPU ") == "cpu"
    for bad in ("gpu", "cpu:0", "cuda:", "cuda:x", "cuda:-1", "cuda:\u0661", ""):
        with pytest.raises(RunError, match="is not cpu, cuda or cuda:<index>"):
            torch_device(bad)
    if torch.cuda.is_available():
        n = torch.cuda.device_count()
        assert torch_device("cuda") == "cuda" and torch_device("CUDA:0") == "cuda:0"
        with pytest.raises(RunError, match=f"has {n} CUDA device"):
            torch_device(f"cuda:{n}")
        absent = f"cuda:{n}"
    else:
        with pytest.raises(RunError, match="no CUDA device is available"):
            torch_device("cuda")
        absent = "cuda"
    out = tmp_path / "runs"
    capsys.readouterr()
    assert main(["train", "pendulum-td-I-ppo", "--device", absent, "--out", str(out)]) == 2
    assert main(["evaluate", os.path.join(os.path.dirname(__file__), os.pardir, "baselines",
                                          "policies", "pendulum-td-goal-ppo"),
                 "--device", "gpu", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("mtg-envs: device ") for line in err)
    assert not out.exists()  # refused before anything was written


DEVICES = ["cpu", pytest.param("cuda", marks=pytest.mark.skipif(
    not torch.cuda.is_available(), reason="no CUDA device"))]


@pytest.mark.parametrize("device", DEVICES)
def test_a_run_trains_and_evaluates_on_its_device(tmp_path, device):
    """Behaviour cloning (per-action and tapered label weights), DAgger, the replay of the
    labels during PPO and the evaluation all run on the device asked for; run.json says
    which, and the policy evaluates alike on the CPU."""
    from mtg_envs.jobs.evaluate import evaluate_run
    from mtg_envs.rl.training import load_run, train

    cfg = load_config("pendulum-td-goal-dagger-ppo")
    cfg = tiny(cfg, env_kwargs={**cfg.env_kwargs, "horizon": 0.2},
               imitation={**cfg.imitation, "trajectories": 4, "iterations": 1, "steps": 40,
                          "epochs": 5, "critic_warmup": 0, "action_weights": [1.0],
                          "taper_steps": 3, "bc_replay": 2})
    run = train(cfg, seed=2, run_dir=str(tmp_path / "run"), device=device)
    assert json.load(open(os.path.join(run, "run.json")))["device"] == device
    _, model, _, _ = load_run(run, device=device)
    assert model.policy.device.type == device
    here, _, _ = evaluate_run(run, episodes=1, device=device)
    cpu, _, _ = evaluate_run(run, episodes=1)
    assert here["tasks"][0]["rl_cost"] == pytest.approx(cpu["tasks"][0]["rl_cost"], rel=1e-4)


def test_an_exported_policy_evaluates_like_its_run(tmp_path):
    from mtg_envs.jobs.evaluate import evaluate_run
    from mtg_envs.jobs.train import export_policy
    from mtg_envs.rl.training import train

    run = train(tiny(load_config("pendulum-td-I-ppo")), seed=1, run_dir=str(tmp_path / "run"))
    dest = export_policy(run, str(tmp_path / "policy"))
    assert os.path.getsize(os.path.join(dest, "model.zip")) < os.path.getsize(
        os.path.join(run, "model.zip"))  # no optimiser state
    a, _, _ = evaluate_run(run, episodes=1)
    b, _, _ = evaluate_run(dest, episodes=1)
    assert a["tasks"][0]["rl_cost"] == b["tasks"][0]["rl_cost"]
    from mtg_envs.jobs.evaluate import run_evaluation

    out = tmp_path / "evaluation"
    run_evaluation([dest], episodes=1, out_dir=str(out), figures=False)
    table = (out / "results.md").read_text()
    assert f"| pendulum-td-I-ppo | -70->-20: {a['tasks'][0]['ratio']:.3f} |" in table
    readme = open(os.path.join(dest, "README.md")).read()
    assert "pendulum-td-I-ppo" in readme and "CC BY" not in readme  # no data behind it
    import json

    # the run folder as given (a relative one stays relative: no machine's path committed)
    assert json.load(open(os.path.join(dest, "run.json")))["exported_from"] == os.path.normpath(run)


def test_a_gait_policy_credits_the_data():
    from mtg_envs.jobs.train import CREDIT, GAIT_DATA_CREDIT

    text = CREDIT.format(config="gait-td-ppo", seed=0, steps=1, minutes=1,
                         env_id="mtg_envs/GaitTrackTorque-v1", data=GAIT_DATA_CREDIT)
    assert "CC BY 3.0" in text and "opensim-models" in text


def test_reciprocal_activation_maps_one_command_to_the_pair():
    import gymnasium as gym

    from mtg_envs.rl.envs import ReciprocalActivation

    env = ReciprocalActivation(gym.make("mtg_envs/PendulumMTG-v1", reserve=True))
    assert env.action_space.shape == (2,)
    np.testing.assert_allclose(env.action(np.array([0.4, 2.0])), [0.4, 0.0, 2.0])
    np.testing.assert_allclose(env.action(np.array([-0.7, -1.0])), [0.0, 0.7, -1.0])
    with pytest.raises(ValueError, match="needs MTGs"):
        ReciprocalActivation(gym.make("mtg_envs/PendulumTorque-v1"))
    base = {"source": "t", "env_id": "mtg_envs/PendulumMTG-v1", "algo": "PPO",
            "total_timesteps": 1}
    with pytest.raises(ConfigError, match="action_wrapper must be"):
        parse_config({**base, "action_wrapper": "mirror"}, "x")


def test_a_policy_on_a_fitted_table_names_the_table_it_needs(tmp_path, subject01):
    import shutil

    from mtg_envs.jobs.train import export_policy
    from mtg_envs.mtg.params import TABLE_DIR, resolve_json
    from mtg_envs.rl.training import train

    table = tmp_path / "fitted.json"
    shutil.copyfile(resolve_json("hat2d", TABLE_DIR, "MTG table"), table)
    cfg = tiny(load_config("gait-mtg-ppo"), env_kwargs={"mtg_params": str(table)})
    run = train(cfg, seed=0, run_dir=str(tmp_path / "run"))
    readme = open(os.path.join(export_policy(run, str(tmp_path / "policy")), "README.md")).read()
    assert f"Needs the MTG table {table}" in readme and "fit-mtg" in readme


def test_imitation_tables_are_checked():
    base = {"source": "test", "env_id": "mtg_envs/GaitTrackTorque-v1", "algo": "PPO",
            "total_timesteps": 10}
    with pytest.raises(ConfigError, match=r"\[imitation\] keys"):
        parse_config({**base, "imitation": {"expert": "tvlqr", "iters": 3}}, "x")
    with pytest.raises(ConfigError, match="expert must be"):
        parse_config({**base, "imitation": {"expert": "human"}}, "x")
    with pytest.raises(ConfigError, match="steps must be a positive integer"):
        parse_config({**base, "imitation": {"steps": 0}}, "x")
    with pytest.raises(ConfigError, match="beta must be in"):
        parse_config({**base, "imitation": {"beta": 2}}, "x")
    with pytest.raises(ConfigError, match="policy_iterations must be a non-negative"):
        parse_config({**base, "imitation": {"policy_iterations": -1}}, "x")
    with pytest.raises(ConfigError, match=r"excitation_margin must be in \[0, 0.5\)"):
        parse_config({**base, "imitation": {"excitation_margin": 0.5}}, "x")
    with pytest.raises(ConfigError, match="excitation_margin is the TVLQR expert's"):
        parse_config({**base, "imitation": {"expert": "ocp", "excitation_margin": 0.1}}, "x")
    with pytest.raises(ConfigError, match="bc_replay must be a non-negative integer"):
        parse_config({**base, "imitation": {"bc_replay": 1.5}}, "x")
    with pytest.raises(ConfigError, match=r"bc_replay_decay must be in \(0, 1\]"):
        parse_config({**base, "imitation": {"bc_replay_decay": 0}}, "x")
    for bad in (1.0, [1.0, -2.0], [True], [float("nan")]):
        with pytest.raises(ConfigError, match="action_weights must be a list of positive"):
            parse_config({**base, "imitation": {"action_weights": bad}}, "x")
    for bad in (0.1, [1.0, -0.1, 0.0], [False], [float("inf")]):
        with pytest.raises(ConfigError, match="ocp_weights must be a list of non-negative"):
            parse_config({**base, "imitation": {"ocp_weights": bad}}, "x")
    with pytest.raises(ConfigError, match="ocp_weights are the TVLQR expert's"):
        parse_config({**base, "imitation": {"expert": "ocp", "ocp_weights": [1, 0.1, 0]}}, "x")
    with pytest.raises(ConfigError, match="relative_cost must be true or false"):
        parse_config({**base, "imitation": {"expert": "ocp", "relative_cost": 1}}, "x")
    with pytest.raises(ConfigError, match='relative_cost needs expert = "ocp"'):
        parse_config({**base, "imitation": {"relative_cost": True}}, "x")
    for bad in (0, -0.1, float("nan"), True):
        with pytest.raises(ConfigError, match="relative_cost_floor must be a positive number"):
            parse_config({**base, "imitation": {"expert": "ocp",
                                                "relative_cost_floor": bad}}, "x")
    for bad in (-1, 2.5, True):
        with pytest.raises(ConfigError, match="taper_steps must be a non-negative integer"):
            parse_config({**base, "imitation": {"expert": "ocp", "taper_steps": bad}}, "x")
    with pytest.raises(ConfigError, match='taper_steps needs expert = "ocp"'):
        parse_config({**base, "imitation": {"taper_steps": 10}}, "x")
    with pytest.raises(ConfigError, match="extra_trajectories and extra_task_range go together"):
        parse_config({**base, "imitation": {"expert": "ocp", "trajectories": 4,
                                            "extra_trajectories": 2}}, "x")
    with pytest.raises(ConfigError, match="extra_trajectories add to behaviour cloning's"):
        parse_config({**base, "imitation": {"expert": "ocp", "extra_trajectories": 2,
                                            "extra_task_range": [-0.2, 0.2]}}, "x")
    with pytest.raises(ConfigError, match="extra_task_range must have low < high"):
        parse_config({**base, "imitation": {"expert": "ocp", "trajectories": 4,
                                            "extra_trajectories": 2,
                                            "extra_task_range": [0.2, -0.2]}}, "x")
    ocp = {"expert": "ocp", "trajectories": 4}
    for counts, ranges, why in (
            ([2, 3], [[-0.2, 0.2]], "needs one count per extra_task_range, got 2 and 1"),
            ([2], [-0.2, 0.2], "is a list where extra_task_range is a list of ranges"),
            (2, [[-0.2, 0.2]], "is a list where extra_task_range is a list of ranges"),
            ([2, 0], [[-0.2, 0.2], [0.5, 0.9]], "must be positive integers, got 0"),
            ([2, 1], [[-0.2, 0.2], [0.9, 0.5]], "extra_task_range must have low < high")):
        with pytest.raises(ConfigError, match=why):
            parse_config({**base, "imitation": {**ocp, "extra_trajectories": counts,
                                                "extra_task_range": ranges}}, "x")
    parse_config({**base, "imitation": {**ocp, "extra_trajectories": [2, 1],
                                        "extra_task_range": [[-0.2, 0.2], [0.5, 0.9]]}}, "x")
    for bad in ("linear", "", 1):
        with pytest.raises(ConfigError, match=r"fit_schedule must be one of \['constant', "
                                              r"'cosine'\], got"):
            parse_config({**base, "imitation": {"fit_schedule": bad}}, "x")


def test_ocp_weights_must_fit_the_envs_tracking_ocp():
    """Checked on the env, before the expert's OCP: 3 weights for a torque-driven env's
    tracking (Table 4's terms), 4 for an MTG env's (Table 6's)."""
    from types import SimpleNamespace

    from mtg_envs.rl.imitation import _check_ocp_weights

    td, mtg = (SimpleNamespace(unwrapped=SimpleNamespace(n_mtg=n)) for n in (0, 14))
    _check_ocp_weights([], mtg, "x")
    _check_ocp_weights([1.0, 0.1, 0.0], td, "x")
    _check_ocp_weights([1.0, 0.1, 0.001, 0.0], mtg, "x")
    with pytest.raises(ValueError, match="ocp_weights has 3 weights; the tracking OCP of an MTG "
                                         "env has 4"):
        _check_ocp_weights([1.0, 0.1, 0.0], mtg, "x")
    with pytest.raises(ValueError, match="has 4 weights; the tracking OCP of a torque-driven"):
        _check_ocp_weights([1.0, 0.1, 0.001, 0.0], td, "x")


def test_weighted_behaviour_cloning_fits_the_heavy_action_first():
    """``action_weights``: a policy with one hidden unit can fit one of two independent
    labels, and the weighted fit chooses the heavier one; a weight count that is not the
    agent's action count is refused."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO

    from mtg_envs.rl.imitation import _fit, action_weights

    env = gym.make("mtg_envs/PendulumMTG-v1")
    assert env.action_space.shape == (2,)
    rng = np.random.default_rng(0)
    X = rng.normal(size=(256, env.observation_space.shape[0])).astype(np.float32)
    Y = (0.5 + 0.3 * np.tanh(X[:, :2])).astype(np.float32)  # each action its own input

    def errors(weights):
        model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0,
                    policy_kwargs={"net_arch": {"pi": [1], "vf": [8]}})
        optim = torch.optim.Adam(model.policy.parameters(), lr=1e-2)
        _fit(model.policy, optim, X, Y, 100, 64, np.random.default_rng(0),
             action_weights({"action_weights": weights}, 2, "x"))
        mean = model.policy.predict(X, deterministic=True)[0]
        return np.sqrt(((mean - Y) ** 2).mean(axis=0))

    first, second = errors([1.0, 1e-3]), errors([1e-3, 1.0])
    assert first[0] < 0.5 * first[1] and second[1] < 0.5 * second[0]
    assert action_weights({}, 2, "x") is None
    with pytest.raises(ValueError, match="action_weights has 3 weights, the agent has 2"):
        action_weights({"action_weights": [1.0, 1.0, 1.0]}, 2, "x")
    env.close()


def test_label_weights_pull_the_fit_to_the_heavier_labels():
    """Per-label weights (``relative_cost``'s 1 / J*): the same states labelled 0.2 nine
    times as heavily as 0.8 are fitted at the weighted mean 0.26, not the plain 0.5."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO

    from mtg_envs.rl.imitation import _fit

    env = gym.make("mtg_envs/PendulumTorque-v1")
    X = np.random.default_rng(0).normal(size=(128, 4)).astype(np.float32)
    X2 = np.concatenate([X, X])
    Y = np.concatenate([np.full((128, 1), 0.2), np.full((128, 1), 0.8)]).astype(np.float32)
    w = np.concatenate([np.full(128, 1.8), np.full(128, 0.2)])  # mean 1

    def fitted(label_weights):
        model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0)
        optim = torch.optim.Adam(model.policy.parameters(), lr=3e-3)
        _fit(model.policy, optim, X2, Y, 60, 64, np.random.default_rng(0), None,
             label_weights)
        return float(model.policy.predict(X, deterministic=True)[0].mean())

    assert fitted(None) == pytest.approx(0.5, abs=0.05)
    assert fitted(w) == pytest.approx(0.26, abs=0.05)
    env.close()


def test_per_label_weights_taper_the_last_steps_and_divide_by_the_optimum():
    """``taper_steps = K``: a label k steps before the end weighs min(1, k / K), the others 1;
    with ``relative_cost`` too, times 1 / max(J*, floor) normalised to mean 1."""
    from mtg_envs.rl.imitation import DEFAULTS, per_label_weights

    left = np.array([1, 5, 10, 11, 100])
    J = np.array([0.5, 0.5, 0.001, 1.0, 0.5])
    assert per_label_weights(DEFAULTS, J, left) is None
    taper = per_label_weights({**DEFAULTS, "taper_steps": 10}, J, left)
    np.testing.assert_allclose(taper, [0.1, 0.5, 1.0, 1.0, 1.0])
    relative = per_label_weights({**DEFAULTS, "relative_cost": True}, J, left)
    inverse = 1 / np.array([0.5, 0.5, 0.01, 1.0, 0.5])  # J* floored at 0.01
    np.testing.assert_allclose(relative, inverse / inverse.mean())
    both = per_label_weights({**DEFAULTS, "relative_cost": True, "taper_steps": 10}, J, left)
    np.testing.assert_allclose(both, relative * taper)


def test_cosine_fit_schedule_anneals_each_fit_to_zero_and_restores_the_rate():
    """``fit_schedule = "cosine"``: minibatch step ``t`` of ``T`` runs at
    ``lr * (1 + cos(pi t / T)) / 2`` (the first at ``lr``, the last near 0), the optimiser
    gets ``lr`` back after the fit; "constant" keeps ``lr`` throughout."""
    import gymnasium as gym
    import torch
    from stable_baselines3 import PPO

    from mtg_envs.rl.imitation import _fit

    env = gym.make("mtg_envs/PendulumTorque-v1")
    X = np.random.default_rng(0).normal(size=(100, 4)).astype(np.float32)
    Y = np.tanh(X[:, :1]).astype(np.float32)

    def rates(schedule):
        model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0)
        optim = torch.optim.Adam(model.policy.parameters(), lr=2e-3)
        seen, step = [], optim.step

        def record(*args, **kwargs):
            seen.append(optim.param_groups[0]["lr"])
            return step(*args, **kwargs)

        optim.step = record
        _fit(model.policy, optim, X, Y, 3, 32, np.random.default_rng(0), schedule=schedule)
        assert optim.param_groups[0]["lr"] == 2e-3
        return np.array(seen)

    T = 3 * 4  # 3 epochs of ceil(100 / 32) minibatches
    np.testing.assert_allclose(rates("cosine"),
                               1e-3 * (1 + np.cos(np.pi * np.arange(T) / T)), rtol=1e-12)
    np.testing.assert_allclose(rates("constant"), np.full(T, 2e-3))
    env.close()


def test_bc_replay_pulls_the_actor_to_the_labels_after_each_rollout_not_while_frozen():
    """The replay callback: after a rollout the policy's action mean is nearer the labels;
    while the critic warms up (actor frozen) nothing moves."""
    import torch
    from stable_baselines3 import PPO

    from mtg_envs.rl.imitation import _actor_parameters, bc_replay

    cfg = tiny(load_config("pendulum-mtg-goal-dagger-ppo"),
               imitation={"expert": "ocp", "bc_replay": 20, "learning_rate": 1e-2})
    import gymnasium as gym
    env = gym.make("mtg_envs/PendulumTorque-v1")
    model = PPO("MlpPolicy", env, n_steps=64, batch_size=64, seed=0)
    rng = np.random.default_rng(0)
    X = rng.normal(size=(500, env.observation_space.shape[0])).astype(np.float32)
    Y = np.full((500, env.action_space.shape[0]), 0.7, np.float32)

    def error():
        with torch.no_grad():
            return float(np.mean((model.policy.predict(X, deterministic=True)[0] - Y) ** 2))

    assert bc_replay(model, cfg.replace(imitation={"expert": "ocp"}), [(X, Y, None)], 0) is None
    cb = bc_replay(model, cfg, [(X, Y, None)], 0)
    cb.init_callback(model)
    before = error()
    for p in _actor_parameters(model.policy):
        p.requires_grad_(False)
    cb.on_rollout_end()
    assert error() == before
    for p in _actor_parameters(model.policy):
        p.requires_grad_(True)
    cb.on_rollout_end()
    assert error() < 0.5 * before
    env.close()


def test_dagger_fits_the_policy_to_the_expert_and_counts_its_steps(tmp_path, subject01):
    """The imitation stage: the policy's actions move to the TVLQR expert's on states it
    did not learn from, its steps start the learning curve, and run.json records it."""
    import gymnasium as gym

    from mtg_envs.control import CycleLQR
    from mtg_envs.rl.evaluation import Policy
    from mtg_envs.rl.training import load_run, train

    cfg = tiny(load_config("gait-td-dagger-ppo"), total_timesteps=1200, eval_freq=10_000,
               imitation={"expert": "tvlqr", "iterations": 1, "policy_iterations": 1,
                          "steps": 400, "epochs": 30,
                          "critic_warmup": 100_000})  # the actor frozen through the PPO

    run = train(cfg, seed=0, run_dir=str(tmp_path / "run"))
    info = json.loads(open(os.path.join(run, "run.json")).read())
    assert info["imitation"]["steps"] == 800 and info["timesteps"] >= 1200
    # the expert's iteration, then one of the policy alone (beta 0)
    assert [it["beta"] for it in info["imitation"]["iterations"]] == [1.0, 0.0]
    rows = open(os.path.join(run, "eval.csv")).read().splitlines()
    assert rows[1].startswith("800,")  # the first point: right after the imitation
    # held-out states (another seed): the fitted policy is near the expert, an untrained
    # one is not
    env = gym.make("mtg_envs/GaitTrackTorque-v1")
    env.reset(seed=77)
    expert = CycleLQR.from_ocp(env)
    _, model, normalizer, _ = load_run(run)
    # the observation statistics the policy was fitted on stay as they were, saved too
    mean = normalizer.obs_rms.mean.copy()
    normalizer.obs_rms.update(np.full((4, mean.size), 1e3))
    np.testing.assert_array_equal(normalizer.obs_rms.mean, mean)
    from stable_baselines3 import PPO

    fresh = PPO("MlpPolicy", gym.make("mtg_envs/GaitTrackTorque-v1"), seed=1, device="cpu")
    learned, untrained = Policy(model, normalizer), Policy(fresh, normalizer)
    err_l, err_u = [], []
    obs, _ = env.reset(seed=77)
    for _ in range(60):
        u = expert()
        err_l.append(np.mean((learned(obs) - u) ** 2))
        err_u.append(np.mean((untrained(obs) - u) ** 2))
        obs, _, terminated, truncated, _ = env.step(u)
        if terminated or truncated:
            break
    assert np.mean(err_l) < 0.2 * np.mean(err_u)


def test_assist_stats_count_forces_against_body_weight_and_the_cap():
    from mtg_envs.rl.evaluation import assist_stats

    bw = 700.0
    peak = np.array([1000.0, 2000.0, 500.0])
    forces = np.array([[0.0, 100.0, 10.0], [-300.0, 2000.0, -500.0], [100.0, -200.0, 0.0],
                       [1000.0, 0.0, 0.0]])
    s = assist_stats(forces, peak, bw)
    assert s["mean_abs"] == pytest.approx({"pelvis_tx": 350.0, "pelvis_ty": 575.0,
                                           "pelvis_tilt": 127.5})
    assert s["mean_abs_bw_pct"]["pelvis_ty"] == pytest.approx(100 * 575.0 / 700.0)
    # > 175 N (25 % of 700): tx 300, 1000 -> 2 of 4; ty 2000, 200 -> 2 of 4
    assert s["share_above_25bw"] == pytest.approx({"pelvis_tx": 0.5, "pelvis_ty": 0.5})
    assert s["share_at_cap"] == pytest.approx({"pelvis_tx": 0.25, "pelvis_ty": 0.25,
                                               "pelvis_tilt": 0.25})
    # an agent that reaches 40 % of the peaks (a warm start's residual) is at its cap more
    s = assist_stats(forces, peak, bw, reach=0.4 * peak)
    assert s["share_at_cap"]["pelvis_ty"] == 0.25
    assert s["share_at_agent_cap"] == pytest.approx({"pelvis_tx": 0.25, "pelvis_ty": 0.25,
                                                     "pelvis_tilt": 0.25})
    s = assist_stats(forces, peak, bw, reach=0.1 * peak)
    # >= 100, 200, 50: tx 300, 100, 1000; ty 2000, 200; tilt 500
    assert s["share_at_agent_cap"] == pytest.approx({"pelvis_tx": 0.75, "pelvis_ty": 0.5,
                                                     "pelvis_tilt": 0.25})


def test_assist_reach_goes_through_the_agents_wrappers(subject01):
    """The agent's cap on the assist: the peaks through a warm start's residual (its
    residual_scale of each half range, no feedforward on the assist), the peaks without."""
    from mtg_envs.rl.evaluation import assist_reach
    from mtg_envs.rl.feedforward import FeedforwardResidual

    env = gym.make("mtg_envs/GaitTrackTorque-v1", assist=True)
    base = env.unwrapped
    env.reset(seed=0)
    np.testing.assert_allclose(assist_reach(env), base.assist_peak)
    table = np.zeros((base.steps_per_cycle, base.action_space.shape[0]))
    warm = FeedforwardResidual(env, table, 0.4)
    warm.reset(seed=0)
    np.testing.assert_allclose(assist_reach(warm), 0.4 * base.assist_peak)


def run_steps_per_cycle(run):
    """Env steps of the run's reference cycle (from its own env)."""
    from mtg_envs.rl.config import load_config as _load
    from mtg_envs.rl.envs import make_base_env

    env = make_base_env(_load(os.path.join(run, "config.toml")))
    try:
        return env.unwrapped.steps_per_cycle
    finally:
        env.close()


def test_a_run_with_bc_replay_is_not_resumed_without_its_labels(tmp_path):
    """Its labels are not saved: resuming would drop the replay silently, so it refuses."""
    from mtg_envs.rl.training import RunError, train

    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "latest.json").write_text("{}")
    with pytest.raises(RunError, match="bc_replay cannot be resumed"):
        train(load_config("pendulum-mtg-goal-dagger-bc-ppo"), seed=0, run_dir=str(run),
              resume=True)
