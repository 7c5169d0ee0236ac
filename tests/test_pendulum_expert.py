"""The pendulum's OCP as an expert: re-solvable transcriptions, the feedback expert, and
behaviour cloning / DAgger from it (mtg_envs.control.pendulum_expert, mtg_envs.rl.imitation)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import mtg_envs  # noqa: F401  (registers the envs)
from mtg_envs.ocp.pendulum import build
from mtg_envs.ocp.transcription import solve, transcribe


def test_a_transcription_re_solves_with_other_ends_as_a_fresh_solve():
    nlp = transcribe(build("TD", 0.0, 0.0, intervals=30, final_time=0.6))
    # from a moving start (q, qdot) to rest at the goal, warm-started or not
    x0, xf = [-1.0, 0.5], [-0.4, 0.0]
    fresh_problem = build("TD", -1.0, -0.4, intervals=30, final_time=0.6)
    fresh_problem.x_initial = np.array(x0)
    fresh = solve(fresh_problem)
    again = nlp.solve(x_initial=x0, x_final=xf)
    assert fresh.success and again.success
    assert again.cost == pytest.approx(fresh.cost, rel=1e-6)
    np.testing.assert_allclose(again.x[0], x0)
    np.testing.assert_allclose(again.x[-1], xf, atol=1e-9)
    warm = nlp.solve(x_initial=x0, x_final=xf, guess=(again.x, again.u))
    assert warm.cost == pytest.approx(fresh.cost, rel=1e-6)
    assert warm.iterations < again.iterations and warm.setup_s == 0.0
    with pytest.raises(ValueError, match="x_initial must have 2 values"):
        nlp.solve(x_initial=[0.0])
    with pytest.raises(ValueError, match=r"x_final\[0\] = 3 is outside the state bounds"):
        nlp.solve(x_final=[3.0, 0.0])
    with pytest.raises(ValueError, match="guess must be x"):
        nlp.solve(guess=(again.x[:-1], again.u))


def test_a_final_tolerance_lets_the_end_lie_in_its_band_and_costs_less():
    """``final_tolerance``: the end anywhere within the band around the fixed end; the
    optimum no dearer than the exact end's, ending at the band's edge (a cheaper end is
    nearer the start), and a zero band the exact end's."""
    nlp = transcribe(build("TD", -1.0, 0.5, intervals=40, final_time=1.0))
    exact = nlp.solve()
    tol = np.array([np.radians(1.0), 0.1])
    band = nlp.solve(final_tolerance=tol)
    assert exact.success and band.success
    assert band.cost < exact.cost
    assert np.all(np.abs(band.x[-1] - [0.5, 0.0]) <= tol + 1e-9)
    assert band.x[-1][0] == pytest.approx(0.5 - tol[0], abs=1e-5)
    assert nlp.solve(final_tolerance=[0.0, 0.0]).cost == pytest.approx(exact.cost, rel=1e-8)
    with pytest.raises(ValueError, match="final_tolerance must be 2 non-negative"):
        nlp.solve(final_tolerance=[0.1, -0.1])


def _play(env, expert, options):
    obs, _ = env.reset(seed=0, options=options)
    expert.reset()
    cost, done = 0.0, False
    while not done:
        obs, _, term, trunc, info = env.step(expert())
        cost += sum(v for k, v in info.items() if k.startswith("cost_"))
        done = term or trunc
    return cost, obs


@pytest.mark.parametrize("kind", ["TD", "MTG"])
def test_the_expert_plays_the_fixed_horizon_optimum_in_the_env(kind):
    from mtg_envs.control import PendulumOCPExpert
    from mtg_envs.ocp import predict

    env_id = "mtg_envs/PendulumTorque-v1" if kind == "TD" else "mtg_envs/PendulumMTG-v1"
    kw = {} if kind == "TD" else dict(reserve=True, smooth_fv=True)
    env = gym.make(env_id, horizon=0.4, **kw)
    expert = PendulumOCPExpert(env)
    q_ini, q_fin = math.radians(-70), math.radians(-40)
    cost, obs = _play(env, expert, {"q_ini": q_ini, "q_fin": q_fin})
    # the OCP of the same task and horizon, solved once from rest (one interval per step)
    opt = predict(kind, q_ini=q_ini, q_fin=q_fin, final_time=0.4, intervals=40)
    assert cost == pytest.approx(opt.cost, rel=0.02)
    assert abs(math.degrees(obs[0] - q_fin)) < 0.1 and abs(obs[1]) < 0.01
    assert expert.stats["failed"] == 0 and expert.stats["solves"] >= 40
    # one solve labels the whole episode: its first action is the expert's answer
    env.reset(seed=0, options={"q_ini": q_ini, "q_fin": q_fin})
    expert.reset()
    obs_d, act_d = expert.demonstration()
    # from the reset state, the solution's cost is the task's fixed-horizon optimum
    # (what relative_cost divides the task's labels by)
    assert expert.last_cost == pytest.approx(opt.cost, rel=1e-4)
    assert obs_d.shape == (40, 4) and act_d.shape == (40, env.action_space.shape[0])
    np.testing.assert_allclose(obs_d[0], env.unwrapped._get_obs(), atol=1e-9)
    np.testing.assert_allclose(act_d[0], expert(), atol=1e-6)
    np.testing.assert_allclose(obs_d[:, 3], 0.4 - 0.01 * np.arange(40), atol=1e-12)


