"""MTGActuation binds the parameter table to an MJCF by name, and says clearly when it can't."""

import mujoco
import numpy as np
import pytest

from mtg_envs.actuation import MTGActuation, damper_mjcf
from mtg_envs.mtg import PENDULUM, MTGOptions, joint_torques

BODY = """<mujoco><option integrator="{integrator}"/><worldbody><body>
<joint name="hinge" type="hinge" axis="0 1 0"/><geom type="sphere" size=".1" pos="0 0 -.5"/>
</body></worldbody><actuator>{actuators}</actuator></mujoco>"""
MOTORS = ('<motor name="hinge_flexor" joint="hinge" gear="1"/>'
          '<motor name="hinge_extensor" joint="hinge" gear="1"/>')
GOOD = MOTORS + damper_mjcf("hinge")


def model(actuators, integrator="implicitfast"):
    return mujoco.MjModel.from_xml_string(BODY.format(actuators=actuators,
                                                      integrator=integrator))


def _slope_by_finite_differences(q, qd, a, P, options=MTGOptions(), h=1e-6):
    """d tau_mtg / d qdot of the public joint_torques, by central differences."""
    up = joint_torques(np.array([q]), np.array([qd + h]), np.asarray(a), P, options)[1]
    down = joint_torques(np.array([q]), np.array([qd - h]), np.asarray(a), P, options)[1]
    return (up - down) / (2 * h)


@pytest.mark.parametrize("backend", ["numpy", "native"])
def test_apply_writes_the_linearised_mtg_torques(backend):
    """Motors get the intercepts, the damper the slope; at the state they sum to the MTGs."""
    m = model(GOOD)
    d = mujoco.MjData(m)
    act = MTGActuation(m, PENDULUM, backend=backend)
    act.bind(d)
    q, qd, a = 0.4, -1.5, [0.7, 0.2]
    d.qpos[0], d.qvel[0] = q, qd
    act.set_excitation(a)
    tau = act.apply().copy()
    P = PENDULUM.arrays()
    np.testing.assert_allclose(tau, joint_torques(np.array([q]), np.array([qd]), np.array(a),
                                                  P)[1], rtol=1e-13, atol=1e-13)
    slope = _slope_by_finite_differences(q, qd, a, P)
    assert np.all(slope < 0)  # both MTGs resist the motion
    np.testing.assert_allclose(d.ctrl[2], -slope.sum(), rtol=1e-7)
    np.testing.assert_allclose(d.ctrl[:2], tau - slope * qd, rtol=1e-7)
    np.testing.assert_allclose(act.velocity_slope, [-slope.sum()], rtol=1e-7)
    mujoco.mj_forward(m, d)
    assert d.qfrc_actuator[0] == pytest.approx(tau.sum(), rel=1e-12)


def test_mj_step_is_linearly_implicit_in_the_mtgs():
    """One mj_step gives v+ = v + h (f + tau) / (M + h b): the MTG slope b implicit."""
    m = model(GOOD)
    m.opt.timestep = 0.05  # a coarse step, where implicit and explicit differ clearly
    d = mujoco.MjData(m)
    act = MTGActuation(m, PENDULUM, backend="numpy")
    act.bind(d)
    d.qpos[0], d.qvel[0] = 0.3, 2.0
    act.set_excitation([0.9, 0.6])
    tau = act.apply().sum()
    b = act.velocity_slope[0]
    mujoco.mj_forward(m, d)
    M = np.zeros((1, 1))
    mujoco.mj_fullM(m, d, M)
    M, bias, h, v = M[0, 0], d.qfrc_bias[0], m.opt.timestep, d.qvel[0]
    expected = v + h * (tau - bias) / (M + h * b)
    mujoco.mj_step(m, d)
    assert d.qvel[0] == pytest.approx(expected, rel=1e-12)
    assert b * h / M > 0.05  # the slope matters at this step size


