"""The mtg_envs.mtg MuJoCo actuator plugin against the Python MTG actuation.

Same torques and velocity slopes as :class:`~mtg_envs.actuation.MTGActuation` on random
states (to 1e-9 N m), the same trajectories with activation dynamics, the same env
episodes, identical results in ``mujoco.rollout`` on several threads, its MJCF errors,
the committed example, and the ``mujoco.plugins`` entry point in a fresh interpreter.
"""

import os
import subprocess
import sys

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import mtg_envs  # noqa: F401
from mtg_envs.actuation import MTGActuation
from mtg_envs.assets_path import asset_path
from mtg_envs.mtg import HAT2D, PENDULUM, MTGOptions
from mtg_envs.plugin import load, plugin_xml
from mtg_envs.plugin.actuation import PluginActuation, plugin_model
from mtg_envs.plugin.mjcf import EXAMPLE, example_xml

OPTIONS = [MTGOptions(), MTGOptions(passive=True), MTGOptions(passive=True, smooth_fv=True)]


@pytest.fixture(scope="module", autouse=True)
def plugin():
    return load()


def _pair(xml, mtgs, options, activation_dynamics=False):
    m0 = mujoco.MjModel.from_xml_path(asset_path(xml))
    d0 = mujoco.MjData(m0)
    python = MTGActuation(m0, mtgs, options, activation_dynamics=activation_dynamics)
    python.bind(d0)
    m1 = plugin_model(asset_path(xml), mtgs, options, activation_dynamics=activation_dynamics)
    d1 = mujoco.MjData(m1)
    native = PluginActuation(m1, mtgs, options, activation_dynamics=activation_dynamics)
    native.bind(d1)
    return (m0, d0, python), (m1, d1, native)


@pytest.mark.parametrize("options", OPTIONS, ids=["active", "passive", "passive-smooth"])
def test_same_torques_and_slopes_as_mtg_actuation_on_random_states(options):
    (m0, d0, python), (m1, d1, native) = _pair("hat2d_mtg.xml", HAT2D, options)
    rng = np.random.default_rng(0)
    for _ in range(200):
        q, qd = rng.uniform(-1.5, 1.5, m0.nq), rng.uniform(-15, 15, m0.nv)
        u = rng.uniform(0, 1, 14)
        d0.qpos[:], d0.qvel[:] = q, qd
        python.set_excitation(u)
        tau = python.apply().copy()
        d1.qpos[:], d1.qvel[:] = q, qd
        native.set_excitation(u)
        mujoco.mj_forward(m1, d1)
        np.testing.assert_allclose(native.torque, tau, rtol=0, atol=1e-9)
        np.testing.assert_allclose(native.velocity_slope, python.velocity_slope, rtol=1e-12,
                                   atol=1e-9)
        assert np.all(native.velocity_slope >= 0)


def test_same_trajectory_with_activation_dynamics():
    """Pendulum and free-floating HAT: 1 s of random excitations, held 10 ms each."""
    for xml, mtgs in (("pendulum_mtg.xml", PENDULUM), ("hat2d_mtg.xml", HAT2D)):
        (m0, d0, python), (m1, d1, native) = _pair(xml, mtgs, MTGOptions(), True)
        for m in (m0, m1):
            m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        rng = np.random.default_rng(1)
        for _ in range(100):
            u = rng.uniform(0, 1, native.n)
            python.set_excitation(u)
            native.set_excitation(u)
            for _ in range(5):
                python.apply()
                mujoco.mj_step(m0, d0)
            mujoco.mj_step(m1, d1, nstep=5)
        np.testing.assert_allclose(d1.qpos, d0.qpos, rtol=0, atol=1e-9)
        np.testing.assert_allclose(d1.qvel, d0.qvel, rtol=0, atol=1e-8)
        np.testing.assert_allclose(native.activation, python.activation, atol=1e-12)


