"""The smooth contact law, and the simulator and the optimiser applying the same one.

* the law against Serrancoli et al. (2019)'s equations (as Simbody's
  SmoothSphereHalfSpaceForce writes them), evaluated here term by term with ``math``;
* numpy and CasADi give the same forces (one implementation, two backends);
* the env (MuJoCo, site actuators) and the CasADi dynamics (the RNEA with the contact
  function's loads) give the same contact forces and the same accelerations at the
  same states, to 1e-6 relative (measured: 1e-14);
* the stiff contact converges at the env's 2 ms step by `mtg-envs convergence`'s
  contact-and-gravity criteria (measured, seeds 0-2: worst joint 0.28-0.31 rad/s at
  2 ms, 0.13 / 0.057 at 1 / 0.5 ms, peaks <= 1.18x; MuJoCo's contact 0.38-0.76 rad/s).
"""

import math

import casadi as ca
import gymnasium as gym
import mujoco
import numpy as np
import pytest

import mtg_envs  # noqa: F401
from mtg_envs.assets_path import asset_path
from mtg_envs.contact import ContactParameters, read_spheres, sphere_force
from mtg_envs.contact.spheres import contact_function
from mtg_envs.dynamics import inverse_dynamics
from mtg_envs.analysis.convergence import GAIT_NO_TERMINATION, timestep_convergence

P = ContactParameters()


def _serrancoli(delta, v_in, v_t, R, p=P):
    """Normal and friction force, written out from the paper's equations."""
    k = 0.5 * p.stiffness ** (2 / 3)
    fh = (4 / 3) * k * math.sqrt(R * k) * math.sqrt(delta ** 2 + p.constant_contact_force) ** 1.5
    fh *= 0.5 + 0.5 * math.tanh(p.hertz_smoothing * delta)
    fn = fh * (1 + 1.5 * p.dissipation * v_in)
    fn *= 0.5 + 0.5 * math.tanh(p.hunt_crossley_smoothing * (v_in + 2 / (3 * p.dissipation)))
    vs = math.sqrt(v_t ** 2 + p.constant_contact_force)
    vr = vs / p.transition_velocity
    ff = fn * (min(vr, 1) * (p.dynamic_friction + 2 * (p.static_friction - p.dynamic_friction)
                             / (1 + vr ** 2)) + p.viscous_friction * vs)
    return -ff * v_t / vs, fn


@pytest.mark.parametrize("p", [P, ContactParameters(static_friction=1.0, dynamic_friction=0.6)])
def test_law_matches_the_published_equations(p):
    rng = np.random.default_rng(0)
    for _ in range(200):
        R = rng.uniform(0.01, 0.05)
        h, vx, vz = R + rng.uniform(-0.03, 0.01), rng.uniform(-1, 1), rng.uniform(-0.5, 0.5)
        fx, fz = sphere_force(np.array(h), np.array(vx), np.array(vz), R, p)
        ex, ez = _serrancoli(R - h, -vz, vx, R, p)
        assert fz == pytest.approx(ez, rel=1e-12, abs=1e-12)
        assert fx == pytest.approx(ex, rel=1e-12, abs=1e-12)


def test_law_behaves_physically():
    R = 0.03
    up = sphere_force(np.array(R + 0.05), np.array(0.0), np.array(0.0), R, P)[1]
    assert abs(up) < 1e-6                                   # off the floor: no force
    deltas = np.linspace(0.001, 0.02, 20)
    fz = sphere_force(R - deltas, np.zeros(20), np.zeros(20), R, P)[1]
    assert np.all(np.diff(fz) > 0)                          # stiffer with indentation
    # about body weight on one sphere at about a centimetre (72 kg subject01: 712 N)
    assert 300 < float(sphere_force(np.array(R - 0.012), np.array(0.0), np.array(0.0), R, P)[1]) < 800
    fz_fast_out = sphere_force(np.array(R - 0.01), np.array(0.0), np.array(1.0), R, P)[1]
    assert 0 <= fz_fast_out < 1.0                            # leaving fast: no pull, no push
    fx, fz = sphere_force(np.array(R - 0.01), np.array(2.0), np.array(0.0), R, P)
    assert fx < 0 and abs(fx) == pytest.approx(fz * (0.8 + 0.5 * 2.0), rel=1e-3)  # sliding