def test_explicit_option_writes_plain_torques_without_dampers():
    m = model(MOTORS, integrator="Euler")
    d = mujoco.MjData(m)
    act = MTGActuation(m, PENDULUM, implicit=False, backend="numpy")
    act.bind(d)
    d.qvel[0] = -1.5
    act.set_excitation([0.7, 0.2])
    tau = act.apply()
    np.testing.assert_array_equal(d.ctrl, tau)
    np.testing.assert_array_equal(act.velocity_slope, [0.0])


@pytest.mark.parametrize("options", [MTGOptions(), MTGOptions(smooth_fv=True),
                                     MTGOptions(passive=True)], ids=str)
def test_slopes_equal_finite_differences_on_hat2d(options):
    """Each joint's damper gets minus the sum of its two MTGs' velocity slopes."""
    from mtg_envs.assets_path import asset_path
    from mtg_envs.mtg import HAT2D

    m = mujoco.MjModel.from_xml_path(asset_path("hat2d_mtg.xml"))
    d = mujoco.MjData(m)
    act = MTGActuation(m, HAT2D, options, backend="native")
    act.bind(d)
    P = HAT2D.arrays()
    rng = np.random.default_rng(3)
    joints = [m.joint(j).dofadr[0] for j in HAT2D.joint_names]
    for _ in range(20):
        d.qpos[:] = rng.uniform(-0.6, 0.6, m.nq)
        d.qvel[:] = rng.uniform(-3, 3, m.nv)
        a = rng.uniform(0, 1, 14)
        act.set_excitation(a)
        act.apply()
        q, qd = d.qpos[joints], d.qvel[joints]  # hat2d: qpos and dof addresses agree
        h = 1e-6
        up = joint_torques(q, qd + h, a, P, options)[1]
        down = joint_torques(q, qd - h, a, P, options)[1]
        slope = (up - down) / (2 * h)
        np.testing.assert_allclose(act.velocity_slope, -(slope[0::2] + slope[1::2]),
                                   rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("options", [MTGOptions(), MTGOptions(smooth_fv=True),
                                     MTGOptions(passive=True, smooth_fv=False)], ids=str)
def test_native_equals_numpy_with_activation_dynamics(options):
    """The compiled CasADi expression and numpy agree over a run (hat2d, 14 MTGs):
    torques, activations and the actuator controls (intercepts and slopes)."""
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
            # every 7th state at rest: the fV kink at zero velocity, where both
            # evaluators must take the same (mean) slope
            d.qvel[:] = 0.0 if k % 7 == 0 else rng.uniform(-3, 3, m.nv)
            out.append(np.concatenate([act.apply(), act.activation, act.last_activation,
                                       d.ctrl]))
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
    (MOTORS, "no actuator 'hinge_mtg_damper'.*velocity damper"),
    (GOOD.replace('gainprm="0 0 -1"', 'gainprm="0 0 1"'), "hinge_mtg_damper' must be"),
    (GOOD.replace('ctrllimited="false"/>', 'ctrlrange="0 10"/>'), "hinge_mtg_damper' must be"),
])
def test_bad_mjcf_is_explained(actuators, message):
    with pytest.raises(ValueError, match=message):
        MTGActuation(model(actuators), PENDULUM)


@pytest.mark.parametrize("integrator", ["Euler", "RK4"])
def test_explicit_integrators_are_refused_for_implicit_actuation(integrator):
    with pytest.raises(ValueError, match=f"uses {integrator.upper()}.*implicitfast"):
        MTGActuation(model(GOOD, integrator), PENDULUM)


def test_missing_joint_is_explained():
    m = mujoco.MjModel.from_xml_string(
        BODY.replace('name="hinge"', 'name="knee"').format(
            actuators=GOOD.replace('joint="hinge"', 'joint="knee"'), integrator="implicitfast"))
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


