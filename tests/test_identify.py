"""MTG parameter identification (mtg_envs.mtg.identify): recovery of known parameters
from synthetic data, the least-change rule, ranges, errors; and subject01 held out."""

import dataclasses
import json

import numpy as np
import pytest

from mtg_envs.mtg import HAT2D, load_table
from mtg_envs.mtg.identify import (TorqueSamples, capacity, identify, load_ranges,
                                   shortfall)


def _with(table, joint, kind, **values):
    j = table[joint]
    m = dataclasses.replace(getattr(j, kind), **values)
    joints = tuple(dataclasses.replace(x, **{kind: m}) if x.joint == joint else x
                   for x in table.joints)
    return dataclasses.replace(table, joints=joints)


def _truth():
    """A 'subject' differing from Table 3 in several MTGs, every value in its range."""
    t = HAT2D
    for side in ("r", "l"):
        t = _with(t, f"knee_angle_{side}", "flexor", tau0=125.0, h=0.75, p=-0.33)
        t = _with(t, f"ankle_angle_{side}", "extensor", tau0=180.0, h=0.05, p=-0.10)
        t = _with(t, f"hip_flexion_{side}", "flexor", tau0=190.0, h=0.45)
    return _with(t, "lumbar_extension", "extensor", tau0=300.0, qdot_max=1.5)


def _sweep(table, n=40, seed=0, activation=1.0):
    """Dynamometry-like samples: for every joint, angles across each MTG's curve and
    velocities within +-60 % of its qdot_max; the first half of the frames flexing at
    ``activation`` of the flexor's capacity, the second half extending."""
    rng = np.random.default_rng(seed)
    names = table.joint_names
    theta, theta_dot = np.zeros((2 * n, len(names))), np.zeros((2 * n, len(names)))
    for k, jn in enumerate(names):
        for half, kind in ((slice(0, n), "flexor"), (slice(n, 2 * n), "extensor")):
            m = getattr(table[jn], kind)
            reach = 1.6 * np.sqrt(-m.p * m.k)  # 80 % of the half width of fA > 0
            theta[half, k] = m.h + rng.uniform(-reach, reach, n)
            theta_dot[half, k] = rng.uniform(-0.6, 0.6, n) * m.qdot_max
    probe = TorqueSamples(names, theta, theta_dot, np.zeros_like(theta))
    flex, ext = capacity(probe, table)
    tau = np.vstack([flex[:n], -ext[n:]]) * activation
    return TorqueSamples(names, theta, theta_dot, tau)


def _fitted(res, truth):
    out = {}
    for r in res.parameters:
        joint = next(j for j in truth.joint_names if j.startswith(r["group"]))
        out[(r["group"], r["kind"], r["name"])] = (
            r["fitted"], getattr(getattr(truth[joint], r["kind"]), r["name"]))
    return out


def test_maximal_efforts_recover_the_parameters_that_made_them():
    truth = _truth()
    res = identify(_sweep(truth), HAT2D, mode="maximal", a_max=1.0)
    assert res.success
    for key, (got, want) in _fitted(res, truth).items():
        # 1 % (qdot_max, seen through fV only: 3 %), h within 0.01 rad
        tol = 0.01 if key[2] == "h" else (0.03 if key[2] == "qdot_max" else 0.01) * abs(want)
        assert abs(got - want) <= tol, (key, got, want)


def test_maximal_efforts_with_noise_recover_within_stated_tolerances():
    truth = _truth()
    s = _sweep(truth, n=80, seed=1)
    noisy = dataclasses.replace(s, tau=s.tau * np.random.default_rng(2).normal(1, 0.03,
                                                                                s.tau.shape))
    res = identify(noisy, HAT2D, mode="maximal", a_max=1.0)
    for key, (got, want) in _fitted(res, truth).items():
        tol = 0.05 if key[2] == "h" else 0.06 * abs(want)  # 3 % noise: 6 %, 0.05 rad
        assert abs(got - want) <= tol, (key, got, want)


def test_torques_the_prior_can_produce_change_nothing():
    s = _sweep(HAT2D, activation=0.5)
    res = identify(s, HAT2D, a_max=0.9)
    assert res.success
    for r in res.parameters:
        assert r["fitted"] == pytest.approx(r["prior"], rel=1e-5, abs=1e-8), r
    assert all(v["frames_short"] == 0 for v in res.short_fitted.values())


