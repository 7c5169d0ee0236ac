"""Gait tracking environments: reference, reward, termination, episode statistics."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import mtg_envs  # noqa: F401
from mtg_envs.envs.gait_track import DEFAULT_WEIGHTS, JOINTS, GaitTrackTorqueEnv

TD, MTG = "mtg_envs/GaitTrackTorque-v1", "mtg_envs/GaitTrackMTG-v1"


@pytest.fixture(autouse=True)
def _data(subject01):
    return subject01


def make(env_id=TD, **kw):
    return gym.make(env_id, **kw).unwrapped


def test_phase_option_starts_on_the_reference():
    env = make(reset_noise_scale=0.0)
    obs, info = env.reset(seed=0, options={"phase": 0.0})
    assert info["phase"] == 0.0
    np.testing.assert_array_equal(env.data.qpos, env.ref.q[0])
    np.testing.assert_array_equal(env.data.qvel, env.ref.qdot[0])
    # the reference is the trial's cycle start: subject01 at the right heel strike
    cycle = env._cycle
    for j, name in enumerate(env.model.joint(i).name for i in range(env.model.njnt)):
        assert env.data.qpos[j] == pytest.approx(cycle.q[0, cycle.column(name)], abs=2e-3)
    env.reset(options={"phase": 0.5})
    assert env._step_index == env.ref.n // 2
    with pytest.raises(ValueError, match=r"phase must be in \[0, 1\)"):
        env.reset(options={"phase": 1.5})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"speed": 1})


def test_random_phase_initialisation_is_seeded():
    env = make()
    phases = {env.reset(seed=s)[1]["phase"] for s in range(10)}
    assert len(phases) > 5
    assert env.reset(seed=3)[1]["phase"] == env.reset(seed=3)[1]["phase"]


def test_cyclic_reference_carries_pelvis_forward():
    """subject01 is on a treadmill: in the belt frame it walks ~1.1 m/s, stance feet still."""
    env = make()
    ref = env.ref
    assert 0.9 < ref.ground_speed < 1.4
    assert ref.advance == pytest.approx(ref.ground_speed * ref.period, abs=0.05)
    np.testing.assert_allclose(ref.q_at(ref.n)[ref.tx_index], ref.q[0, ref.tx_index] + ref.advance)
    assert ref.n == round(ref.period / env.dt)
    # the loaded right foot barely moves in the belt frame (it moved ~1.1 m/s backwards)
    cycle = env._cycle
    fy = np.interp(np.arange(ref.n) * env.dt, cycle.time - cycle.time[0],
                   cycle.loads["calcn_r"].force[:, 1])
    vx = np.gradient(ref.feet[:, 0, 0], env.dt)[fy > 500]
    assert np.median(np.abs(vx)) < 0.15


def test_reward_terms_and_weights():
    env = make(reward_weights={"pose": (1.0, 3.0)}, reset_noise_scale=0.0)
    env.reset(seed=0, options={"phase": 0.2})
    _, reward, _, _, info = env.step(np.zeros(7, dtype=np.float32))
    terms = {k[7:]: v for k, v in info.items() if k.startswith("reward_")}
    assert set(terms) == {"pose", "velocity", "pelvis", "feet", "effort", "assist"}
    assert reward == pytest.approx(sum(terms.values()))
    assert env.reward_weights["pose"] == (1.0, 3.0)
    assert env.reward_weights["feet"] == DEFAULT_WEIGHTS["feet"]
    assert 0 < terms["pose"] <= 1.0 and terms["effort"] == 0.0
    # the pose term is w exp(-k e) with e the summed squared joint-angle error
    i, k = env.ref.index(env._step_index)
    dq = env.data.qpos[env.task.joint_qpos] - env.ref.q[i][env.task.joint_qpos]
    assert terms["pose"] == pytest.approx(math.exp(-3.0 * float(dq @ dq)))
    with pytest.raises(ValueError, match="unknown reward term"):
        make(reward_weights={"style": (1, 1)})


def test_torque_actions_are_scaled_by_the_mjcf_peaks():
    env = make()
    env.reset(seed=0)
    a = np.linspace(-1, 1, 7).astype(np.float32)
    env.step(a)
    np.testing.assert_allclose(env.data.ctrl[env._motor_ids], a * 250.0, rtol=1e-6)
    np.testing.assert_array_equal(env.data.ctrl[env._residual_ids], 0.0)
    assist = make(assist=True)
    assist.reset(seed=0)
    _, _, _, _, info = assist.step(np.r_[np.zeros(7), [0.5, -0.5, 1.0]].astype(np.float32))
    np.testing.assert_allclose(assist.data.ctrl[assist._residual_ids], [500, -1000, 500])
    assert info["reward_assist"] == pytest.approx(-0.1 * (0.25 + 0.25 + 1) / 3)


def test_mtg_env_drives_activation_dynamics():
    env = make(MTG)
    obs, _ = env.reset(seed=0)
    s = env.observation_structure
    start = s["qpos"] + s["pelvis_tx_error"] + s["qvel"]
    np.testing.assert_array_equal(obs[start:start + 14], 0.0)
    obs, *_ = env.step(np.ones(14, dtype=np.float32))
    act = obs[start:start + 14]
    assert np.all(act > 0) and np.all(act < 1)  # rising with tau_act = 15 ms over 8 ms
    np.testing.assert_array_equal(act, env.activation)


def test_reference_initial_activation_gives_the_reference_torques():
    """initial_activation="reference": a reset starts with the activations whose pulling
    MTGs give the trial's torques on the reference state (where within their capacity)."""
    from mtg_envs.mtg import HAT2D, MTGOptions, joint_torques

    env = make(MTG, initial_activation="reference", reset_noise_scale=0.0)
    P, m, checked = HAT2D.arrays(), env.model, 0
    qpos = [m.joint(j).qposadr[0] for j in HAT2D.joint_names]
    dofs = [m.joint(j).dofadr[0] for j in HAT2D.joint_names]
    for phase in (0.0, 0.3, 0.6):
        obs, _ = env.reset(seed=0, options={"phase": phase})
        s = env.observation_structure
        start = s["qpos"] + s["pelvis_tx_error"] + s["qvel"]
        a = env.activation.copy()
        np.testing.assert_array_equal(obs[start:start + 14], a)
        assert np.all((a >= 0) & (a <= 1)) and a.any()
        f = env.ref.frame(env._step_index)
        tau_mtg = joint_torques(env.ref.q[f, qpos], env.ref.qdot[f, dofs], a, P,
                                MTGOptions())[1]
        for j in range(len(HAT2D.joint_names)):
            k = 2 * j + int(np.argmax(a[2 * j:2 * j + 2]))
            assert a[k ^ 1] == 0.0                     # one MTG per joint pulls
            if 0.0 < a[k] < 1.0:
                assert tau_mtg[k] == pytest.approx(env.ref.tau[f, dofs[j]], rel=1e-9)
                checked += 1
    assert checked >= 6
    zero = make(MTG)  # the default: the MTGs off
    zero.reset(seed=0)
    np.testing.assert_array_equal(zero.activation, 0.0)
    with pytest.raises(ValueError, match="initial_activation must be one of"):
        make(MTG, initial_activation="measured")
    with pytest.raises(ValueError, match="needs activation_dynamics=True"):
        make(MTG, initial_activation="reference", activation_dynamics=False)


