"""Every committed policy still does, with today's code, what the README says.

Pendulum policies: their cost ratios on I-IV as in the README/docs rows (deterministic
policy and env). Gait policies: two evaluation episodes each (seeds 20000-20001, the README rows' first two of ten),
played as `mtg-envs evaluate` plays them: all full 1000-step episodes where the row has
all ten full, and the mean joint-angle RMSE within 25 % of its README row (two episodes
spread more than ten); a row with falls, whose mean averages them in, plays all ten of
its episodes (its share of full episodes within one episode).
Policies on a fitted MTG table need the table (`mtg-envs fit-mtg --split outside-cycle
--no-track`, derived from the data, never committed): skipped without it.
"""

import os

import pytest

import mtg_envs  # noqa: F401

POLICIES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                        "baselines", "policies")

#: policy -> the README row's mean joint RMSE (deg) and share of full episodes (10
#: episodes from seed 20000)
ROWS = {"gait-td-dagger-ppo": (2.87, 1.0), "gait-td-warm-ppo": (1.96, 1.0),
        "gait-td-warm-ppo-seed1": (1.50, 1.0), "gait-td-warm-ppo-seed2": (1.50, 1.0),
        "gait-td-daggerp-ppo": (3.97, 1.0), "gait-td-daggerp-ppo-seed2": (4.44, 1.0),
        "gait-mtg-fitted-warm-ppo": (2.44, 1.0), "gait-mtg-fitted-ppo": (5.86, 0.8),
        "gait-mtg-fitted-daggerp-ppo": (4.22, 0.8), "gait-mtg-fitted-daggerp-ppo-seed2": (4.44, 0.8),
        "gait-mtg-fitted-daggerp-ground-ppo": (2.09, 1.0),
        "gait-mtg-fitted-daggerp-ground-ppo-seed2": (2.14, 1.0),
        "run-td-dagger-ppo": (4.51, 1.0), "run-td-dagger-ppo-seed1": (5.01, 1.0),
        "run-td-daggerp-ppo": (4.29, 1.0), "run-td-daggerp-ppo-seed1": (4.74, 1.0),
        "run-mtg-fitted-daggerp-ground-ppo": (10.50, 1.0),
        "run-mtg-fitted-daggerp-ground-ppo-seed2": (10.54, 1.0),
        "gait-td-assist-warm-ppo": (1.70, 1.0), "gait-td-assist-warm-ppo-seed2": (1.83, 1.0),
        "gait-mtg-assist-warm-ppo": (9.08, 1.0)}