def test_the_envelope_covers_a_stronger_subject_and_moves_only_the_short_mtgs():
    truth = _truth()
    a_max = 0.9
    s = _sweep(truth, activation=a_max)   # the subject working at a_max of its capacity
    before = shortfall(s, HAT2D, a_max)
    res = identify(s, HAT2D, a_max=a_max)
    assert res.success
    after = shortfall(s, res.table, a_max)
    assert max(v["frames_short"] for v in before.values()) > 0.3
    for j, v in after.items():  # every frame covered (up to IPOPT's tolerance)
        assert v["max_shortfall"] < 0.05, (j, v)
    changed = {(r["group"], r["kind"]) for r in res.parameters
               if abs(r["fitted"] - r["prior"]) > 1e-4 * max(1, abs(r["prior"]))}
    truth_changed = {("knee_angle", "flexor"), ("ankle_angle", "extensor"),
                     ("hip_flexion", "flexor"), ("lumbar_extension", "extensor")}
    assert changed <= truth_changed
    # where the subject is stronger, the fitted capacity matches it within 5 % over the
    # samples (the least change from a weaker prior meets the truth's envelope)
    fit_f, fit_e = capacity(s, res.table)
    tru_f, tru_e = capacity(s, truth)
    n = len(s) // 2
    for k, jn in enumerate(s.joint_names):
        for cap, ref, rows, kind in ((fit_f, tru_f, slice(0, n), "flexor"),
                                     (fit_e, tru_e, slice(n, None), "extensor")):
            if (jn.rsplit("_", 1)[0] if jn.endswith(("_r", "_l")) else jn, kind) in changed:
                assert np.all(cap[rows, k] >= 0.999 * ref[rows, k] - 0.05)
    for r in res.parameters:
        assert r["low"] <= r["fitted"] <= r["high"]


def test_fitted_tables_round_trip_and_sides_are_shared(tmp_path):
    res = identify(_sweep(_truth(), activation=0.9), HAT2D)
    t = res.table
    for kind in ("flexor", "extensor"):
        for j in ("hip_flexion", "knee_angle", "ankle_angle"):
            assert getattr(t[f"{j}_r"], kind) == getattr(t[f"{j}_l"], kind)
    from mtg_envs.mtg import save_table

    path = save_table(t, tmp_path / "fit.json", provenance={"parameters": res.parameters})
    assert load_table(str(path)) == t
    per_side = identify(_sweep(_truth(), activation=0.9), HAT2D, share_sides=False)
    assert {r["group"] for r in per_side.parameters} >= {"knee_angle_r", "knee_angle_l"}


def test_only_parameters_with_a_range_are_fitted_and_uncited_ranges_are_reported():
    res = identify(_sweep(_truth(), activation=0.9), HAT2D)
    names = {(r["group"], r["kind"], r["name"]) for r in res.parameters}
    assert ("lumbar_extension", "extensor", "qdot_max") in names
    assert ("knee_angle", "flexor", "qdot_max") not in names  # no range: Table 3 kept
    assert all(r["source"] for r in res.parameters)
    assert any("not cited" in n for n in res.notes)
    only_tau0 = identify(_sweep(_truth(), activation=0.9), HAT2D, free=("tau0",))
    assert {r["name"] for r in only_tau0.parameters} == {"tau0"}


def test_bad_input_is_refused_with_a_reason(tmp_path):
    s = _sweep(HAT2D, n=5)
    with pytest.raises(ValueError, match="mode"):
        identify(s, mode="least-squares")
    with pytest.raises(ValueError, match="a_max"):
        identify(s, a_max=1.5)
    with pytest.raises(ValueError, match="unknown parameter"):
        identify(s, free=("tau0", "l0"))
    with pytest.raises(ValueError, match="non-finite"):
        TorqueSamples(s.joint_names, s.theta * np.nan, s.theta_dot, s.tau)
    with pytest.raises(ValueError, match="shape"):
        TorqueSamples(s.joint_names, s.theta[:, :3], s.theta_dot, s.tau)
    with pytest.raises(FileNotFoundError, match="bundled"):
        load_ranges("no-such-ranges")
    bad = tmp_path / "r.json"
    bad.write_text(json.dumps({"spread": {}, "ranges": {"*": {"*": {"p": {"low": 0,
                                                                          "high": -1}}}}}))
    with pytest.raises(ValueError, match="low must be < high"):
        load_ranges(str(bad))
    nothing = tmp_path / "n.json"
    nothing.write_text(json.dumps({"spread": {n: {"relative": 0.2} for n in
                                              ("tau0", "h", "p", "qdot_max")}, "ranges": {}}))
    with pytest.raises(ValueError, match="nothing to fit"):
        identify(s, ranges=str(nothing))


