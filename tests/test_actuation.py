"""MTGActuation binds the parameter table to an MJCF by name, and says clearly when it can't."""

import mujoco
import numpy as np
import pytest

from mtg_envs.actuation import MTGActuation
from mtg_envs.mtg import PENDULUM, MTGOptions, joint_torques

BODY = """<mujoco><worldbody><body><joint name="hinge" type="hinge" axis="0 1 0"/>
<geom type="sphere" size=".1" pos="0 0 -.5"/></body></worldbody><actuator>{}</actuator></mujoco>"""
GOOD = ('<motor name="hinge_flexor" joint="hinge" gear="1"/>'
        '<motor name="hinge_extensor" joint="hinge" gear="1"/>')


def model(actuators):
    return mujoco.MjModel.from_xml_string(BODY.format(actuators))


@pytest.mark.parametrize("backend", ["numpy", "native"])
def test_apply_writes_table_torques_to_ctrl(backend):
    m = model(GOOD)
    d = mujoco.MjData(m)
    act = MTGActuation(m, PENDULUM, backend=backend)
    act.bind(d)
    d.qpos[0], d.qvel[0] = 0.4, -1.5
    act.set_excitation([0.7, 0.2])
    tau = act.apply().copy()
    np.testing.assert_array_equal(d.ctrl, tau)
    np.testing.assert_allclose(
        tau, joint_torques(np.array([0.4]), np.array([-1.5]), np.array([0.7, 0.2]),
                           PENDULUM.arrays())[1], rtol=1e-13, atol=1e-13)
    mujoco.mj_forward(m, d)
    assert d.qfrc_actuator[0] == pytest.approx(tau.sum())


@pytest.mark.parametrize("options", [MTGOptions(), MTGOptions(smooth_fv=True),
                                     MTGOptions(passive=True, smooth_fv=False)], ids=str)
def test_native_equals_numpy_with_activation_dynamics(options):
    """The compiled CasADi expression and numpy agree over a run (hat2d, 14 MTGs)."""
    from mtg_envs.assets_path import asset_path
    from mtg_envs.mtg import HAT2D

    runs = []
    for backend in ("numpy", "native"):
        m = mujoco.MjModel.from_xml_path(asset_path("hat2d_mtg.xml"))
        d = mujoco.MjData(m)
        act = MTGActuation(m, HAT2D, options, activation_dynamics=True, backend=backend)
        act.bind(d)
        assert act.backend == backend
        rng = np.random.default_rng(0)
        out = []
        for k in range(50):
            if k % 5 == 0:
                act.set_excitation(rng.uniform(0, 1, 14))
            d.qpos[:] = rng.uniform(-0.5, 0.5, m.nq)
            d.qvel[:] = rng.uniform(-3, 3, m.nv)
            out.append(np.concatenate([act.apply(), act.activation, act.last_activation]))
        runs.append(np.array(out))
    np.testing.assert_allclose(runs[1], runs[0], rtol=1e-12, atol=1e-10)


def test_activation_dynamics_state():
    m = model(GOOD)
    d = mujoco.MjData(m)
    act = MTGActuation(m, PENDULUM, activation_dynamics=True, backend="numpy")
    act.bind(d)
    act.set_excitation([1.0, 0.0])
    act.apply()
    np.testing.assert_array_equal(act.last_activation, [0.0, 0.0])  # used: the initial state
    h = m.opt.timestep
    np.testing.assert_allclose(act.activation, [h / PENDULUM.tau_act, 0.0])
    act.reset()
    np.testing.assert_array_equal(act.activation, 0.0)


@pytest.mark.parametrize("actuators, message", [
    ('<motor name="hinge_flexor" joint="hinge"/>', "no actuator 'hinge_extensor'"),
    (GOOD.replace('gear="1"/>', 'gear="2"/>', 1), "must be <motor"),
    (GOOD.replace('gear="1"/>', 'gear="1" ctrlrange="-1 1"/>', 1), "must be <motor"),
    (GOOD.replace("<motor", "<position", 1), "must be <motor"),
])
def test_bad_mjcf_is_explained(actuators, message):
    with pytest.raises(ValueError, match=message):
        MTGActuation(model(actuators), PENDULUM)


def test_missing_joint_is_explained():
    m = mujoco.MjModel.from_xml_string(BODY.replace('name="hinge"', 'name="knee"').format(
        GOOD.replace('joint="hinge"', 'joint="knee"')))
    with pytest.raises(ValueError, match="MTG joint 'hinge' is not in the model"):
        MTGActuation(m, PENDULUM)


def test_damping_option_sets_dof_damping_only_on_its_model():
    m1, m2 = model(GOOD), model(GOOD)
    MTGActuation(m1, PENDULUM, MTGOptions(damping=True))
    assert m1.dof_damping[0] == pytest.approx(PENDULUM["hinge"].damping)
    assert m2.dof_damping[0] == 0.0


def test_without_a_compiler_auto_falls_back_to_numpy(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))  # nothing cached
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    m = model(GOOD)
    d = mujoco.MjData(m)
    act = MTGActuation(m, PENDULUM)
    with pytest.warns(RuntimeWarning, match="using numpy"):
        act.bind(d)
    assert act.backend == "numpy"
    act.set_excitation([0.5, 0.5])
    assert np.all(np.isfinite(act.apply()))
    strict = MTGActuation(m, PENDULUM, backend="native")
    with pytest.raises(Exception):
        strict.bind(d)