#: pendulum policy -> its RL cost / fixed-horizon OCP optimum on the thesis' I-IV (seed
#: 20000 on, as `mtg-envs evaluate` plays them) and, per task, whether it reached the goal
#: (1: within 1 deg and 0.1 rad/s of rest at it; docs/rl.md marks the others with * in the
#: rows of the bounded reserve, the older rows give the largest final angle error instead)
PENDULUM_ROWS = {"pendulum-td-goal-ppo": ((1.0083, 0.9761, 1.0501, 1.0078), "0001"),
                 "pendulum-mtg-goal-ppo": ((1.1744, 1.1704, 2.4116, 1.4083), "0000"),
                 "pendulum-td-goal-ppo-seed1": ((1.0303, 0.9861, 1.0249, 1.0007), "1001"),
                 "pendulum-mtg-goal-ppo-seed2": ((1.1109, 1.1717, 2.1793, 1.4823), "1000"),
                 "pendulum-td-goal-dagger": ((1.0061, 1.0089, 0.9895, 0.9927), "1111"),
                 "pendulum-mtg-goal-dagger": ((0.9830, 1.0024, 0.9627, 1.0034), "0001"),
                 "pendulum-mtg-goal-dagger-bc-ppo": ((0.9663, 0.9978, 1.0003, 1.0140), "0001"),
                 "pendulum-mtg-goal-dagger-bc-ppo-seed1": ((1.0555, 1.0409, 0.9595, 1.0214),
                                                           "1101"),
                 "pendulum-mtg-goal-dagger-r1": ((0.9712, 1.0024, 0.9272, 1.0052), "0000"),
                 "pendulum-mtg-goal-dagger-r1-seed2": ((0.9851, 0.9964, 0.9375, 0.9879), "0001"),
                 "pendulum-td-goal-dagger-200ep": ((1.0007, 0.9945, 1.0005, 1.0009), "1111"),
                 "pendulum-td-goal-dagger-200ep-seed1": ((1.0006, 0.9993, 0.9941, 0.9917), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep": ((0.9951, 1.0187, 0.9970, 1.0070), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-seed2": ((1.0111, 1.0294, 0.9875, 1.0026),
                                                             "1111"),
                 "pendulum-td-goal-dagger-200ep-taper": ((0.9994, 0.9954, 0.9925, 0.9945), "1111"),
                 "pendulum-td-goal-dagger-200ep-taper-seed2": ((0.9998, 0.9971, 0.9915, 0.9921),
                                                               "1111"),
                 "pendulum-td-goal-dagger-200ep-taper-cosine": ((0.9999, 0.9978, 0.9895, 0.9926),
                                                                "1111"),
                 "pendulum-td-goal-dagger-200ep-taper-cosine-seed2": (
                     (0.9996, 0.9968, 0.9896, 0.9921), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine": ((0.9982, 1.0131, 0.9867, 1.0008),
                                                              "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine-seed2": (
                     (0.9985, 1.0094, 0.9834, 0.9981), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine-near-rest": (
                     (1.0067, 1.0109, 0.9937, 1.0021), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine-near-rest-seed0": (
                     (1.0033, 1.0085, 0.9936, 1.0019), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine-near-rest-0.5ms": (
                     (1.0012, 1.0043, 0.9933, 1.0003), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine-near-rest-0.5ms-seed0": (
                     (0.9976, 1.0011, 0.9911, 1.0002), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine-near-rest-0.5ms-taper4": (
                     (0.9954, 1.0030, 0.9894, 1.0007), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine-near-rest-0.5ms-taper4-seed0": (
                     (0.9949, 1.0006, 0.9864, 1.0013), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine-near-rest-0.5ms-taper4-tiny-moves": (
                     (0.9969, 1.0015, 0.9908, 1.0019), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine-near-rest-0.5ms-taper4-tiny-moves"
                 "-seed0": (
                     (0.9926, 1.0041, 0.9873, 0.9997), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine-near-rest-0.5ms-taper4-small-moves": (
                     (0.9937, 1.0023, 0.9796, 0.9977), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine-near-rest-0.5ms-taper4-small-moves"
                 "-seed0": (
                     (0.9953, 1.0036, 0.9845, 0.9997), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine-near-rest-taper2-small-moves": (
                     (0.9971, 1.0064, 0.9967, 1.0054), "1111"),
                 "pendulum-mtg-goal-dagger-r1-200ep-cosine-near-rest-taper2-small-moves-seed1": (
                     (0.9943, 1.0108, 0.9834, 0.9978), "1111")}


def test_every_committed_policy_has_a_row():
    names = set(os.listdir(POLICIES))
    assert {n for n in names if not n.startswith("pendulum")} == set(ROWS)
    assert {n for n in names if n.startswith("pendulum")} == set(PENDULUM_ROWS)


@pytest.mark.parametrize("name", sorted(PENDULUM_ROWS))
def test_committed_pendulum_policy_reproduces_its_row(name):
    """Deterministic policy, deterministic env: the same costs, optima and goal flags."""
    from mtg_envs.jobs.evaluate import evaluate_run

    result, _, _ = evaluate_run(os.path.join(POLICIES, name))
    ratios, reached = PENDULUM_ROWS[name]
    assert [t["ratio"] for t in result["tasks"]] == pytest.approx(ratios, abs=2e-4)
    assert "".join("1" if t["goal_reached"] else "0" for t in result["tasks"]) == reached


@pytest.mark.parametrize("name", sorted(ROWS))
def test_committed_policy_reproduces_its_row(name, subject01):
    from mtg_envs.jobs.evaluate import REPORT_SEED
    from mtg_envs.rl.config import load_config
    from mtg_envs.rl.envs import make_feedforward, make_single_env
    from mtg_envs.rl.evaluation import Policy, run_episodes, summarise
    from mtg_envs.rl.training import load_run

    folder = os.path.join(POLICIES, name)
    table = load_config(os.path.join(folder, "config.toml")).env_kwargs.get("mtg_params", "")
    if table.endswith(".json") and not os.path.exists(table):
        pytest.skip(f"{name} needs the fitted table {table} (mtg-envs fit-mtg)")
    config, model, normalizer, _ = load_run(folder)
    if config.env_id.startswith("mtg_envs/GaitRun"):
        from mtg_envs.data import subject02_running_trial

        try:
            subject02_running_trial()
        except Exception as e:  # noqa: BLE001  (the running data are another download)
            pytest.skip(f"subject02's running data not available: {e}")
    env = make_single_env(config, evaluation=True, feedforward=make_feedforward(config))
    rmse_row, full_row = ROWS[name]
    # a row with falls averages them in: all ten of its episodes are played
    episodes = 2 if full_row == 1.0 else 10
    records = run_episodes(Policy(model, normalizer), env, episodes, seed=REPORT_SEED,
                           keep_trajectories=False)
    env.close()
    summary = summarise(records)
    if episodes == 2:  # all full where the row is
        assert summary["full_fraction"] == 1.0, summary["terminations"]
    else:
        assert summary["full_fraction"] == pytest.approx(full_row, abs=0.1), summary["terminations"]
    rmse = summary["mean_joint_tracking_rmse_deg"]["mean"]
    assert rmse == pytest.approx(rmse_row, rel=0.25)
