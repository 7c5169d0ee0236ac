"""Other OpenSim models and trials: a 3D model reduced to the planar HAT, a PlanarJoint
root, a knee counted positive in flexion, another coordinate name, rounded inertias."""

import re
import xml.etree.ElementTree as ET

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import mtg_envs  # noqa: F401
from mtg_envs.data import GaitTrial, read_storage, write_storage
from mtg_envs.dynamics import compare_with_opensim, trial_inverse_dynamics
from mtg_envs.models import OsimFormatError, convert

HAT = ["pelvis_tx", "pelvis_ty", "pelvis_tilt", "hip_flexion_r", "knee_angle_r",
       "ankle_angle_r", "hip_flexion_l", "knee_angle_l", "ankle_angle_l", "lumbar_extension"]


@pytest.fixture(scope="module")
def planar2354(gait2354, tmp_path_factory):
    out = tmp_path_factory.mktemp("gait2354")
    convert(gait2354["subject01_simbody.osim"], str(out))
    trial = GaitTrial.from_files(gait2354["subject01_walk1_ik.mot"],
                                 gait2354["subject01_walk1_grf.mot"],
                                 gait2354["subject01_walk1_grf.xml"],
                                 gait2354["inverse_dynamics.sto"])
    return out, trial


def test_a_3d_model_is_reduced_to_the_planar_hat(planar2354):
    out, _ = planar2354
    m = mujoco.MjModel.from_xml_path(str(out / "hat2d_mtg.xml"))
    assert [m.joint(j).name for j in range(m.njnt)] == HAT
    text = (out / "hat2d_body.xml").read_text()
    locked = re.search(r"locked at 0: (.*)", text).group(1)
    for name in ("pelvis_list", "hip_adduction_r", "hip_rotation_l", "subtalar_angle_r",
                 "mtp_angle_l", "lumbar_bending", "pelvis_tz"):
        assert name in locked
    assert m.nu == 14 + 7 + 3 + 4 * 4  # MTGs, dampers, residuals, 4 contact spheres' actuators


def test_planar_id_of_the_3d_trial_is_close_to_opensims_3d_id(planar2354):
    """The locked out-of-plane motion and the fixed knee axis cost 1-2.5 N m (measured:
    hips 2.5 / 2.3, knees 2.3 / 2.0, ankles 2.1 / 1.2, lumbar 2.4 N m)."""
    out, trial = planar2354
    m = mujoco.MjModel.from_xml_path(str(out / "hat2d.xml"))
    err = compare_with_opensim(trial, m)
    for joint in HAT[3:]:
        assert err[joint] < 3.0, (joint, err[joint])


def test_the_3d_trial_drives_an_env_and_the_ocp(planar2354):
    from mtg_envs.ocp import track

    out, trial = planar2354
    env = gym.make("mtg_envs/GaitTrackMTG-v1", xml_file=str(out / "hat2d_mtg.xml"),
                   trial=trial, cyclic_reference=False)
    env.reset(seed=0)
    env.step(env.action_space.sample())
    assert env.unwrapped.ref.ground_speed > 0.9  # the same treadmill
    with pytest.raises(ValueError, match="within the coordinates"):
        trial.gait_cycle("calcn_r")  # 0.4-1.6 s holds one right heel strike only
    m = mujoco.MjModel.from_xml_path(str(out / "hat2d.xml"))
    res = track(trial.window(0.6, 1.0), m, "TD")
    assert res.success and res.mean_q_rmse_deg < 1.0 and res.mean_tau_rmse < 6.0


def _edit_osim(src, dst, edit):
    tree = ET.parse(src)
    edit(tree.getroot())
    tree.write(dst)


def _subject01_ik_edited(subject01, path, rename=None, negate=()):
    ik = read_storage(subject01["subject01_walk_IK.mot"])
    labels = [rename.get(n, n) if rename else n for n in ik.names]
    values = ik.values.copy()
    for k, n in enumerate(ik.names):
        if n in negate:
            values[:, k] = -values[:, k]
    write_storage(path, ik.time, values, labels, in_degrees=ik.in_degrees)
    return str(path)


def _subject01_trial(subject01, ik):
    return GaitTrial.from_files(ik, subject01["subject01_walk_grf.mot"],
                                subject01["subject01_walk_grf.xml"])


def test_a_planarjoint_root_converts_to_the_same_model(subject01, tmp_path):
    def to_planar(root):
        j = next(e for e in root.iter("CustomJoint") if e.get("name") == "ground_pelvis")
        j.tag = "PlanarJoint"
        j.remove(j.find("SpatialTransform"))

    _edit_osim(subject01["subject01.osim"], tmp_path / "planar.osim", to_planar)
    convert(str(tmp_path / "planar.osim"), str(tmp_path / "out"))
    a = mujoco.MjModel.from_xml_path(str(tmp_path / "out" / "hat2d.xml"))
    from mtg_envs.assets_path import asset_path

    b = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    assert [a.joint(j).name for j in range(a.njnt)] == [b.joint(j).name for j in range(b.njnt)]
    np.testing.assert_allclose(a.jnt_axis, b.jnt_axis, atol=1e-12)
    # every body below the pelvis in place (the CustomJoint's constant z offset of the
    # pelvis is gone with its SpatialTransform: the PlanarJoint has none)
    np.testing.assert_allclose(a.body_pos[2:], b.body_pos[2:], atol=1e-9)


