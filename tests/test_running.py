"""A second subject and motion: OpenSim's Hamner 2010 running example (subject02), which
has no ID file. Read with its old GRF header, reduced to the planar HAT, its torques from
our inverse dynamics, tracked by the OCP."""


import mujoco
import numpy as np
import pytest


@pytest.fixture(scope="module")
def running(hamner, tmp_path_factory):
    from mtg_envs.data import GaitTrial
    from mtg_envs.data.storage import StorageWarning
    from mtg_envs.models import convert

    out = tmp_path_factory.mktemp("subject02")
    convert(hamner["subject02_scaled.osim"], str(out))
    with pytest.warns(StorageWarning, match="datarows=901 but the file has 601"):
        trial = GaitTrial.from_files(hamner["subject02_running_ik.mot"],
                                     hamner["subject02_running_grf.mot"],
                                     hamner["subject02_running_grf.xml"])
    return trial, mujoco.MjModel.from_xml_path(str(out / "hat2d.xml"))


def test_running_has_flight_phases_and_its_cycles_are_found(running):
    trial, _ = running
    right, left = trial.events["calcn_r"], trial.events["calcn_l"]
    assert len(right.heel_strikes) >= 10 and len(left.heel_strikes) >= 10
    cycle = trial.gait_cycle("calcn_r", index=1)
    duration = cycle.time[-1] - cycle.time[0]
    assert 0.55 < duration < 0.8  # running: a stride of about 0.65 s
    fz = np.column_stack([cycle.loads[b].force[:, 1] for b in ("calcn_r", "calcn_l")])
    flight = np.all(fz < trial.threshold, axis=1)
    assert 0.1 < flight.mean() < 0.5  # both feet off the ground: running, not walking
    # stance shorter than half the stride (walking: about 60 %)
    r = right.heel_strikes[1]
    off = min(t for t in right.toe_offs if t > r)
    assert (off - r) / duration < 0.5


def test_running_is_tracked_with_our_inverse_dynamics(running):
    from mtg_envs.dynamics.trial_id import OWN_ID_SOURCE
    from mtg_envs.ocp import track

    trial, model = running
    assert trial.id_torques is None
    res = track(trial.gait_cycle("calcn_r", index=1), model, "TD")
    assert res.success and res.torque_source == OWN_ID_SOURCE
    assert res.mean_q_rmse_deg <= 1.0  # the target for TD tracking of running


def test_the_gait_env_runs_on_the_running_trial_under_tvlqr(running, hamner, tmp_path):
    """The gait env on subject02's running cycle (its own model, our ID as the torque
    reference, the belt detected) and the TVLQR around its contact-tracking optimum: the
    model runs on for 300 steps (2.4 s, about 3.5 strides) from a seeded reset."""
    import gymnasium as gym

    import mtg_envs  # noqa: F401
    from mtg_envs.control import CycleLQR
    from mtg_envs.dynamics.trial_id import OWN_ID_SOURCE
    from mtg_envs.models import convert

    trial, _ = running
    convert(hamner["subject02_scaled.osim"], str(tmp_path))
    env = gym.make("mtg_envs/GaitTrackTorque-v1", xml_file=str(tmp_path / "hat2d.xml"),
                   trial=trial.gait_cycle("calcn_r"), max_episode_steps=300)
    base = env.unwrapped
    assert base.ref.torque_source == OWN_ID_SOURCE
    assert 3.0 < base.ref.ground_speed < 4.5  # treadmill running, m/s
    env.reset(seed=0)
    ctrl = CycleLQR.from_ocp(env)
    env.reset(seed=3)
    for n in range(300):
        _, _, terminated, truncated, info = env.step(ctrl())
        assert not terminated, (n, info.get("termination"))
    assert truncated
    assert np.mean(list(info["tracking_rmse_deg"].values())) < 5.0


def test_the_registered_running_envs_use_subject02s_model_and_cycle(hamner):
    """GaitRunTorque-v1 / GaitRunMTG-v1: subject02's converted model (cached, converted
    again only when the .osim or the converter changes) and first right running cycle."""
    import gymnasium as gym

    import mtg_envs  # noqa: F401
    from mtg_envs.dynamics.trial_id import OWN_ID_SOURCE
    from mtg_envs.models import example_model

    path = example_model("subject02-running", "torque")
    assert example_model("subject02-running", "torque") == path  # from the cache
    env = gym.make("mtg_envs/GaitRunTorque-v1")
    base = env.unwrapped
    assert env.spec.max_episode_steps == 1000 and base.fullpath == path
    assert base.ref.torque_source == OWN_ID_SOURCE and 3.0 < base.ref.ground_speed < 4.5
    assert 0.6 < base.steps_per_cycle * base.dt < 0.75  # a running stride, s
    mtg = gym.make("mtg_envs/GaitRunMTG-v1", activation_dynamics=False)
    assert mtg.action_space.shape == (14,)
    assert mtg.unwrapped.fullpath == example_model("subject02-running", "mtg")
    with pytest.raises(KeyError, match="unknown dataset"):
        example_model("subject03")


def test_running_needs_the_fast_ranges_and_then_tracks_within_2_deg(running):
    """Table 3's maximal velocities leave no torque where running has it (the ankle
    extensors' 8 rad/s against push-off at 11 rad/s; the lumbar MTGs' 0.38-0.65 rad/s):
    with hat2d-fast (hat2d plus velocity ranges) the fit on the frames outside the
    tracked cycle moves them past the data's velocities, and the held-out cycle is
    tracked within the issue's 2 deg with the TD cost's terms (cost B without qddot)."""
    from mtg_envs.jobs.fit_mtg import split_samples, trial_samples
    from mtg_envs.mtg import HAT2D
    from mtg_envs.mtg.identify import identify
    from mtg_envs.ocp import track
    from mtg_envs.ocp.tracking import COST_FUNCTIONS

    trial, model = running
    cycle = trial.gait_cycle("calcn_r")
    samples = trial_samples(trial, model)
    part, _, _ = split_samples(samples, (cycle.time[0], cycle.time[-1]), "outside-cycle")
    k = samples.joint_names.index("ankle_angle_l")
    push_off = -samples.theta_dot[:, k][samples.tau[:, k] < 0].min()  # extensors shortening
    assert push_off > HAT2D["ankle_angle_l"].extensor.qdot_max
    res = identify(part, HAT2D, "hat2d-fast")
    assert res.success
    fitted = {(r["group"], r["kind"], r["name"]): r for r in res.parameters}
    assert fitted[("ankle_angle", "extensor", "qdot_max")]["fitted"] > push_off
    assert fitted[("lumbar_extension", "flexor", "qdot_max")]["fitted"] > 0.65
    assert not fitted[("ankle_angle", "extensor", "qdot_max")]["cited"]  # ours, reported
    r = track(cycle, model, "MTG", mtg_params=res.table, max_iter=3000,
              weights=COST_FUNCTIONS["B"][:3] + (0.0,))
    assert r.success and r.mean_q_rmse_deg <= 2.0, r.summary()