def test_the_ocps_reserve_bound_is_the_envs():
    """The OCP's default reserve bound is the MJCF's ctrlrange; an env's ``reserve_limit``
    becomes its expert's and its evaluation's OCP bound. Simulation I's optimum uses at
    most 0.07 N m of reserve: a 1 N m bound leaves it, a 0.02 N m one costs more."""
    from mtg_envs.control import PendulumOCPExpert
    from mtg_envs.control.pendulum_expert import reserve_bound
    from mtg_envs.ocp import predict
    from mtg_envs.ocp.pendulum import RESERVE_LIMIT

    kw = dict(reserve=True, smooth_fv=True)
    assert gym.make("mtg_envs/PendulumMTG-v1", **kw).unwrapped.reserve_limit == RESERVE_LIMIT
    env = gym.make("mtg_envs/PendulumMTG-v1", reserve_limit=1.0, horizon=0.3, **kw)
    assert reserve_bound(env) == {"reserve_limit": 1.0}
    assert reserve_bound(gym.make("mtg_envs/PendulumTorque-v1")) == {}
    expert = PendulumOCPExpert(env)
    env.reset(seed=0)
    expert()
    nlp = next(iter(expert._nlps.values()))
    assert list(nlp.problem.u_bounds[1][:2]) == [100, 1.0]
    opt = {r: predict("MTG", final_time=1.0, intervals=50, starts=[(1.0, 0.0)], reserve_limit=r)
           for r in (RESERVE_LIMIT, 1.0, 0.02)}
    assert np.abs(opt[RESERVE_LIMIT].u[:, 1]).max() < 0.1
    assert opt[1.0].cost == pytest.approx(opt[RESERVE_LIMIT].cost, rel=1e-6)
    assert opt[0.02].cost > opt[RESERVE_LIMIT].cost * (1 + 1e-4)
    assert np.abs(opt[0.02].u[:, 1]).max() <= 0.02 + 1e-9


def test_the_expert_needs_the_ocps_problem():
    from mtg_envs.control import PendulumOCPExpert

    with pytest.raises(ValueError, match="reserve=True, smooth_fv=True"):
        PendulumOCPExpert(gym.make("mtg_envs/PendulumMTG-v1"))
    with pytest.raises(ValueError, match="needs a pendulum env"):
        PendulumOCPExpert(gym.make("Pendulum-v1"))


def test_labels_map_into_the_agents_action_units_through_the_wrappers():
    from mtg_envs.rl.envs import ReciprocalActivation
    from mtg_envs.rl.imitation import agent_action_map

    base = gym.make("mtg_envs/PendulumMTG-v1", reserve=True, smooth_fv=True)
    env = gym.wrappers.RescaleAction(ReciprocalActivation(base), np.float32(-1), np.float32(1))
    to_agent = agent_action_map(env)
    for u in ([0.3, 0.0, -4.0], [0.0, 0.8, 2.5], [0.0, 0.0, 10.0]):
        a = to_agent(u)
        assert env.action_space.contains(a.astype(np.float32))
        # the wrappers map the agent's action back to the expert's
        np.testing.assert_allclose(env.env.action(env.action(a)), u, atol=1e-6)


