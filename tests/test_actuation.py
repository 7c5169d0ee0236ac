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


def test_apply_writes_table_torques_to_ctrl():
    m = model(GOOD)
    d = mujoco.MjData(m)
    act = MTGActuation(m, PENDULUM)
    d.qpos[0], d.qvel[0] = 0.4, -1.5
    tau = act.apply(d, np.array([0.7, 0.2]))
    np.testing.assert_array_equal(d.ctrl, tau)
    np.testing.assert_array_equal(
        tau, joint_torques(np.array([0.4]), np.array([-1.5]), np.array([0.7, 0.2]),
                           PENDULUM.arrays())[1])
    mujoco.mj_forward(m, d)
    assert d.qfrc_actuator[0] == pytest.approx(tau.sum())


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