def test_numpy_and_casadi_give_the_same_forces():
    h, vx, vz = ca.SX.sym("h"), ca.SX.sym("vx"), ca.SX.sym("vz")
    f = ca.Function("f", [h, vx, vz], list(sphere_force(h, vx, vz, 0.03, P)))
    rng = np.random.default_rng(1)
    for _ in range(50):
        x = (0.03 + rng.uniform(-0.02, 0.01), rng.uniform(-1, 1), rng.uniform(-0.5, 0.5))
        num = sphere_force(*map(np.array, x), 0.03, P)
        sym = [float(v) for v in f(*x)]
        np.testing.assert_allclose(num, sym, rtol=1e-12, atol=1e-9)


def _random_states(model, rng, n):
    for _ in range(n):
        q = np.zeros(model.nv)
        q[1] = rng.uniform(0.9, 0.95)
        q[2:] = rng.uniform(-0.3, 0.3, model.nv - 2)
        for j in ("knee_angle_r", "knee_angle_l"):
            q[model.joint(j).qposadr[0]] = rng.uniform(-0.6, 0.0)
        yield q, rng.uniform(-0.5, 0.5, model.nv)


def test_a_fresh_build_of_the_compiled_contact_passes_its_check(tmp_path, monkeypatch):
    """The contact function has matrix outputs (3 x spheres): the build check once raveled
    CasADi's answer row-major against the C library's column-major buffers, refused every
    fresh build and left the envs on CasADi's VM (the warning only; same values, slower)."""
    from mtg_envs.contact.actuation import ContactActuation

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    m = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    native, vm = ContactActuation(m, backend="native"), ContactActuation(m, backend="casadi")
    d_native, d_vm = mujoco.MjData(m), mujoco.MjData(m)
    native.bind(d_native)  # raised NativeUnavailable ("computes other values") before
    vm.bind(d_vm)
    assert native.backend == "native" and list(tmp_path.rglob("smooth_contact_*.so"))
    rng = np.random.default_rng(1)
    for q, v in _random_states(m, rng, 20):
        for d, act in ((d_native, native), (d_vm, vm)):
            d.qpos[:], d.qvel[:] = q, v
            act.apply()
        np.testing.assert_allclose(native.force, vm.force, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(native.point, vm.point, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(d_native.ctrl, d_vm.ctrl, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize("env_id, backend", [("mtg_envs/GaitTrackTorque-v1", "python"),
                                             ("mtg_envs/GaitTrackMTG-v1", "python"),
                                             ("mtg_envs/GaitTrackTorque-v1", "plugin")])
def test_env_and_casadi_dynamics_agree_on_contact_forces_and_accelerations(subject01, env_id,
                                                                            backend):
    """The env's smooth contact, applied from Python or by the mtg_envs.contact plugin
    inside mj_step, gives the CasADi dynamics' forces and accelerations."""
    env = gym.make(env_id, contact="smooth", contact_backend=backend).unwrapped
    assert env.contact_backend == backend
    m, d = env.model, env.data
    sph = read_spheres(m)
    fun = contact_function(m, sph)
    ID = inverse_dynamics(m, sph.body_names)
    rng = np.random.default_rng(0)
    loaded = 0
    for q, v in _random_states(m, rng, 100):
        d.qpos[:], d.qvel[:] = q, v
        d.ctrl[:] = 0
        if backend == "python":
            env.contact.apply()
        mujoco.mj_forward(m, d)
        assert d.ncon == 0 and d.nefc == 0  # only the smooth contact touches the floor
        F, Pt, _ = (np.asarray(x) for x in fun(q, v))
        if backend == "python":
            np.testing.assert_allclose(env.contact.force, F.T, rtol=1e-12, atol=1e-9)
        loaded += int((F[2] > 10).sum())
        # MuJoCo's generalised contact forces are J^T F at the same points
        jac, JtF = np.zeros((3, m.nv)), np.zeros(m.nv)
        for k in range(sph.n):
            mujoco.mj_jac(m, d, jac, None, Pt[:, k], sph.body_ids[k])
            JtF += jac.T @ F[:, k]
        scale = max(1.0, np.abs(JtF).max())
        assert np.abs(d.qfrc_actuator - JtF).max() / scale < 1e-6
        # and the RNEA at MuJoCo's accelerations with those loads needs no joint torque
        tau = np.asarray(ID(q, v, d.qacc, F, Pt, np.zeros_like(F))).ravel()
        assert np.abs(tau).max() / max(scale, np.abs(d.qfrc_bias).max()) < 1e-6
    assert loaded > 50  # the states did press the spheres into the floor
    env.close()


def test_the_mjcf_declares_spheres_sites_and_parameters():
    m = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    sph = read_spheres(m)
    # MuJoCo's contact geoms keep their placement (contact="mujoco" is the -v0 dynamics)
    np.testing.assert_allclose(m.geom_pos[m.geom("heel_r").id], [0.02, -0.015, 0])
    np.testing.assert_allclose(sph.centres[0], [0.02, -0.027, 0])
    assert sph.names == ("heel_r", "toe_r", "heel_l", "toe_l")
    assert sph.params == ContactParameters()  # Moco's 2D walking values, from the MJCF
    np.testing.assert_allclose(sph.radii, [0.03, 0.02, 0.03, 0.02])


@pytest.mark.parametrize("edit, message", [
    (lambda s: s.replace('<site name="heel_r" type="sphere"', '<site name="heel_r" type="box"'),
     "needs a <site"),
    (lambda s: s.replace('name="smooth_contact_dissipation" data="2"',
                         'name="smooth_contact_dissipation" data="-2"'), "dissipation"),
    (lambda s: s.replace('data="heel_r toe_r heel_l toe_l"', 'data="heel_r toe_x"'), "toe_x"),
])
def test_bad_contact_declarations_are_named(tmp_path, edit, message):
    import shutil

    for f in ("hat2d.xml", "hat2d_body.xml"):
        shutil.copy(asset_path(f), tmp_path / f)
    body = tmp_path / "hat2d_body.xml"
    body.write_text(edit(body.read_text()))
    m = mujoco.MjModel.from_xml_path(str(tmp_path / "hat2d.xml"))
    with pytest.raises(ValueError, match=message):
        read_spheres(m)


def test_rnea_sums_several_loads_on_one_body():
    m = mujoco.MjModel.from_xml_path(asset_path("hat2d.xml"))
    both = inverse_dynamics(m, ("calcn_r", "calcn_r"))
    one = inverse_dynamics(m, ("calcn_r",))
    rng = np.random.default_rng(2)
    q, v, a = (rng.uniform(-0.3, 0.3, m.nv) for _ in range(3))
    F1, F2 = rng.normal(0, 100, (3, 1)), rng.normal(0, 100, (3, 1))
    Pp = rng.normal(0, 0.5, (3, 1))
    zero = np.zeros((3, 1))
    sep = both(q, v, a, np.hstack([F1, F2]), np.hstack([Pp, Pp]), np.hstack([zero, zero]))
    np.testing.assert_allclose(np.asarray(sep), np.asarray(one(q, v, a, F1 + F2, Pp, zero)),
                               atol=1e-9)


def test_smooth_contact_converges_at_the_default_timestep(subject01):
    result = timestep_convergence("mtg_envs/GaitTrackMTG-v1", timesteps=(0.002, 0.0005),
                                  contact=True, env_kwargs={**GAIT_NO_TERMINATION,
                                                            "contact": "smooth"})
    coarse, fine = result.runs
    table = "\n".join(result.table())
    # the contact-and-gravity criteria of tests/test_timestep_convergence.py (1.0 rad/s,
    # 1.4x), tightened: measured 0.28 rad/s / 1.18x, first order (0.057 at 0.5 ms)
    assert result.rms_error(coarse).max() < 0.5, table
    assert result.peak_ratio(coarse).max() < 1.3, table
    assert result.rms_error(fine).max() < result.rms_error(coarse).max() / 2.5, table


@pytest.mark.parametrize("backend", ["python", "plugin"])
def test_the_contact_tracking_optimum_obeys_the_envs_dynamics(subject01, backend):
    """The OCP with grf='contact' and the env with contact='smooth' are one problem: at
    every point of the optimum, the env's accelerations under the optimum's torques are the
    optimum's (measured on the full cycle: 3e-8 relative, IPOPT's tolerance)."""
    from mtg_envs.data import subject01_trial
    from mtg_envs.ocp.tracking import track

    env = gym.make("mtg_envs/GaitTrackTorque-v1",  # contact="smooth", the default
                   contact_backend=backend).unwrapped
    m, d = env.model, env.data
    res = track(subject01_trial().gait_cycle("calcn_r", fraction=0.8), m, "TD", grf="contact")
    assert res.success and res.grf_rmse_bw is not None
    assert res.summary()["max_path_residual"] < 1e-4  # pelvis residuals zero: no help
    motors = [m.actuator(f"{j}_motor").id for j in res.joint_names]
    nv = m.nv
    for i in range(len(res.time)):
        d.qpos[:], d.qvel[:] = res.solution.x[i, :nv], res.solution.x[i, nv:2 * nv]
        d.ctrl[:] = 0
        d.ctrl[motors] = res.tau[i]
        if backend == "python":
            env.contact.apply()
        mujoco.mj_forward(m, d)
        qdd = res.solution.u[i, :nv]
        assert np.abs(d.qacc - qdd).max() < 1e-6 * max(1.0, np.abs(qdd).max())
    env.close()