def test_imitation_tables_are_checked():
    from mtg_envs.rl.imitation import check

    check({"expert": "ocp", "trajectories": 10, "noise": 0.1}, "x")
    with pytest.raises(ValueError, match="trajectories .* needs expert = \"ocp\""):
        check({"expert": "tvlqr", "trajectories": 10}, "x")
    with pytest.raises(ValueError, match="expert must be one of"):
        check({"expert": "mpc"}, "x")
    with pytest.raises(ValueError, match="noise must be a non-negative"):
        check({"expert": "ocp", "noise": -1}, "x")


def test_behaviour_cloning_and_dagger_fit_the_policy_to_the_expert(tmp_path):
    """A short run of pendulum-td-goal-dagger-ppo's pipeline on a 0.2 s horizon, the
    labels weighted by their task's optimum (``relative_cost``): the imitated policy's
    actions on its labelled states match the expert's."""
    from test_rl import tiny

    from mtg_envs.rl.config import load_config
    from mtg_envs.rl.training import train

    cfg = load_config("pendulum-td-goal-dagger-ppo")
    cfg = tiny(cfg, env_kwargs={**cfg.env_kwargs, "horizon": 0.2},
               imitation={**cfg.imitation, "trajectories": 20, "iterations": 1, "steps": 100,
                          "critic_warmup": 64, "epochs": 200, "relative_cost": True})
    run = train(cfg, seed=1, run_dir=str(tmp_path / "run"))
    import json
    import os

    info = json.loads(open(os.path.join(run, "run.json")).read())
    im = info["imitation"]
    assert im["behaviour_cloning"]["samples"] == 20 * 20
    assert im["iterations"][0]["samples"] == 400 + 100 and im["steps"] == 100
    # fitted: far below the error of predicting the mean label
    assert im["behaviour_cloning"]["loss"] < 0.2 * im["behaviour_cloning"]["label_variance"]
    assert im["expert"]["solves"] >= 100  # (0.2 s cannot reach some goals: "failed")
    J = im["task_optimum"]  # every label's task optimum known (none NaN)
    assert 0 < J["min"] <= J["median"] <= J["max"] and J["floor"] == 0.01
    first = open(os.path.join(run, "eval.csv")).read().splitlines()[1]
    assert first.startswith("100,")  # the learning curve starts after the imitation
    # the imitated policy, before RL, is a checkpoint that exports as a policy
    from mtg_envs.jobs.evaluate import evaluate_run
    from mtg_envs.jobs.train import export_policy

    dest = export_policy(run, str(tmp_path / "imitated"), checkpoint=100)
    exported = json.loads(open(os.path.join(dest, "run.json")).read())
    assert exported["timesteps"] == 100 and exported["status"] == "checkpoint"
    assert open(os.path.join(dest, "eval.csv")).read().splitlines()[1:] == [first]
    assert "checkpoint at 100 env steps" in open(os.path.join(dest, "README.md")).read()
    result, _, _ = evaluate_run(dest, episodes=1)
    assert result["timesteps"] == 100 and result["checkpoint"] == 100 and len(result["tasks"]) == 1


