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
    import dataclasses

    with pytest.raises(ValueError, match="PredictionResult of a TD prediction, got 'MTG'"):
        predictive.predict(subject01_trial(), td_model, "TD", speed=1.2, mesh_intervals=16,
                           guess=dataclasses.replace(res, model="MTG"))
    _check_mtg_start_from(res)


def _check_mtg_start_from(td_result):
    """An MTG guess from a TD prediction: the TD states and controls, activation rates
    zero, and activations whose pulling MTGs give the TD torques (where not clipped)."""
    from mtg_envs.assets_path import asset_path
    from mtg_envs.data import subject01_trial
    from mtg_envs.mtg import HAT2D, MTGOptions, joint_torques
    from mtg_envs.ocp.tracking import TrackingData

    mtg_model = mujoco.MjModel.from_xml_path(asset_path("hat2d_mtg.xml"))
    data = TrackingData(subject01_trial().half_cycle("calcn_r"), mtg_model, HAT2D)
    opts = MTGOptions(smooth_fv=True)
    td = td_result.extra["solution"]
    nq, n_td = mtg_model.nv, td.u.shape[1]
    from types import SimpleNamespace

    from mtg_envs.ocp.tracking import mtg_guess_from_td

    x, u = mtg_guess_from_td(td, data, opts, nq, td.u.shape[1] + 14)
    start = SimpleNamespace(t=td.t, T=td.T, x=x, u=u)
    assert start.x.shape == (len(td.t), 2 * nq + 14) and start.T == td.T
    np.testing.assert_array_equal(start.x[:, :2 * nq], td.x)
    np.testing.assert_array_equal(start.u[:, :n_td], td.u)
    assert not start.u[:, n_td:].any()
    P, checked = HAT2D.arrays(), 0
    for i in range(len(td.t)):
        a = start.x[i, 2 * nq:]
        q, qd = td.x[i, data.hat_dofs], td.x[i, nq:][data.hat_dofs]
        tau_mtg = joint_torques(q, qd, a, P, opts)[1]
        want = td.u[i, nq:][data.hat_tau_cols]
        for j in range(7):  # the pulling MTG gives the torque (its antagonist at the floor)
            k = 2 * j + int(np.argmax(a[2 * j:2 * j + 2]))
            if 0.01 < a[k] < 1.0:
                assert tau_mtg[k] == pytest.approx(want[j], rel=1e-9, abs=1e-9)
                checked += 1
    assert checked > 3 * len(td.t)  # most joints are within the MTGs' capacity


def test_multi_start_keeps_the_lowest_cost_and_lists_every_start(tmp_path):
    import json

    from mtg_envs.jobs.predict_gait import run_predict_gait

    summary = run_predict_gait(str(tmp_path), "MTG", speed=1.2, mesh_intervals=16,
                               plot=False, starts=("tracking", "td"))
    with open(tmp_path / "results.json") as f:
        written = json.load(f)
    assert written == json.loads(json.dumps(summary))
    starts = {s["start"]: s for s in written["starts"]}
    assert list(starts) == ["tracking", "td"]
    assert starts["tracking"]["guess_s"] is None and starts["td"]["guess_s"] > 0
    ok = [s for s in starts.values() if s["success"]]
    assert ok, starts
    best = min(ok, key=lambda s: s["cost"])
    assert written["start"] == best["start"]
    assert written["mean_q_rmse_deg"] == pytest.approx(best["mean_q_rmse_deg"])
    assert written["iterations"] == best["iterations"]


def test_a_half_cycle_mirrored_into_a_symmetric_measured_cycle_compares_at_zero(td_model):
    """against_measured's mirror, heel-strike alignment and time normalisation agree: a
    measured cycle that is the prediction's own full cycle (mirrored, started at its right
    heel strike, a third into the half cycle) compares at zero."""
    from types import SimpleNamespace

    from mtg_envs.data import subject01_trial

    meas = predictive.measured_cycle(subject01_trial(), td_model)
    names, tx, n = list(meas.names), meas.tx, 31
    t_half = np.linspace(0.0, 0.6, n)
    rng = np.random.default_rng(0)
    q_half = np.cumsum(rng.normal(0, 0.01, (n, len(names))), axis=0)
    perm = predictive.mirror_map(names)
    q_half[-1] = q_half[0, perm]                      # the half cycle's symmetry
    q_half[:, tx] = 1.1 * t_half
    q_half[-1, tx] = 1.1 * 0.6
    grf_half = np.zeros((n, 2, 3))
    grf_half[:, 0, 2] = np.where((t_half > 0.2) & (t_half < 0.5), 700.0, 0.0)  # right stance
    grf_half[:, 1, 2] = np.where(t_half > 0.1, 0.0, 300.0)    # left push-off
    own = predictive.against_measured(meas, t_half, q_half, grf_half, ("calcn_r", "calcn_l"),
                                      1.1, 20.0, 700.0)
    # the same cycle as a "measurement": its own points, forces in OpenSim's axes
    from mtg_envs.models.osim_to_mjcf import R_WORLD
    loads = {b: SimpleNamespace(force=own["grf"][:, k] @ R_WORLD) for k, b in
             enumerate(("calcn_r", "calcn_l"))}
    synthetic = predictive.MeasuredCycle(tuple(names), tx, own["time"], own["q"], loads,
                                         1.1, 0.0)
    again = predictive.against_measured(synthetic, t_half, q_half, grf_half,
                                        ("calcn_r", "calcn_l"), 1.1, 20.0, 700.0)
    assert max(again["q_rmse_deg"].values()) < 1e-9
    assert again["pelvis_tilt_rmse_deg"] < 1e-9
    assert np.allclose(again["grf"], again["grf_measured"], atol=1e-9)
    assert own["grf"][0, 0, 2] == 700.0 and own["time"][0] == 0.0  # rotated to the strike
    # and the real measured cycle is not: the comparison can fail
    assert np.mean(list(own["q_rmse_deg"].values())) > 1.0