@pytest.mark.parametrize("env_id, kwargs", [
    ("mtg_envs/PendulumMTG-v1", {"activation_dynamics": True}),
    ("mtg_envs/GaitTrackMTG-v1", {}),
    ("mtg_envs/GaitTrackMTG-v1", {"contact": "mujoco", "passive": True, "damping": True}),
], ids=["pendulum", "gait-smooth-contact", "gait-mujoco-contact"])
def test_env_with_the_plugin_plays_the_same_episode(subject01, env_id, kwargs):
    runs = []
    for backend in ("native", "plugin"):  # the Python MTGs (compiled), the plugin
        env = gym.make(env_id, mtg_backend=backend, **kwargs)
        obs, _ = env.reset(seed=3)
        rng = np.random.default_rng(0)
        out = [obs]
        for _ in range(60):
            obs, reward, terminated, truncated, info = env.step(
                rng.uniform(0, 1, env.action_space.shape).astype(np.float32))
            out.append(np.append(obs, reward))
            if terminated or truncated:
                break
        runs.append(out)
        assert (env.unwrapped.actuation.backend == "plugin") == (backend == "plugin")
        env.close()
    assert len(runs[0]) == len(runs[1]) > 10
    for a, b in zip(*runs):
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-9)


def test_rollout_on_threads_equals_one_by_one():
    from mujoco import rollout

    m = plugin_model(asset_path("hat2d_mtg.xml"), HAT2D, MTGOptions(), activation_dynamics=True)
    n, steps = 8, 50
    rng = np.random.default_rng(2)
    state0 = np.zeros(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS))
    d = mujoco.MjData(m)
    mujoco.mj_getState(m, d, state0, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    initial = np.tile(state0, (n, 1))
    control = np.zeros((n, steps, m.nu))
    mtg = [m.actuator(name).id for name in HAT2D.mtg_names]
    control[:, :, mtg] = rng.uniform(0, 1, (n, steps, len(mtg)))
    datas = [mujoco.MjData(m) for _ in range(4)]
    state, _ = rollout.rollout(m, datas, initial, control)
    one = []
    for k in range(n):
        mujoco.mj_resetData(m, d)
        for t in range(steps):
            d.ctrl[:] = control[k, t]
            mujoco.mj_step(m, d)
        one.append(d.qpos.copy())
    qpos = state[:, -1, 1 + np.arange(m.nq)]  # FULLPHYSICS: time, qpos, qvel, act, ...
    np.testing.assert_array_equal(qpos, np.array(one))


def _xml_with(old, new):
    xml, assets = plugin_xml(asset_path("pendulum_mtg.xml"), PENDULUM)
    assert old in xml
    return xml.replace(old, new, 1), assets


@pytest.mark.parametrize("old, new, message", [
    ('key="tau0" value="10.0"', 'key="tau0" value="abc"', 'config "tau0" must be a finite'),
    ('key="direction" value="flexor"', 'key="direction" value="up"', '"direction" must be'),
    ('<config key="qdot_max" value="10.0" />', "", 'config "qdot_max" is missing'),
    ('name="hinge_flexor_damper"', 'name="other"', 'no damper actuator "hinge_flexor_damper"'),
    ('key="p" value="-0.57"', 'key="p" value="0.57"', "concave parabola"),
])
def test_bad_mjcf_is_refused_with_the_reason(old, new, message):
    from mtg_envs.plugin import last_error

    xml, assets = _xml_with(old, new)
    with pytest.raises(ValueError, match="init failed"):
        mujoco.MjModel.from_xml_string(xml, assets)
    assert message in last_error()


def test_unknown_config_key_is_refused():
    xml, assets = _xml_with('key="h"', 'key="hh"')
    with pytest.raises(ValueError, match="hh"):
        mujoco.MjModel.from_xml_string(xml, assets)


def test_explicit_integrator_needs_damper_none():
    from mtg_envs.plugin import last_error

    xml, assets = _xml_with("</mujoco>", '<option integrator="RK4"/></mujoco>')
    with pytest.raises(ValueError):
        mujoco.MjModel.from_xml_string(xml, assets)
    assert "implicitfast" in last_error()


def test_plugin_model_says_what_is_wrong(tmp_path):
    (tmp_path / "bad.xml").write_text('<mujoco><worldbody><body><joint name="hinge"/>'
                                      '<geom size=".1"/></body></worldbody><actuator>'
                                      '<motor name="hinge_flexor" joint="hinge"/></actuator>'
                                      '</mujoco>')
    with pytest.raises(ValueError, match="no MTG motors.*hinge_extensor"):
        plugin_model(str(tmp_path / "bad.xml"), PENDULUM, MTGOptions(), activation_dynamics=False)


def test_committed_example_is_generated_from_the_table():
    with open(asset_path(EXAMPLE)) as f:
        assert f.read() == example_xml(), "regenerate: mtg_envs.plugin.mjcf.example_xml()"


def test_import_mujoco_registers_the_built_plugin(tmp_path):
    """What ``python -m mujoco.viewer --mjcf=...`` relies on: no mtg_envs import needed."""
    code = ("import mujoco, sys; m = mujoco.MjModel.from_xml_path(sys.argv[1]); "
            "d = mujoco.MjData(m); d.ctrl[0] = 1; mujoco.mj_step(m, d, nstep=50); "
            "print(d.act[0], d.qpos[0])")
    proc = subprocess.run([sys.executable, "-c", code, asset_path(EXAMPLE)], cwd=tmp_path,
                          capture_output=True, text=True, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr
    act, q = map(float, proc.stdout.split())
    tau_act, h = PENDULUM.tau_act, 0.002
    assert act == pytest.approx(1 - (1 - h / tau_act) ** 50, rel=1e-9)
    assert q > 0  # the flexor swings the bob towards +q


def test_cli_builds_and_says_where(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "mtg_envs.cli", "plugin", "--path"],
                          capture_output=True, text=True)
    assert proc.returncode == 0 and os.path.isfile(proc.stdout.strip()), proc.stderr


def test_cli_without_a_compiler_is_one_line(tmp_path):
    env = {**os.environ, "CC": str(tmp_path / "no-such-cc"), "XDG_CACHE_HOME": str(tmp_path)}
    proc = subprocess.run([sys.executable, "-m", "mtg_envs.cli", "plugin"], env=env,
                          capture_output=True, text=True)
    assert proc.returncode != 0
    assert proc.stderr.strip().splitlines() == [proc.stderr.strip()]
    assert proc.stderr.startswith("mtg-envs: the MTG plugin cannot be built: no C compiler")


@pytest.mark.parametrize("env_id", ["mtg_envs/GaitTrackMTG-v1", "mtg_envs/GaitTrackTorque-v1"])
def test_where_the_plugins_cannot_be_built_the_envs_warn_once_and_use_python(
        subject01, monkeypatch, env_id):
    """The default backends are the plugins where they build; a machine where the build
    fails (here: as without a C compiler) gets one warning and the Python actuation, and the
    same episode."""
    from mtg_envs.native import NativeUnavailable
    from mtg_envs.plugin import build

    def run(env):
        obs, _ = env.reset(seed=1)
        rng = np.random.default_rng(1)
        out = [obs]
        low, high = env.action_space.low, env.action_space.high
        for _ in range(20):
            obs, reward, terminated, truncated, _ = env.step(
                rng.uniform(low, high).astype(np.float32))
            out.append(np.append(obs, reward))
            if terminated or truncated:
                break
        env.close()
        return np.concatenate([np.ravel(o) for o in out])

    monkeypatch.setattr(build, "_AVAILABLE", None)
    default = gym.make(env_id)
    assert (default.unwrapped.contact_backend == "plugin"
            or getattr(default.unwrapped.actuation, "backend", None) == "plugin")
    with_plugin = run(default)

    def no_compiler():
        raise NativeUnavailable("no C compiler found (set $CC)")

    monkeypatch.setattr(build, "_AVAILABLE", None)
    monkeypatch.setattr(build, "load", no_compiler)
    with pytest.warns(RuntimeWarning, match="cannot be built here .*no C compiler"):
        fallback = gym.make(env_id)
    base = fallback.unwrapped
    assert base.contact_backend in (None, "python")
    assert base.actuation is None or base.actuation.backend != "plugin"  # MTGActuation
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # said once per process, not again
        gym.make(env_id).close()
    np.testing.assert_allclose(run(fallback), with_plugin, rtol=1e-9, atol=1e-9)


def test_the_pendulum_keeps_the_python_mtgs_by_default():
    """It steps faster so (MTGMujocoEnv.plugin_by_default); the plugin when asked."""
    env = gym.make("mtg_envs/PendulumMTG-v1")
    assert env.unwrapped.actuation.backend != "plugin"
    env.close()
    env = gym.make("mtg_envs/PendulumMTG-v1", mtg_backend="plugin")
    assert env.unwrapped.actuation.backend == "plugin"
    env.close()
