"""Timestep convergence of an environment's physics: the same episode at two step sizes.

:func:`timestep_convergence` runs one seeded episode of an environment at its default
physics step and at finer ones (the ``frame_skip`` scaled so the env step stays the
same), with the same actions held over each env step, and compares the joint
velocities with those of a converged run at ``reference_timestep``. It also records
the MTGs' stability number, the largest eigenvalue of ``h M^-1 B`` with ``B`` the
diagonal of the MTGs' velocity slopes (handed to the implicit integrator) and ``M``
the mass matrix: explicit Euler on ``M v' = -B v`` is unstable above 2; and per joint
``h b_j (M^-1)_jj``, the same for that joint alone.

Cases: ``contact=False, gravity=False`` is a free-floating model (nothing chaotic
left: the differences are the integrator's alone); ``contact=True, gravity=True`` the
full model; either alone separates their contributions.
"""

from __future__ import annotations

import os
import re
import tempfile
from dataclasses import dataclass, field

import gymnasium as gym
import mujoco
import numpy as np

from ..assets_path import asset_path

#: Gait env kwargs that keep every run going for the whole comparison (the explicit
#: scheme, or random excitations, would otherwise end episodes early).
GAIT_NO_TERMINATION = {"pelvis_height_range": (-10.0, 10.0), "max_tilt_error": 10.0,
                       "max_pose_error": 10.0, "max_tx_error": 100.0}

_OPTION = re.compile(r"<option\b[^>]*>", re.S)
_TIMESTEP = re.compile(r'timestep\s*=\s*"[^"]*"')


def config_with_timestep(config, env, timestep: float, folder: str):
    """An RL configuration whose env is ``env``'s at physics step ``timestep`` (s): the MJCF
    copied into ``folder`` (:func:`mjcf_with_timestep`) and the ``frame_skip`` scaled so
    that the env step, the observations and a policy's clock stay the same.
    ``ValueError`` where ``timestep`` does not divide the env step."""
    import dataclasses

    base = env.unwrapped
    skip = base.frame_skip * base.model.opt.timestep / timestep
    if abs(skip - round(skip)) > 1e-9:
        raise ValueError(f"{timestep} s does not divide the env step {base.dt} s")
    kwargs = {**config.env_kwargs, "xml_file": mjcf_with_timestep(base.fullpath, timestep, folder),
              "frame_skip": int(round(skip))}
    return dataclasses.replace(config, env_kwargs=kwargs)


def mjcf_with_timestep(xml_file: str, timestep: float, folder: str) -> str:
    """Copy ``xml_file`` and the MJCF files beside it (its includes) into ``folder``
    with the physics step set to ``timestep`` (s); returns the copy's path.

    The ``timestep`` of every ``<option>`` is replaced (added where an option lacks one);
    a model without ``<option>`` gets one in the main file. Nothing else changes.
    """
    if not (isinstance(timestep, (int, float)) and timestep > 0):
        raise ValueError(f"timestep must be a positive number of seconds, got {timestep!r}")
    src = asset_path(xml_file)
    os.makedirs(folder, exist_ok=True)
    found = False
    for name in os.listdir(os.path.dirname(src)):
        if not name.endswith(".xml"):
            continue
        with open(os.path.join(os.path.dirname(src), name)) as f:
            text = f.read()

        def set_step(m):
            tag = m.group(0)
            if _TIMESTEP.search(tag):
                return _TIMESTEP.sub(f'timestep="{timestep!r}"', tag)
            return tag.replace("<option", f'<option timestep="{timestep!r}"', 1)

        text, n = _OPTION.subn(set_step, text)
        found = found or n > 0
        with open(os.path.join(folder, name), "w") as f:
            f.write(text)
    main = os.path.join(folder, os.path.basename(src))
    if not found:
        with open(main) as f:
            text = f.read()
        text = re.sub(r"(<mujoco\b[^>]*>)", rf'\1<option timestep="{timestep!r}"/>', text, 1)
        with open(main, "w") as f:
            f.write(text)
    return main


@dataclass
class ConvergenceRun:
    """One timestep's run: joint velocities after each env step and stability numbers."""

    timestep: float
    qvel: np.ndarray  # (steps, nv), rad/s or m/s
    qpos: np.ndarray  # (steps, nq), rad or m
    stability: float  # max over the run of the largest eigenvalue of h M^-1 B
    joint_stability: np.ndarray  # (n_mtg_joints,), max over the run of h b_j (M^-1)_jj


