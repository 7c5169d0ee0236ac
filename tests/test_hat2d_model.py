"""The planar HAT model: converter output, body parameters, RNEA, and OpenSim's ID."""

import mujoco
import numpy as np
import pytest

from mtg_envs.actuation import MTGActuation
from mtg_envs.assets_path import asset_path
from mtg_envs.dynamics import compare_with_opensim, inverse_dynamics
from mtg_envs.models import OsimFormatError, convert, read_osim
from mtg_envs.mtg import HAT2D

COORDS = ("pelvis_tx", "pelvis_ty", "pelvis_tilt", "hip_flexion_r", "knee_angle_r",
          "ankle_angle_r", "hip_flexion_l", "knee_angle_l", "ankle_angle_l", "lumbar_extension")


def load(name="hat2d.xml"):
    return mujoco.MjModel.from_xml_path(asset_path(name))


def test_assets_are_the_converters_output(subject01, tmp_path):
    for path in convert(subject01["subject01.osim"], tmp_path):
        name = path.rsplit("/", 1)[-1]
        assert open(path).read() == open(asset_path(name)).read(), \
            f"assets/{name} differs from `mtg-envs convert-osim` output: regenerate it"


def test_body_parameters_match_osim(subject01):
    osim = read_osim(subject01["subject01.osim"])
    m = load()
    assert tuple(m.joint(i).name for i in range(m.njnt)) == COORDS
    for name, body in osim.bodies.items():
        b = m.body(name)
        assert b.mass[0] == pytest.approx(body.mass)
        np.testing.assert_allclose(np.sort(m.body_inertia[b.id]), np.sort(body.inertia[:3]))
    ranges = {c.name: c.range for j in osim.joints for c in j.coordinates}
    for c in COORDS:
        if c in ("pelvis_tx", "pelvis_ty"):  # translations unlimited (not clamped in OpenSim)
            assert not m.jnt_limited[m.joint(c).id]
        else:
            assert m.jnt_limited[m.joint(c).id]
            np.testing.assert_allclose(m.joint(c).range, ranges[c])
    assert m.body_mass.sum() == pytest.approx(sum(b.mass for b in osim.bodies.values()))


def test_signs_follow_opensim():
    """Positive hip_flexion lifts the knee forward; negative knee_angle flexes the knee."""
    m = load()
    d = mujoco.MjData(m)
    d.qpos[m.joint("pelvis_ty").qposadr] = 1.0
    mujoco.mj_kinematics(m, d)
    knee0 = d.body("tibia_r").xpos.copy()
    ankle0 = d.body("talus_r").xpos.copy()
    d.qpos[m.joint("hip_flexion_r").qposadr] = 0.5
    mujoco.mj_kinematics(m, d)
    assert d.body("tibia_r").xpos[0] > knee0[0] + 0.1  # forward (+x)
    d.qpos[m.joint("hip_flexion_r").qposadr] = 0.0
    d.qpos[m.joint("knee_angle_r").qposadr] = -1.0
    mujoco.mj_kinematics(m, d)
    assert d.body("talus_r").xpos[0] < ankle0[0] - 0.2  # shank swings backwards
    assert m.opt.gravity[2] == pytest.approx(-9.80665)


@pytest.mark.parametrize("xml, bodies", [("hat2d.xml", ("calcn_r", "calcn_l")),
                                         ("pendulum.xml", ("pendulum",))])
def test_rnea_equals_mj_inverse(xml, bodies):
    m = load(xml)
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    d = mujoco.MjData(m)
    fun = inverse_dynamics(m, bodies)
    rng = np.random.default_rng(0)
    nb = len(bodies)
    for _ in range(200):
        q, qd, qdd = (rng.uniform(-s, s, m.nv) for s in (1.0, 3.0, 20.0))
        F, P, T = rng.normal(0, 300, (3, nb)), rng.normal(0, 1, (3, nb)), rng.normal(0, 20, (3, nb))
        d.qpos[:], d.qvel[:], d.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(m, d)
        # MuJoCo's qfrc_inverse leaves out applied external forces: subtract J^T f ourselves
        ext = np.zeros(m.nv)
        for k, b in enumerate(bodies):
            mujoco.mj_applyFT(m, d, F[:, k], T[:, k], P[:, k], m.body(b).id, ext)
        got = np.asarray(fun(q, qd, qdd, F, P, T)).ravel()
        np.testing.assert_allclose(got, d.qfrc_inverse - ext, rtol=0, atol=1e-9)