def test_a_knee_positive_in_flexion_under_another_name_is_mapped(subject01, tmp_path):
    """A model whose right knee turns about -z and is called knee_flexion_r, with the IK
    in its own convention (positive in flexion), gives the same ID as subject01's."""
    def flip_knee(root):
        for j in root.iter("CustomJoint"):
            if j.get("name") == "knee_r":
                for c in j.iter("Coordinate"):
                    c.set("name", "knee_flexion_r")
                    lo, hi = (float(x) for x in c.find("range").text.split())
                    c.find("range").text = f"{-hi} {-lo}"
                for ta in j.iter("TransformAxis"):
                    if (ta.findtext("coordinates") or "").strip() == "knee_angle_r":
                        ta.find("coordinates").text = "knee_flexion_r"
                        if ta.get("name").startswith("rotation"):
                            ta.find("axis").text = "0 0 -1"
                        else:  # the coupling splines are functions of the old angle
                            for spline in ta.iter("SimmSpline"):  # inside a Multiplier
                                x, y = spline.find("x"), spline.find("y")
                                xs = [-float(v) for v in x.text.split()][::-1]
                                ys = [float(v) for v in y.text.split()][::-1]
                                x.text = " ".join(map(repr, xs))
                                y.text = " ".join(map(repr, ys))

    _edit_osim(subject01["subject01.osim"], tmp_path / "flipped.osim", flip_knee)
    convert(str(tmp_path / "flipped.osim"), str(tmp_path / "out"))
    flipped = mujoco.MjModel.from_xml_path(str(tmp_path / "out" / "hat2d.xml"))
    assert "knee_angle_r=knee_flexion_r:-1" in (tmp_path / "out" / "hat2d_body.xml").read_text()
    ik = _subject01_ik_edited(subject01, tmp_path / "ik.mot", {"knee_angle_r": "knee_flexion_r"},
                              negate={"knee_angle_r"})
    from mtg_envs.assets_path import asset_path

    ref = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    ours = trial_inverse_dynamics(_subject01_trial(subject01, ik), flipped)
    theirs = trial_inverse_dynamics(_subject01_trial(subject01, subject01["subject01_walk_IK.mot"]),
                                    ref)
    assert np.abs(ours - theirs).max() < 0.05  # the refitted knee axis differs by a hair


def test_a_lumbar_coordinate_of_another_name_gets_its_mtgs(subject01, tmp_path):
    def rename(root):
        for c in root.iter("Coordinate"):
            if c.get("name") == "lumbar_extension":
                c.set("name", "lumbar")
        for e in root.iter("coordinates"):
            if (e.text or "").strip() == "lumbar_extension":
                e.text = "lumbar"

    _edit_osim(subject01["subject01.osim"], tmp_path / "lumbar.osim", rename)
    convert(str(tmp_path / "lumbar.osim"), str(tmp_path / "out"))
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "out" / "hat2d_mtg.xml"))
    assert m.actuator("lumbar_extension_flexor").id >= 0
    ik = _subject01_ik_edited(subject01, tmp_path / "ik.mot", {"lumbar_extension": "lumbar"})
    env = gym.make("mtg_envs/GaitTrackMTG-v1", xml_file=str(tmp_path / "out" / "hat2d_mtg.xml"),
                   trial={"coordinates": ik, "grf": subject01["subject01_walk_grf.mot"],
                          "external_loads": subject01["subject01_walk_grf.xml"]})
    env.reset(seed=0)
    env.step(env.action_space.sample())


def test_inertias_rounded_in_the_osim_are_balanced_or_refused(subject01, tmp_path):
    def round_torso(scale):
        def edit(root):
            for b in root.iter("Body"):
                if b.get("name") == "torso":
                    xx, yy, zz, *rest = (float(v) for v in b.find("inertia").text.split())
                    b.find("inertia").text = " ".join(map(repr, (xx, yy, xx + yy + scale * zz,
                                                                 *rest)))
        return edit

    _edit_osim(subject01["subject01.osim"], tmp_path / "a.osim", round_torso(1e-4))
    convert(str(tmp_path / "a.osim"), str(tmp_path / "a"))
    assert "balanceinertia" in (tmp_path / "a" / "hat2d_body.xml").read_text()
    mujoco.MjModel.from_xml_path(str(tmp_path / "a" / "hat2d.xml"))
    _edit_osim(subject01["subject01.osim"], tmp_path / "b.osim", round_torso(1.0))
    with pytest.raises(OsimFormatError, match="violate A \\+ B >= C"):
        convert(str(tmp_path / "b.osim"), str(tmp_path / "b"))


def test_a_polynomial_function_is_read(tmp_path):
    from mtg_envs.models.osim import _function

    el = ET.fromstring("<PolynomialFunction><coefficients>2 0 1</coefficients>"
                       "</PolynomialFunction>")
    f = _function(el, "test")
    np.testing.assert_allclose(f(np.array([0.0, 1.0, 2.0])), [1.0, 3.0, 9.0])


def test_a_model_without_a_hat_coordinate_says_so(subject01, tmp_path):
    def weld_back(root):
        for j in list(root.iter("PinJoint")):
            if j.get("name") == "back":
                j.tag = "WeldJoint"
                for child in list(j):
                    if child.tag in ("coordinates", "SpatialTransform"):
                        j.remove(child)

    _edit_osim(subject01["subject01.osim"], tmp_path / "welded.osim", weld_back)
    with pytest.warns(UserWarning, match=r"no coordinate for \['lumbar_extension'\]"):
        convert(str(tmp_path / "welded.osim"), str(tmp_path / "out"))
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "out" / "hat2d_mtg.xml"))
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "lumbar_extension_flexor") < 0
