"""Predictive walking (mtg_envs.ocp.predictive): the request checks, the mirror, and a
coarse solve that keeps its symmetry, speed and dynamics."""

import mujoco
import numpy as np
import pytest

from mtg_envs.ocp import predictive

pytestmark = pytest.mark.usefixtures("subject01")


@pytest.fixture(scope="module")
def td_model():
    from mtg_envs.assets_path import asset_path

    return mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))


def test_mirror_map_exchanges_sides_only():
    names = ["pelvis_tx", "hip_flexion_r", "knee_angle_r", "hip_flexion_l", "knee_angle_l",
             "lumbar_extension", "ankle_angle_r"]
    m = predictive.mirror_map(names)
    assert [names[k] for k in m] == ["pelvis_tx", "hip_flexion_l", "knee_angle_l",
                                     "hip_flexion_r", "knee_angle_r", "lumbar_extension",
                                     "ankle_angle_r"]  # no ankle_angle_l: stays


@pytest.mark.parametrize("kwargs, message", [
    ({"duration_bounds": (0.7, 0.5)}, "contradict each other"),
    ({"duration_bounds": (0.0, 0.5)}, "duration_bounds[0]"),
    ({"speed": 5.0}, "beyond walking"),
    ({"speed": -1.0}, "speed"),
    ({"mesh_intervals": 0}, "mesh_intervals"),
    ({"kind": "Hill"}, "kind"),
])
def test_infeasible_requests_are_refused_before_solving(td_model, kwargs, message):
    args = {"kind": "TD", "speed": 1.2, "duration_bounds": (0.4, 0.7), "mesh_intervals": 50,
            "scheme": "trapezoidal", **kwargs}
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace("]", r"\]")):
        predictive.check_request(td_model, **args)


def test_a_model_without_contact_spheres_is_refused():
    m = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><joint/><geom size='.1'/></body></worldbody></mujoco>")
    with pytest.raises(ValueError, match="needs foot contact spheres"):
        predictive.check_request(m, "TD", 1.2, (0.4, 0.7), 50, "trapezoidal")


def test_rotation_to_the_heel_strike_keeps_the_cycle_periodic():
    t = np.linspace(0, 1, 11)
    q = np.column_stack([0.5 * t, np.sin(2 * np.pi * t)])
    fz = np.where((t > 0.25) & (t < 0.85), 500.0, 0.0)
    grf = np.zeros((11, 1, 3))
    grf[:, 0, 2] = fz
    t2, q2, g2 = predictive._from_heel_strike(t, q, grf, tx=0, advance=0.5, threshold=20.0)
    assert t2[0] == 0 and t2[-1] == pytest.approx(1.0) and np.all(np.diff(t2) > 0)
    assert g2[0, 0, 2] == 500.0 and g2[-1, 0, 2] == 500.0          # starts at the strike
    assert q2[0, 1] == pytest.approx(np.sin(2 * np.pi * 0.3))     # the same motion, shifted
    assert q2[-1, 0] - q2[0, 0] == pytest.approx(0.5)              # still travels 0.5 m
    assert np.all(np.diff(q2[:, 0]) > 0)                           # no jump at the join


def test_coarse_td_prediction_is_symmetric_at_speed_and_obeys_the_dynamics(td_model):
    from mtg_envs.data import subject01_trial

    res = predictive.predict(subject01_trial(), td_model, "TD", speed=1.2,
                             mesh_intervals=16)
    assert res.success, res.status
    sol = res.extra["solution"]
    nq = td_model.nv
    names = res.coordinate_names
    tx = names.index("pelvis_tx")
    perm = predictive.mirror_map(list(names))
    x0, xT = sol.x[0], sol.x[-1]
    expect = x0[perm + [nq + k for k in perm]]
    expect[tx] += 1.2 * sol.T
    np.testing.assert_allclose(xT, expect, atol=1e-5)
    assert 0.4 <= sol.T <= 0.7
    assert res.stride_length_m == pytest.approx(2 * 1.2 * sol.T)
    assert np.abs(sol.extra["path_residual"]).max() < 1e-4   # residuals zero, tau = ID
    # the full cycle is the half and its mirror: periodic up to the travel
    np.testing.assert_allclose(res.q[-1, [i for i in range(nq) if i != tx]],
                               res.q[0, [i for i in range(nq) if i != tx]], atol=1e-5)
    assert set(res.summary()) >= {"model", "success", "mean_q_rmse_deg", "solve_s",
                                  "iterations", "stride_duration_s"}
    # the right foot carries load at the cycle's start (it was rotated to the heel strike)
    assert res.grf[0, 0, 2] > 20.0 or res.grf[1, 0, 2] > 20.0
    # restarted from its own optimum on the same mesh, it stays there (no tracking run)
    again = predictive.predict(subject01_trial(), td_model, "TD", speed=1.2,
                               mesh_intervals=16, guess=res)
    assert again.success
    assert again.extra["cost"] == pytest.approx(res.extra["cost"], rel=1e-6)
    with pytest.raises(ValueError, match="PredictionResult of a MTG prediction"):
        predictive.predict(subject01_trial(), td_model, "MTG", speed=1.2,
                           mesh_intervals=16, guess=res)