def test_inverse_dynamics_reproduces_opensim(subject01):
    from mtg_envs.data import subject01_trial

    errors = compare_with_opensim(subject01_trial().gait_cycle("calcn_r"), load())
    for joint in COORDS[3:]:
        assert errors[joint] < 2.0, (joint, errors[joint])
    assert errors["lumbar_extension"] < 0.5
    assert errors["ankle_angle_r"] < 0.5 and errors["ankle_angle_l"] < 0.5


def test_mtg_model_binds_table3():
    m = load("hat2d_mtg.xml")
    act = MTGActuation(m, HAT2D)
    assert act.n == 14
    d = mujoco.MjData(m)
    act.bind(d)
    act.set_excitation(np.full(14, 0.3))
    tau = act.apply()
    assert np.all(np.isfinite(tau)) and np.any(tau != 0)
    assert m.actuator("pelvis_tilt_residual").ctrlrange[1] > 0


def test_unsupported_joint_is_explained(subject01, tmp_path):
    text = open(subject01["subject01.osim"]).read()
    i = text.index('<PinJoint name="back">')
    j = text.index("</PinJoint>", i)
    bad = tmp_path / "bad.osim"
    bad.write_text(text[:i] + '<BallJoint name="back">' + text[i + 22:j] + "</BallJoint>"
                   + text[j + 11:])
    with pytest.raises(OsimFormatError, match="unsupported joint type BallJoint"):
        convert(bad, tmp_path / "out")
    broken = tmp_path / "broken.osim"
    broken.write_text(text[:1000])
    with pytest.raises(OsimFormatError, match="not valid XML"):
        convert(broken, tmp_path / "out")


def _osim_variant(subject01, tmp_path, pattern, replacement):
    import re

    text = open(subject01["subject01.osim"]).read()
    changed = re.sub(pattern, replacement, text, count=1, flags=re.S)
    assert changed != text, pattern
    path = tmp_path / "variant.osim"
    path.write_text(changed)
    return path


_FEMUR_MASS = r'(<Body name="femur_r">.*?<mass>)[^<]*(</mass>)'
_KNEE = r'(<CustomJoint name="knee_r">.*?)'


@pytest.mark.parametrize("pattern, replacement, message", [
    (_FEMUR_MASS, r"\g<1>abc\2", "femur_r'> <mass>: expected numbers, got 'abc'"),
    (r'(<Body name="femur_r">.*?)<mass>[^<]*</mass>', r"\1", "femur_r'>: no <mass>"),
    (_FEMUR_MASS, r"\g<1>inf\2", "expected finite numbers, got 'inf'"),
    (_FEMUR_MASS, r"\g<1>1e300\2", r"1e\+300 kg is not a body's mass"),
    (_FEMUR_MASS, r"\g<1>0\2", "0 kg is not a body's mass"),
    (_FEMUR_MASS, r"\g<1>-3\2", "-3 kg is not a body's mass"),
    (r'(<Coordinate name="knee_angle_r">.*?<range>)[^<]*(</range>)', r"\1nan nan\2",
     "knee_r'>: expected finite numbers, got 'nan nan'"),
    (r"(<gravity>)[^<]*(</gravity>)", r"\1nan nan nan\2", "<gravity>: expected finite"),
    (r"(<gravity>)[^<]*(</gravity>)", r"\g<1>0 -981 0\2", r"\|g\| = 981 m/s\^2 is not"),
    (_KNEE + r"<coordinates>knee_angle_r</coordinates>", r"\1<coordinates>nope</coordinates>",
     r"names the coordinate\(s\) \['nope'\], which the joint does not declare"),
    # a loop (used to end in a RecursionError or to drop the bodies, 33 kg of torso)
    (r'(name="hip_r">.*?<socket_parent>)/bodyset/pelvis', r"\1/bodyset/tibia_r",
     "the joints form a loop at body 'femur_r'"),
    (r'(name="back">.*?<socket_parent>)/bodyset/pelvis', r"\1/bodyset/torso",
     "the joints form a loop at body 'torso'"),
])
def test_a_malformed_osim_is_refused_before_converting(subject01, tmp_path, pattern,
                                                        replacement, message):
    """NaN, inf, absurd or missing values, and axes of unknown coordinates, used to convert
    into NaN MJCF or to end in a Python traceback."""
    path = _osim_variant(subject01, tmp_path, pattern, replacement)
    with pytest.raises(OsimFormatError, match=message):
        convert(path, tmp_path / "out")
    from mtg_envs.cli import main

    assert main(["convert-osim", str(path), "--out", str(tmp_path / "cli")]) == 2