def test_termination_when_the_pelvis_falls():
    env = make()
    env.reset(seed=0)
    qpos = env.data.qpos.copy()
    qpos[1] = 0.5  # pelvis_ty far below the healthy range
    env.set_state(qpos, env.data.qvel.copy())
    _, _, terminated, truncated, info = env.step(np.zeros(7, dtype=np.float32))
    assert terminated and not truncated
    assert set(info["tracking_rmse_deg"]) == set(JOINTS)
    assert set(info["pelvis_rmse"]) == {"tilt_deg", "tx_m", "ty_m"}
    assert set(info["torque_rmse"]) == set(JOINTS)


def test_episode_rmse_is_thesis_eq9():
    """The episode-end RMSE equals eq. 9 recomputed from the visited states."""
    env = gym.make(TD, max_episode_steps=6)  # the TimeLimit ends it; info has the episode
    base = env.unwrapped
    env.reset(seed=1, options={"phase": 0.3})
    errs, tau_errs = [], []
    info = {}
    for _ in range(6):
        _, _, term, trunc, info = env.step(np.full(7, 0.02, dtype=np.float32))
        q_ref = base.ref.q_at(base._step_index)
        errs.append(base.data.qpos - q_ref)
        i, _ = base.ref.index(base._step_index)
        # the joint torque is the commanded one (0.02 of the 250 N m peaks): the smooth
        # contact's actuators, whose forces qfrc_actuator also projects onto the joints,
        # are not joint torques
        tau_errs.append(np.full(7, 0.02 * 250.0) - base.ref.tau[i][base._joint_dofs])
        if term:
            break
    assert trunc and not term
    rmse = np.sqrt(np.mean(np.square(errs), axis=0))
    for j in range(base.model.njnt):
        name = base.model.joint(j).name
        if name in JOINTS:
            assert info["tracking_rmse_deg"][name] == pytest.approx(math.degrees(rmse[j]))
    pelvis = info["pelvis_rmse"]
    assert pelvis["tilt_deg"] == pytest.approx(math.degrees(rmse[base.task.pelvis_qpos[2]]))
    assert (pelvis["tx_m"], pelvis["ty_m"]) == pytest.approx(tuple(rmse[base.task.pelvis_qpos[:2]]))
    tau_rmse = np.sqrt(np.mean(np.square(tau_errs), axis=0))
    for k, joint in enumerate(JOINTS):
        assert info["torque_rmse"][joint] == pytest.approx(tau_rmse[k])