def test_a_ranges_file_with_a_base_adds_and_replaces_entries(tmp_path):
    base = load_ranges("hat2d")
    fast = load_ranges("hat2d-fast")
    assert set(base.bounds) < set(fast.bounds) and fast.spread == base.spread
    assert fast.bound("ankle_angle", "extensor", "qdot_max").high == pytest.approx(16.0)
    assert base.bound("ankle_angle", "extensor", "qdot_max") is None
    for key, b in base.bounds.items():  # hat2d's own ranges kept
        assert fast.bounds[key] == b
    child = tmp_path / "child.json"
    child.write_text(json.dumps({"base": "hat2d", "spread": {"h": {"absolute": 0.3}},
                                 "ranges": {"knee_angle": {"flexor": {"tau0": {
                                     "low": 60.0, "high": 200.0}}}}}))
    r = load_ranges(str(child))
    assert r.bound("knee_angle", "flexor", "tau0").high == 200.0  # replaced
    assert r.bound("knee_angle", "extensor", "tau0") == base.bound("knee_angle", "extensor",
                                                                    "tau0")
    assert r.sd("h", 1.0) == 0.3 and r.sd("tau0", 100.0) == base.sd("tau0", 100.0)
    loop = tmp_path / "loop.json"
    loop.write_text(json.dumps({"base": str(loop)}))
    with pytest.raises(ValueError, match="cycle"):
        load_ranges(str(loop))
    orphan = tmp_path / "orphan.json"
    orphan.write_text(json.dumps({"base": "no-such-ranges"}))
    with pytest.raises(ValueError, match="no-such-ranges"):
        load_ranges(str(orphan))


def test_body_size_scaling_follows_dynamic_similarity():
    """Hof (1996): moments scale with m g l, angular velocities with sqrt(g / l); angles
    and the damping's normalised factor are kept, so eq. 7's damping scales with
    tau0 / qdot_max; a subject scaled to itself is unchanged."""
    from mtg_envs.mtg.scaling import BodySize, scale_to_body

    a, b = BodySize(72.6, 0.88), BodySize(60.0, 0.95)
    s = scale_to_body(HAT2D, a, b)
    torque, speed = (60.0 * 0.95) / (72.6 * 0.88), np.sqrt(0.88 / 0.95)
    for j0, j1 in zip(HAT2D.joints, s.joints):
        for kind in ("flexor", "extensor"):
            m0, m1 = getattr(j0, kind), getattr(j1, kind)
            assert m1.tau0 == pytest.approx(m0.tau0 * torque)
            assert m1.qdot_max == pytest.approx(m0.qdot_max * speed)
            assert (m1.h, m1.p, m1.k, m1.l0) == (m0.h, m0.p, m0.k, m0.l0)
        assert j1.damping == pytest.approx(j0.damping * torque / speed)
    assert "Hof 1996" in s.source and s.tau_act == HAT2D.tau_act
    same = scale_to_body(HAT2D, a, a)
    assert same.joints == HAT2D.joints
    with pytest.raises(ValueError, match="mass"):
        BodySize(0.0, 0.9)
    with pytest.raises(ValueError, match="leg_length"):
        BodySize(70.0, float("nan"))
    import mujoco

    from mtg_envs.assets_path import asset_path

    hat = BodySize.of_model(mujoco.MjModel.from_xml_path(asset_path("hat2d.xml")))
    assert hat.mass == pytest.approx(72.6, abs=1e-6)  # subject01's scaled model
    assert 0.85 < hat.leg_length < 0.9  # femur 0.45 + tibia 0.43 m
    with pytest.raises(ValueError, match="leg length"):
        BodySize.of_model(mujoco.MjModel.from_xml_path(asset_path("pendulum.xml")))


def test_subject01_parameters_fitted_outside_the_cycle_track_it(subject01):
    """Held out in time: identified on the frames outside the first right gait cycle,
    tested by MTG tracking (cost B) of that cycle, against Table 3's 3.90 deg / 5.37 N m."""
    import mujoco

    from mtg_envs.assets_path import asset_path
    from mtg_envs.data import subject01_trial
    from mtg_envs.jobs.fit_mtg import split_samples, trial_samples
    from mtg_envs.ocp import track

    model = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    trial = subject01_trial()
    cycle = trial.gait_cycle("calcn_r")
    samples = trial_samples(trial, model)
    part, held_joints, _ = split_samples(samples, (cycle.time[0], cycle.time[-1]),
                                         "outside-cycle")
    assert len(part) + len(cycle.time) == len(samples)
    res = identify(part)
    assert res.success and all(r["low"] <= r["fitted"] <= r["high"] for r in res.parameters)
    window = samples.select((samples.time >= cycle.time[0]) & (samples.time <= cycle.time[-1]))
    short = shortfall(window, res.table)
    for j in held_joints:
        if not j.startswith("lumbar"):
            assert short[j]["frames_short"] <= 0.02, (j, short[j])
    r = track(cycle, model, "MTG", cost="B", mtg_params=res.table, max_iter=3000)
    assert r.success
    assert r.mean_q_rmse_deg <= 1.5 and r.mean_tau_rmse <= 3.5, r.summary()
