"""The MTG environments' physics converge with the timestep and are stable at the default.

One seeded episode (random excitations held over each env step) at the default 2 ms and
at 0.5 ms, against a converged 0.1 ms run (`mtg_envs.analysis.convergence`). Thresholds and
what was measured (seed 0; `mtg-envs convergence` prints these tables):

* gait, free floating (contact and gravity off): worst joint 0.115 rad/s RMS at 2 ms,
  0.022 at 0.5 ms, peaks 1.00x; threshold 0.25 rad/s and 1.3x, and the error must
  shrink at least 2.5x from 2 to 0.5 ms (first order: 4x). The explicit scheme
  (``mtg_implicit=False``) gives 8.4 rad/s and 11.9x: the test tells the two apart.
* gait, contact and gravity: worst 0.62 rad/s RMS at 2 ms (0.38-0.76 over seeds 0-4),
  peaks up to 1.34x. Gravity alone converges as free floating does (0.115), contact
  alone at 1 ms (0.063); together the error is the timing of foot contacts, MuJoCo's
  own sensitivity: the torque-driven twin with no torques at all, from the same state,
  differs by 1.23 rad/s (8.7 deg) between 2 and 0.1 ms. Threshold 1.0 rad/s and 1.4x,
  below that baseline; the explicit scheme gives 4.2 rad/s and 8.1x.
* pendulum (not stiff: stability number 0.04): worst 0.004 rad/s; threshold 0.02 and
  1.02x.
"""

import numpy as np
import pytest

import mtg_envs  # noqa: F401
from mtg_envs.analysis.convergence import (GAIT_NO_TERMINATION, mjcf_with_timestep,
                                       timestep_convergence)

GAIT, PENDULUM = "mtg_envs/GaitTrackMTG-v1", "mtg_envs/PendulumMTG-v1"


def _worst(result):
    coarse, fine = result.runs
    return (result.rms_error(coarse).max(), result.peak_ratio(coarse).max(),
            result.rms_error(fine).max())


@pytest.mark.parametrize("contact, rms_limit, peak_limit", [(False, 0.25, 1.3),
                                                            (True, 1.0, 1.4)],
                         ids=["free-floating", "contact-gravity"])
@pytest.mark.parametrize("backend", ["native", "plugin"])
def test_gait_mtg_converges_at_the_default_timestep(subject01, contact, rms_limit,
                                                    peak_limit, backend):
    """Also with the MuJoCo plugin (``mtg_backend="plugin"``): the same scheme in C."""
    result = timestep_convergence(GAIT, timesteps=(0.002, 0.0005), contact=contact,
                                  env_kwargs={**GAIT_NO_TERMINATION, "mtg_backend": backend})
    rms, peak, rms_fine = _worst(result)
    assert rms < rms_limit, "\n".join(result.table())
    assert peak < peak_limit, "\n".join(result.table())
    if not contact:
        assert rms_fine < rms / 2.5, "\n".join(result.table())
    # the scheme is what makes it stable: the lumbar's MTGs are far past the explicit limit
    assert result.runs[0].stability > 20


@pytest.mark.parametrize("contact", [False, True], ids=["free-floating", "contact-gravity"])
def test_explicit_mtg_torques_fail_the_same_check(subject01, contact):
    result = timestep_convergence(GAIT, timesteps=(0.002, 0.0005), contact=contact,
                                  env_kwargs={**GAIT_NO_TERMINATION, "mtg_implicit": False})
    rms, peak, _ = _worst(result)
    assert rms > 2.0 and peak > 5.0


@pytest.mark.parametrize("contact", [False, True], ids=["no-gravity", "gravity"])
def test_pendulum_mtg_converges_at_the_default_timestep(contact):
    result = timestep_convergence(PENDULUM, timesteps=(0.002, 0.0005), contact=contact,
                                  phase=None, steps=100)
    rms, peak, _ = _worst(result)
    assert rms < 0.02 and peak < 1.02, "\n".join(result.table())


def test_mjcf_with_timestep_changes_only_the_timestep(tmp_path):
    import mujoco

    from mtg_envs.assets_path import asset_path

    path = mjcf_with_timestep("hat2d_mtg.xml", 1e-4, str(tmp_path))
    a = mujoco.MjModel.from_xml_path(path)
    b = mujoco.MjModel.from_xml_path(asset_path("hat2d_mtg.xml"))
    assert a.opt.timestep == 1e-4 and b.opt.timestep == 0.002
    for field in ("body_mass", "body_inertia", "jnt_range", "actuator_gainprm", "geom_size"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    with pytest.raises(ValueError, match="timestep must be a positive"):
        mjcf_with_timestep("hat2d_mtg.xml", 0, str(tmp_path))


def test_config_with_timestep_keeps_the_env_step(tmp_path):
    """A configuration at a finer physics step: frame_skip scaled, the env step kept, the
    other env kwargs kept; a step that does not divide the env step is refused."""
    from mtg_envs.analysis.convergence import config_with_timestep
    from mtg_envs.rl.config import load_config
    from mtg_envs.rl.envs import make_single_env

    config = load_config("pendulum-mtg-goal-dagger-r1-200ep")
    env = make_single_env(config, evaluation=True)
    fine = config_with_timestep(config, env, 0.0005, str(tmp_path))
    env2 = make_single_env(fine, evaluation=True)
    assert env2.unwrapped.model.opt.timestep == 0.0005 and env2.unwrapped.frame_skip == 20
    assert env2.unwrapped.dt == pytest.approx(env.unwrapped.dt)
    assert {k: v for k, v in fine.env_kwargs.items() if k not in ("xml_file", "frame_skip")} \
        == {k: v for k, v in config.env_kwargs.items() if k not in ("xml_file", "frame_skip")}
    with pytest.raises(ValueError, match="does not divide the env step"):
        config_with_timestep(config, env, 0.003, str(tmp_path))


def test_physics_timestep_is_the_mjcf_copy_at_that_step(tmp_path):
    """``physics_timestep`` (set on the loaded model) gives the same episode, step for
    step, as the MJCF copied at that step; a bad value is refused."""
    import gymnasium as gym

    kw = dict(reserve=True, smooth_fv=True, frame_skip=20)
    a = gym.make(PENDULUM, physics_timestep=0.0005, **kw)
    b = gym.make(PENDULUM, xml_file=mjcf_with_timestep("pendulum_mtg.xml", 0.0005,
                                                       str(tmp_path)), **kw)
    assert a.unwrapped.dt == pytest.approx(0.01) and a.unwrapped.model.opt.timestep == 0.0005
    a.reset(seed=3)
    b.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(50):
        u = rng.uniform(a.action_space.low, a.action_space.high)
        oa, *_ , ia = a.step(u)
        ob, *_ , ib = b.step(u)
        np.testing.assert_array_equal(oa, ob)
        assert ia["cost_activation"] == ib["cost_activation"]
    with pytest.raises(ValueError, match="physics_timestep must be a positive"):
        gym.make(PENDULUM, physics_timestep=-1.0)


def test_implicit_step_integrates_close_to_the_mtg_torque_after_the_step(subject01):
    """The integrated torque tau(x_k) + s (v_k+1 - v_k) is nearer tau(x_k+1) than the held
    tau(x_k) at every joint (measured RMS 0.13-1.8 N m against 0.24-9.2)."""
    from mtg_envs.analysis.convergence import linearisation_residual

    r = linearisation_residual(steps=40)
    for joint, rms in r["implicit_rms"].items():
        assert rms < r["explicit_rms"][joint], joint
    assert max(r["implicit_rms"].values()) < 3.0