def test_trial_kwarg_reads_opensim_files(subject01):
    files = {"coordinates": subject01["subject01_walk_IK.mot"],
             "grf": subject01["subject01_walk_grf.mot"],
             "external_loads": subject01["subject01_walk_grf.xml"]}
    env = make(trial=files)
    # no ID file given: our inverse dynamics is the torque reference, and says so
    from mtg_envs.dynamics.trial_id import OWN_ID_SOURCE

    assert env.ref.torque_source == OWN_ID_SOURCE and np.isfinite(env.ref.tau).all()
    env.reset(seed=0)
    _, _, term, _, info = env.step(np.zeros(7, dtype=np.float32))
    with pytest.raises(ValueError, match="must give 'coordinates'"):
        make(trial={"grf": "x"})
    with pytest.raises(TypeError, match="trial must be"):
        make(trial=42)


def test_reference_played_through_the_model_touches_the_ground():
    """Reference poses put the loaded foot's contact spheres on the floor (within 1 cm)."""
    env = make()
    m, d = env.model, env.data
    cycle = env._cycle
    heel = [m.geom("heel_r").id, m.geom("toe_r").id]
    fy = np.interp(np.arange(env.ref.n) * env.dt, cycle.time - cycle.time[0],
                   cycle.loads["calcn_r"].force[:, 1])
    lows = []
    for i in np.flatnonzero(fy > 500):
        d.qpos[:] = env.ref.q[i]
        mujoco.mj_kinematics(m, d)
        lows.append(min(d.geom_xpos[g][2] - m.geom_size[g][0] for g in heel))
    assert np.max(np.abs(lows)) < 0.015


def test_reset_on_ground_lifts_each_reset_until_it_stands_on_the_floor():
    """The measured pose is 1-2.5 cm into subject01's floor at every frame of the cycle
    (the spheres sit 12-14 mm low to carry body weight; the swing toe is in the floor
    too, at 32-37 %); reset_on_ground raises pelvis_ty by exactly that, the noise and
    every other coordinate as without it; the lowest sphere (MuJoCo's sites) then
    touches z = 0."""
    from mtg_envs.contact.spheres import read_spheres

    plain, lifted = make(MTG), make(MTG, reset_on_ground=True)
    assert plain.task.reset_lift is None
    lift = lifted.task.reset_lift
    assert lift.shape == (lifted.ref.n,) and 0.009 < lift.min() and lift.max() < 0.026
    sph = read_spheres(lifted.model)
    m, d = lifted.model, lifted.data
    sites = [m.site(name).id for name in sph.names]  # MuJoCo's own placement of them
    for k in range(0, lifted.ref.n, 7):
        d.qpos[:] = lifted.ref.q[k]
        d.qpos[1] += lift[k]
        mujoco.mj_kinematics(m, d)
        low = (d.site_xpos[sites, 2] - sph.radii).min()
        assert low == pytest.approx(0.0, abs=1e-12)
    for seed in (0, 20009):
        plain.reset(seed=seed)
        lifted.reset(seed=seed)
        assert plain._step_index == lifted._step_index
        dq = lifted.data.qpos - plain.data.qpos
        assert dq[1] == pytest.approx(lift[lifted._step_index], abs=1e-12)
        assert np.all(np.delete(dq, 1) == 0)
        np.testing.assert_array_equal(lifted.data.qvel, plain.data.qvel)
    with pytest.raises(TypeError, match="reset_on_ground"):
        make(TD, reset_on_ground="yes")