@dataclass
class ConvergenceResult:
    """Runs of one episode at several timesteps, with the reference run."""

    env_id: str
    contact: bool
    gravity: bool
    dof_names: list
    mtg_joints: list
    hinge_names: list
    hinge_qpos: list
    reference: ConvergenceRun
    runs: list = field(default_factory=list)

    @property
    def case(self) -> str:
        return {(False, False): "free floating", (True, False): "contact, no gravity",
                (False, True): "gravity, no contact",
                (True, True): "contact and gravity"}[self.contact, self.gravity]

    def rms_error(self, run: ConvergenceRun) -> np.ndarray:
        """Per dof, RMS over env steps of the velocity difference to the reference."""
        return np.sqrt(np.mean((run.qvel - self.reference.qvel) ** 2, axis=0))

    def angle_rms_deg(self, run: ConvergenceRun) -> np.ndarray:
        """Per hinge joint (``hinge_names``), RMS of the angle difference, deg."""
        d = run.qpos[:, self.hinge_qpos] - self.reference.qpos[:, self.hinge_qpos]
        return np.degrees(np.sqrt(np.mean(d ** 2, axis=0)))

    def peak_ratio(self, run: ConvergenceRun) -> np.ndarray:
        """Per dof, the run's peak |velocity| over the reference's."""
        return np.abs(run.qvel).max(axis=0) / np.maximum(np.abs(self.reference.qvel).max(axis=0),
                                                         1e-12)

    def table(self) -> list[str]:
        """Printable lines: per timestep, per dof RMS (rad/s) and peak ratio."""
        lines = [f"{self.env_id}, {self.case}, reference {self.reference.timestep * 1e3:g} ms"]
        width = max(len(n) for n in self.dof_names)
        head = "".join(f"{f'{r.timestep * 1e3:g} ms rms / peak':>24}" for r in self.runs)
        lines.append(f"  {'dof':<{width}}{head}")
        for k, name in enumerate(self.dof_names):
            cells = "".join(f"{self.rms_error(r)[k]:>14.3f} {self.peak_ratio(r)[k]:>8.2f}x"
                            for r in self.runs)
            lines.append(f"  {name:<{width}}{cells}")
        for r in self.runs:
            worst = int(np.argmax(self.angle_rms_deg(r)))
            lines.append(f"  angles at {r.timestep * 1e3:g} ms: worst RMS difference "
                         f"{self.angle_rms_deg(r)[worst]:.2f} deg ({self.hinge_names[worst]})")
        for r in self.runs + [self.reference]:
            if len(r.joint_stability):
                per_joint = ", ".join(f"{j} {x:.2f}" for j, x in
                                      zip(self.mtg_joints, r.joint_stability))
                lines.append(f"  stability number at {r.timestep * 1e3:g} ms (explicit limit "
                             f"2): max eig(h M^-1 B) {r.stability:.2f}; per joint {per_joint}")
        return lines


def _run(env_id, xml_file, timestep, env_dt, steps, contact, gravity, seed, phase,
         action_scale, env_kwargs):
    frame_skip = int(round(env_dt / timestep))
    if abs(frame_skip * timestep - env_dt) > 1e-9 * env_dt:
        raise ValueError(f"timestep {timestep} s does not divide the env step {env_dt} s")
    with tempfile.TemporaryDirectory() as tmp:
        path = mjcf_with_timestep(xml_file, timestep, tmp)
        env = gym.make(env_id, xml_file=path, frame_skip=frame_skip, **env_kwargs).unwrapped
    try:
        if not contact:  # MuJoCo's contact, and the smooth contact's actuators (ctrl 0)
            env.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
            env.contact = None
        if not gravity:
            env.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
        options = {"phase": phase} if phase is not None else None
        env.reset(seed=seed, options=options)
        rng = np.random.default_rng(seed)
        low, high = env.action_space.low, env.action_space.high
        mid, half = (low + high) / 2, (high - low) / 2 * action_scale
        act = env.actuation
        dofs = [] if act is None or not act.implicit else list(act.dof_adr)
        M = np.zeros((env.model.nv, env.model.nv))
        stability, joint_stability = 0.0, np.zeros(len(dofs))
        qvel, qpos = [], []
        for k in range(steps):
            terminated = env.step(rng.uniform(mid - half, mid + half).astype(np.float32))[2]
            qvel.append(env.data.qvel.copy())
            qpos.append(env.data.qpos.copy())
            if terminated and k + 1 < steps:
                raise RuntimeError(f"{env_id} at {timestep} s terminated after {k + 1} of "
                                   f"{steps} steps: loosen its termination kwargs (for the "
                                   "gait envs, GAIT_NO_TERMINATION) or run fewer steps")
            if dofs:  # the slopes of the step's last physics step
                mujoco.mj_fullM(env.model, env.data, M)
                B = np.zeros_like(M)
                B[dofs, dofs] = act.velocity_slope
                Minv = np.linalg.inv(M)
                eig = np.linalg.eigvals(Minv @ B).real.max()
                stability = max(stability, timestep * float(eig))
                joint_stability = np.maximum(joint_stability, timestep * act.velocity_slope
                                             * Minv[dofs, dofs])
        m = env.model
        names = [m.joint(int(m.dof_jntid[i])).name for i in range(m.nv)]
        hinges = [j for j in range(m.njnt)
                  if int(m.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE)]
        hinge = ([m.joint(j).name for j in hinges], [int(m.jnt_qposadr[j]) for j in hinges])
        mtg_joints = [] if not dofs else list(act.mtgs.joint_names)
    finally:
        env.close()
    run = ConvergenceRun(timestep, np.array(qvel), np.array(qpos), stability, joint_stability)
    return run, names, mtg_joints, hinge