def test_random_task_evaluation_refuses_a_policy_without_a_task_range(capsys):
    from mtg_envs.cli import main

    assert main(["evaluate", "baselines/policies/pendulum-td-goal-ppo",
                 "--random-tasks", "0"]) == 2
    assert main(["evaluate", "baselines/policies/gait-td-warm-ppo", "--random-tasks", "3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(e.startswith("mtg-envs: ") for e in err)
    assert "--random-tasks must be positive" in err[0]


def _imitated(cfg):
    """``pretrain`` on a fresh model of ``cfg`` (seed 0): its normalising vec env, the
    statistics and the labels ``(observations, actions, weights)``."""
    from mtg_envs.rl.envs import make_vec_env, normalize
    from mtg_envs.rl.imitation import pretrain
    from mtg_envs.rl.training import new_model

    venv = normalize(make_vec_env(cfg, 0), cfg)
    labels = []
    stats = pretrain(new_model(cfg, venv, 0), venv, cfg, 0, log=lambda s: None, labels=labels)
    return venv, stats, labels[0]


def test_tapered_labels_weigh_by_the_steps_left_in_their_own_observation():
    """``taper_steps``: every label's weight, behaviour cloning's and DAgger's, is
    min(1, k / K) with k the env steps left that its own observation says (time_left / dt):
    the steps left are counted with the label, not beside it."""
    from test_rl import tiny

    from mtg_envs.rl.config import load_config

    cfg = load_config("pendulum-mtg-I-dagger-r1-taper")
    assert cfg.imitation["taper_steps"] == 10
    cfg = tiny(cfg, env_kwargs={**cfg.env_kwargs, "horizon": 0.2},
               imitation={**cfg.imitation, "iterations": 1, "policy_iterations": 1,
                          "steps": 30, "epochs": 5, "bc_replay": 1})
    venv, stats, (X, Y, w) = _imitated(cfg)
    assert len(X) == 20 + 2 * 30 and stats["steps"] == 60
    time_left = venv.unnormalize_obs(X)[:, 3]
    k = np.round(time_left / 0.01)
    assert set(k) == set(range(1, 21))  # every step of the 0.2 s episodes labelled
    np.testing.assert_allclose(w, np.minimum(1, k / 10), atol=1e-6)
    venv.close()


def test_extra_demonstrations_draw_their_tasks_in_the_extra_range():
    """``extra_trajectories = m``: behaviour cloning gets ``m`` more OCP solutions whose
    start and goal angles (the labels' first observation and goal) lie in
    ``extra_task_range``; a range outside the env's ``task_range`` is refused; lists give
    several sets, each in its range."""
    from test_rl import tiny

    from mtg_envs.rl.config import load_config
    from mtg_envs.rl.imitation import pretrain
    from mtg_envs.rl.training import new_model

    cfg = load_config("pendulum-td-goal-dagger-200ep-taper-near-rest")
    assert cfg.imitation["extra_trajectories"] == 200
    cfg = tiny(cfg, env_kwargs={**cfg.env_kwargs, "horizon": 0.2},
               imitation={**cfg.imitation, "trajectories": 6, "extra_trajectories": 6,
                          "iterations": 0, "epochs": 2, "bc_replay": 1})
    venv, stats, labels = _imitated(cfg)
    assert stats["behaviour_cloning"]["solutions"] == 12
    obs = venv.unnormalize_obs(labels[0])
    assert len(obs) == 12 * 20
    first = obs[::20]  # each solution's reset state: [q_ini, 0, q_fin, horizon]
    np.testing.assert_allclose(first[:, 3], 0.2, atol=1e-5)
    extra = first[6:, [0, 2]]
    assert np.all(np.abs(extra) <= 0.26 + 1e-6)
    assert np.abs(first[:6, [0, 2]]).max() > 0.26  # the env's own draws span +-80 deg
    wide = tiny(cfg, imitation={**cfg.imitation, "extra_task_range": [-1.5, 0.2]})
    with pytest.raises(ValueError, match=r"extra_task_range \[-1.5, 0.2\] rad must lie inside "
                                         r"the env's task_range"):
        pretrain(new_model(wide, venv, 0), venv, wide, 0, log=lambda s: None)
    venv.close()
    # Several sets: one count per range, each set's angles in its own range, the first
    # set drawn as the single range's (the same seed).
    two = tiny(cfg, imitation={**cfg.imitation, "extra_trajectories": [6, 4],
                               "extra_task_range": [[-0.26, 0.26], [0.9, 1.3]]})
    venv2, stats2, labels2 = _imitated(two)
    assert stats2["behaviour_cloning"]["solutions"] == 16
    first2 = venv2.unnormalize_obs(labels2[0])[::20]
    np.testing.assert_allclose(first2[:12], first, atol=1e-5)
    far = first2[12:, [0, 2]]
    assert len(far) == 4 and np.all((far >= 0.9 - 1e-6) & (far <= 1.3 + 1e-6))
    venv2.close()


def test_the_goal_bands_optimum_ends_in_the_band_for_less():
    """:func:`pendulum_band_ocp`: the env's task solved with its end anywhere within the
    goal flag's 1 deg and 0.1 rad/s, no dearer than the exact end's optimum, its end
    inside the band (the flag counts it as reached) and on its edge."""
    from mtg_envs.rl.evaluation import goal_reached
    from mtg_envs.rl.ocp_reference import pendulum_band_ocp, pendulum_ocp

    env = gym.make("mtg_envs/PendulumTorque-v1")
    env.reset(seed=0, options={"preset": "IV"})
    task = env.unwrapped.task
    exact, band = pendulum_ocp("TD", task, env), pendulum_band_ocp("TD", task, env)
    assert band.success and band.cost < exact.cost
    q_end, v_end = band.x[-1]
    assert goal_reached(math.degrees(q_end - task["q_fin"]), v_end)
    assert max(abs(math.degrees(q_end - task["q_fin"])), abs(v_end) / 0.1) == pytest.approx(
        1.0, abs=1e-4)
    env.close()