@pytest.mark.parametrize("kwargs, error, message", [
    ({"effort_weight": float("nan")}, ValueError, "effort_weight must be finite"),
    ({"effort_weight": -1.0}, ValueError, r"effort_weight must be in \[0, inf\)"),
    ({"assist_weight": "0.1"}, TypeError, "assist_weight must be a real number"),
    ({"pelvis_height_range": (1.5, 0.5)}, ValueError, "low < high"),
    ({"pelvis_height_range": 1.0}, ValueError, "must be a pair"),
    ({"max_tilt_error": 0.0}, ValueError, r"max_tilt_error must be in \(0, inf\)"),
    ({"max_pose_error": float("inf")}, ValueError, "max_pose_error must be finite"),
    ({"reset_noise_scale": -0.1}, ValueError, "reset_noise_scale"),
    ({"reference_steps": ()}, ValueError, "at least one step"),
    ({"reference_steps": (1, 0)}, ValueError, "positive integer"),
    ({"reward_weights": {"pose": (1.0, -2.0)}}, ValueError, "kernel must be in"),
    ({"reward_weights": {"pose": 1.0}}, ValueError, r"must be \(weight, kernel\)"),
    ({"reward_weights": {"posture": (1, 1)}}, ValueError, "unknown reward term"),
])
@pytest.mark.parametrize("env_id", [TD, MTG])
def test_bad_kwargs_are_rejected_with_a_clear_error(env_id, kwargs, error, message):
    with pytest.raises(error, match=message):
        make(env_id, **kwargs)


def test_phase_accepts_any_real_number_type():
    env = make(reset_noise_scale=0.0)
    env.reset(seed=0, options={"phase": np.float32(0.5)})
    assert env._step_index == env.ref.n // 2
    env.reset(seed=0, options={"phase": np.int64(0)})
    assert env._step_index == 0
    with pytest.raises(TypeError, match="phase must be a real number"):
        env.reset(options={"phase": True})


def test_pelvis_tx_error_is_observed_and_termination_is_named():
    env = make(reset_noise_scale=0.0)
    obs, _ = env.reset(seed=0, options={"phase": 0.0})
    k = env.observation_structure["qpos"]
    assert obs[k] == 0.0  # on the reference at reset
    env.data.qpos[env.ref.tx_index] += 0.3  # the model 0.3 m ahead of the reference
    assert env._get_obs()[k] == pytest.approx(0.3)
    env.data.qpos[env.ref.tx_index] += 0.5
    _, _, terminated, _, info = env.step(np.zeros(7, dtype=np.float32))
    assert terminated and info["termination"] == "pelvis position"


def test_the_registered_time_limit_ends_episodes_and_info_reports_them():
    assert gym.spec(TD).max_episode_steps == gym.spec(MTG).max_episode_steps == 1000
    env = gym.make(TD, max_episode_steps=3, max_tilt_error=10.0, max_pose_error=10.0,
                   pelvis_height_range=(-10.0, 10.0), max_tx_error=100.0)
    env.reset(seed=0)
    for k in range(3):
        _, _, term, trunc, info = env.step(np.zeros(7, dtype=np.float32))
    assert trunc and not term and "tracking_rmse_deg" in info and "torque_rmse" in info
    assert info["tracking_rmse_deg"] == env.unwrapped.episode_statistics()["tracking_rmse_deg"]
    with pytest.raises(TypeError, match="max_episode_steps=N"):
        gym.make(TD, episode_steps=10)
    with pytest.raises(TypeError, match="positional"):
        GaitTrackTorqueEnv("hat2d.xml")  # keyword-only: no 18 positions to get wrong
    with pytest.raises(gym.error.DeprecatedEnv, match="GaitTrackTorque-v1"):
        gym.make("mtg_envs/GaitTrackTorque-v0")


def test_overground_is_told_from_the_pelvis_not_the_feet():
    """The same cycle moved forwards at 1.2 m/s (overground walking) gets no belt."""
    from mtg_envs.envs.reference import CyclicReference

    env = make(reset_noise_scale=0.0)
    cycle = env.cycle
    ref = CyclicReference(cycle.in_belt_frame(-1.2), env.model, env.dt)
    assert ref.overground and ref.ground_speed == 0.0
    assert not env.ref.overground and env.ref.ground_speed > 0.9  # subject01: treadmill