def timestep_convergence(env_id: str, timesteps=(0.002, 0.0005), reference_timestep=1e-4,
                         steps=40, contact=False, gravity=None, seed=0, phase=0.3,
                         action_scale=1.0, env_kwargs=None) -> ConvergenceResult:
    """Run one episode of ``env_id`` at each of ``timesteps`` and at the reference.

    Args:
        env_id: a registered environment with ``xml_file`` and ``frame_skip`` kwargs.
        timesteps: physics steps to test, s (the first is usually the default).
        reference_timestep: the converged run's step, s.
        steps: env steps per run (held actions, seeded uniform in the action space).
        contact: keep contacts (else they are switched off).
        gravity: keep gravity; default: the same as ``contact``.
        seed: seeds the reset and the actions.
        phase: reset option ``phase`` of the gait envs (``None`` for envs without it).
        action_scale: actions are uniform in the middle ``action_scale`` of each range.
        env_kwargs: further constructor kwargs (the same for every run).
    """
    env_kwargs = dict(env_kwargs or {})
    gravity = contact if gravity is None else gravity
    probe = gym.make(env_id, **env_kwargs).unwrapped
    try:
        xml_file, env_dt = probe.fullpath, probe.dt
        if not contact and getattr(probe, "contact_backend", None) == "plugin":
            # the runs switch the smooth contact off on the Python side (the plugin's
            # would act inside mj_step): the same law, computed there
            env_kwargs["contact_backend"] = "python"
    finally:
        probe.close()
    args = (env_dt, steps, contact, gravity, seed, phase, action_scale, env_kwargs)
    ref, names, joints, hinge = _run(env_id, xml_file, reference_timestep, *args)
    result = ConvergenceResult(env_id, contact, gravity, names, joints, *hinge, ref)
    for h in timesteps:
        result.runs.append(_run(env_id, xml_file, h, *args)[0])
    return result


def linearisation_residual(env_id="mtg_envs/GaitTrackMTG-v1", steps=125, seed=0, phase=0.3,
                           env_kwargs=None) -> dict:
    """How far the torque a physics step integrates is from the MTG model's own torque.

    Over a seeded episode of random excitations, for every physics step and MTG joint:
    the torque the implicit step integrates, ``tau(x_k) + s_k (qdot_{k+1} - qdot_k)``,
    against the MTG torque at the state after the step, ``tau(x_{k+1})`` (same
    activation); and, for scale, how much an explicit step (holding ``tau(x_k)``) misses
    it by. Both are O(h) integration errors; at the state a step starts from the
    simulator's torque equals the model's exactly. Returns RMS and max per joint, N m.
    """
    from ..envs import env_kinds
    from ..mtg import joint_torques

    gait = env_kinds(env_id)[0] == "gait"
    kwargs = {**GAIT_NO_TERMINATION, **(env_kwargs or {})} if gait else \
        dict(env_kwargs or {})
    # the Python actuation exposes the step's torques and slopes (the plugin computes the
    # same scheme inside mj_step: tests/test_plugin.py)
    kwargs.setdefault("mtg_backend", "native")
    env = gym.make(env_id, **kwargs).unwrapped
    try:
        env.reset(seed=seed, options={"phase": phase} if gait else None)
        rng = np.random.default_rng(seed)
        act = env.actuation
        if act is None or not act.implicit:
            raise ValueError(f"{env_id}: needs implicit MTG actuation")
        dofs, qpos = act.dof_adr, act.qpos_adr
        implicit, explicit = [], []
        for _ in range(steps):
            act.set_excitation(rng.uniform(0.0, 1.0, act.n))
            for _ in range(env.frame_skip):
                tau = act.apply()
                start = tau[0::2] + tau[1::2]
                used, slope = act.last_activation.copy(), act.velocity_slope.copy()
                v0 = env.data.qvel[dofs].copy()
                mujoco.mj_step(env.model, env.data)
                v1 = env.data.qvel[dofs]
                after = joint_torques(env.data.qpos[qpos], v1, used, act.params,
                                      act.torque_options)[0]
                implicit.append(after - (start - slope * (v1 - v0)))
                explicit.append(after - start)
    finally:
        env.close()
    implicit, explicit = np.array(implicit), np.array(explicit)
    names = list(act.mtgs.joint_names)

    def per_joint(x, f):
        return dict(zip(names, map(float, f(x))))

    rms = lambda x: np.sqrt(np.mean(x ** 2, axis=0))  # noqa: E731
    peak = lambda x: np.abs(x).max(axis=0)  # noqa: E731
    return {"env": env_id, "physics_steps": len(implicit),
            "implicit_rms": per_joint(implicit, rms), "implicit_max": per_joint(implicit, peak),
            "explicit_rms": per_joint(explicit, rms), "explicit_max": per_joint(explicit, peak)}