def _make_pendulum_env_in_a_subprocess(cache):
    import os
    import subprocess
    import sys

    code = ("import gymnasium as gym, mtg_envs; "
            "env = gym.make('mtg_envs/PendulumMTG-v1', mtg_backend='native'); "
            "env.reset(seed=0); env.step(env.action_space.sample()); print('ok')")
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={**os.environ, "XDG_CACHE_HOME": str(cache)}, timeout=120)


def test_a_truncated_cached_library_is_rebuilt_not_loaded(tmp_path):
    """A cached .so cut to 75 % of its size once killed the process with SIGBUS on every
    later run; now its checksum does not match and it is rebuilt."""
    from mtg_envs.native import cached_library_is_valid

    first = _make_pendulum_env_in_a_subprocess(tmp_path)
    assert first.returncode == 0, first.stderr
    libs = list((tmp_path / "mtg_envs" / "native").glob("*.so"))
    assert libs and all(cached_library_is_valid(str(p)) for p in libs)
    for lib in libs:
        data = lib.read_bytes()
        lib.write_bytes(data[:len(data) * 3 // 4])
        assert not cached_library_is_valid(str(lib))
    again = _make_pendulum_env_in_a_subprocess(tmp_path)
    assert again.returncode == 0 and "ok" in again.stdout, (again.returncode, again.stderr)
    assert all(cached_library_is_valid(str(p)) for p in libs)
    # a library without its checksum file (e.g. from an older cache) is rebuilt as well
    for lib in libs:
        (lib.parent / (lib.name + ".sha256")).unlink()
    third = _make_pendulum_env_in_a_subprocess(tmp_path)
    assert third.returncode == 0 and all(cached_library_is_valid(str(p)) for p in libs)
    assert not list((tmp_path / "mtg_envs" / "native").glob("*.part"))  # nothing left over


def test_a_truncated_library_with_a_rewritten_checksum_is_rebuilt(tmp_path):
    """The checksum rewritten to match the cut file (SIGBUS on load before): the ELF
    header's tables no longer fit in the file, so it is rebuilt, not loaded."""
    from mtg_envs.native import _sha256, cached_library_is_valid

    assert _make_pendulum_env_in_a_subprocess(tmp_path).returncode == 0
    libs = list((tmp_path / "mtg_envs" / "native").glob("*.so"))
    for lib in libs:
        data = lib.read_bytes()
        lib.write_bytes(data[:len(data) * 3 // 4])
        (lib.parent / (lib.name + ".sha256")).write_text(_sha256(str(lib)))
        assert not cached_library_is_valid(str(lib))
    again = _make_pendulum_env_in_a_subprocess(tmp_path)
    assert again.returncode == 0 and "ok" in again.stdout, (again.returncode, again.stderr)
    assert all(cached_library_is_valid(str(p)) for p in libs)


def _fake_compiler(tmp_path, body):
    script = tmp_path / "fakecc"
    script.write_text("#!/bin/sh\n" + body + "\n")
    script.chmod(0o755)
    return str(script)


def test_a_compiler_that_writes_junk_poisons_nothing(tmp_path, monkeypatch):
    """A 'compiler' that exits 0 after writing junk (or a library computing something
    else) is caught by the check before caching: numpy is used, nothing is cached, and
    the next run with a real compiler builds the library."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    # writes junk to the file after -o
    junk = _fake_compiler(tmp_path, 'while [ "$1" != "-o" ]; do shift; done; '
                                    'echo junk > "$2"; exit 0')
    monkeypatch.setenv("CC", junk)
    m = model(GOOD)
    act = MTGActuation(m, PENDULUM)
    with pytest.warns(RuntimeWarning, match="using numpy"):
        act.bind(mujoco.MjData(m))
    assert act.backend == "numpy"
    assert not list((tmp_path / "cache").rglob("*.so"))
    # a compiler with flags in CC works (it used to be taken as one program's name)
    monkeypatch.setenv("CC", "cc -O0")
    act = MTGActuation(m, PENDULUM, backend="native")
    act.bind(mujoco.MjData(m))
    assert act.backend == "native" and list((tmp_path / "cache").rglob("*.so"))