def test_belt_frame_keeps_the_stance_foot_still_and_is_the_envs():
    """In the belt frame of belt_speed the loaded foot stands still (the OCP's floor), at
    the speed the env's reference uses; the change of frame moves pelvis_tx and the
    centres of pressure alike and nothing else."""
    import mujoco

    from mtg_envs.dynamics.belt import belt_speed

    env = make(reset_noise_scale=0.0)
    cycle = env.cycle
    v = belt_speed(cycle, env.model)
    assert v == pytest.approx(env.ref.ground_speed, abs=0.02)
    moved = cycle.in_belt_frame(v)
    k = cycle.column("pelvis_tx")
    t = cycle.time - cycle.time[0]
    np.testing.assert_allclose(moved.q[:, k] - cycle.q[:, k], v * t, atol=1e-12)
    np.testing.assert_allclose(moved.qdot[:, k] - cycle.qdot[:, k], v, atol=1e-12)
    others = [i for i in range(len(cycle.coordinate_names)) if i != k]
    np.testing.assert_array_equal(moved.q[:, others], cycle.q[:, others])
    for b, ld in cycle.loads.items():
        np.testing.assert_allclose(moved.loads[b].point[:, 0] - ld.point[:, 0], v * t, atol=1e-12)
        np.testing.assert_array_equal(moved.loads[b].force, ld.force)
    assert belt_speed(moved, env.model) == 0.0  # its pelvis now travels: overground
    # the loaded right heel's fore-aft speed in the belt frame
    from mtg_envs.dynamics.trial_id import dof_order, in_model_coordinates

    mc = in_model_coordinates(moved, env.model)
    cols = dof_order(mc, env.model)
    data = mujoco.MjData(env.model)
    bid = env.model.body("calcn_r").id
    x = []
    for qi in mc.q[:, cols]:
        data.qpos[:] = qi
        mujoco.mj_kinematics(env.model, data)
        x.append(data.xpos[bid, 0])
    vx = np.gradient(np.array(x), t)
    loaded = mc.loads["calcn_r"].force[:, 1] > 200
    assert np.median(np.abs(vx[loaded])) < 0.1  # against about 1.1 m/s on the belt
    with pytest.raises(ValueError, match="pelvis_tx"):
        from dataclasses import replace

        replace(cycle, coordinate_names=tuple("c%d" % i for i in range(len(others) + 1))) \
            .in_belt_frame(1.0)


def test_a_window_without_a_full_cycle_is_a_one_pass_reference():
    from mtg_envs.data import subject01_trial

    window = subject01_trial().window(0.8, 1.3)  # half a second, no full cycle
    from mtg_envs.analysis.convergence import GAIT_NO_TERMINATION

    env = gym.make(TD, trial=window, cyclic_reference=False, reset_noise_scale=0.0,
                   **GAIT_NO_TERMINATION).unwrapped
    env.reset(seed=0, options={"phase": 0.0})
    n = env.steps_per_cycle
    assert n == round(0.5 / env.dt) + 1 and env.ref.advance == 0.0
    for k in range(n):
        _, _, term, trunc, info = env.step(np.zeros(7, dtype=np.float32))
        if term or trunc:
            break
    assert trunc and not term and k + 1 == n - 1 and "tracking_rmse_deg" in info
    assert env.reference_index == n - 1 and env.ref.phase(env._step_index) == 1.0


def test_a_reference_outside_the_joint_ranges_is_refused_by_the_env():
    from dataclasses import replace

    env = make()
    cycle = env.cycle
    q = cycle.q.copy()
    k = cycle.column("knee_angle_l")
    q[:, k] = -q[:, k]  # a knee counted positive in flexion, fed in by name
    with pytest.raises(ValueError, match="knee_angle_l leaves the model's joint range"):
        make(trial=replace(cycle, q=q))


def test_a_mirrored_half_cycle_is_a_cyclic_reference():
    from mtg_envs.data import subject01_trial

    full = subject01_trial().mirrored_cycle("calcn_r")
    env = make(trial=full)
    env.reset(seed=0)
    assert env.steps_per_cycle == round((full.time[-1] - full.time[0]) / env.dt)
    env.step(np.zeros(7, dtype=np.float32))
