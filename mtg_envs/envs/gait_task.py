"""The gait tracking task on a batch of simulations: initial states, observations, reward
terms, terminations and the episode statistics' squared errors.

One implementation for the single gait envs (:mod:`mtg_envs.envs.gait_track`, a batch of
one) and their vector env (:mod:`mtg_envs.envs.gait_vector`, N simulations stepped in C
threads). Arrays have a leading batch axis; ``steps`` are the envs' absolute step
indices (the reference frame and completed cycles follow from them). The definitions
(what each term is, its units) are in the gait env's module docstring.
"""

from __future__ import annotations

import math

import numpy as np

from ..models.planar import JOINTS, PELVIS

#: ``info["termination"]`` by :meth:`GaitTask.terminations` code (0: none).
TERMINATIONS = (None, "pelvis height", "pelvis tilt", "pelvis position", "pose")
REWARD_TERMS = ("pose", "velocity", "pelvis", "feet", "effort", "assist")


def mean_square(x: np.ndarray) -> np.ndarray:
    """Mean of squares over the last axis (the effort of actions or activations)."""
    return np.einsum("...i,...i->...", x, x) / x.shape[-1]


class GaitTask:
    """The task's numbers for one model and reference (see the module docstring).

    Args:
        ref: the reference (:class:`~mtg_envs.envs.reference.CyclicReference`).
        model: the MJCF model (coordinate and body addresses).
        reward_weights: ``{term: (weight, kernel)}`` for pose, velocity, pelvis, feet.
        effort_weight, assist_weight: penalties of effort and assist.
        reference_steps: env steps ahead of the observed reference poses.
        height_range, max_tilt, max_pose, max_tx: the termination thresholds.
        reset_noise_scale: uniform noise on the initial qpos and qvel.
    """

    def __init__(self, ref, model, *, reward_weights, effort_weight, assist_weight,
                 reference_steps, height_range, max_tilt, max_pose, max_tx,
                 reset_noise_scale):
        self.ref = ref
        self.weights = reward_weights
        self.effort_weight, self.assist_weight = effort_weight, assist_weight
        self.height_range, self.max_tilt = height_range, max_tilt
        self.max_pose, self.max_tx = max_pose, max_tx
        self.reset_noise_scale = reset_noise_scale
        self.joint_qpos = np.array([model.joint(j).qposadr[0] for j in JOINTS])
        self.joint_dofs = np.array([model.joint(j).dofadr[0] for j in JOINTS])
        self.pelvis_qpos = np.array([model.joint(j).qposadr[0] for j in PELVIS])
        self.tau_ref = None if ref.tau is None else ref.tau[:, self.joint_dofs]
        self._qdot_joints = ref.qdot[:, self.joint_dofs]
        names = ("pose", "velocity", "pelvis", "feet")
        self._weight = np.array([[reward_weights[k][0]] for k in names])
        self._kernel = np.array([[reward_weights[k][1]] for k in names])
        # sqrt(e_pose / 7) > max_pose, without the root
        self._max_pose_sq = max_pose * max_pose * len(JOINTS)
        # per reference frame: the phase (sin, cos) and the reference poses ahead without
        # pelvis_tx, which depend on the frame alone (the per-cycle advance is in tx)
        frames = np.arange(ref.n)
        phase = 2 * math.pi * np.array([ref.phase(int(f)) for f in frames])
        ahead = [ref.q[[ref.frame(int(f) + k) for f in frames], 1:] for k in reference_steps]
        self._obs_tail = np.concatenate([np.sin(phase)[:, None], np.cos(phase)[:, None],
                                         *ahead], axis=1)

    # --- frames ----------------------------------------------------------------------
    def frames(self, steps: np.ndarray):
        """(reference frame, completed cycles) of absolute steps, as integer arrays."""
        ref = self.ref
        if ref.cyclic:
            return steps % ref.n, steps // ref.n
        return np.minimum(steps, ref.n - 1), np.zeros_like(steps)

    def phase(self, steps: np.ndarray) -> np.ndarray:
        ref = self.ref
        return self.frames(steps)[0] / (ref.n if ref.cyclic else ref.n - 1)

    def ended(self, steps: np.ndarray) -> np.ndarray:
        """A non-cyclic window has been played to its end (never for a cycle)."""
        return np.zeros(len(steps), bool) if self.ref.cyclic else steps >= self.ref.n - 1

    # --- reset -----------------------------------------------------------------------
    def initial_state(self, rng: np.random.Generator, phase: float | None = None):
        """``(step, qpos, qvel)`` of a reset: the reference at ``phase`` (uniform from
        ``rng`` if None) plus uniform noise from ``rng``."""
        ref = self.ref
        if phase is None:
            phase = rng.uniform(0.0, 1.0)
        span = ref.n if ref.cyclic else ref.n - 1
        step = int(phase * span) % span
        qpos, qvel = ref.q_at(step), ref.qdot[step].copy()
        n = self.reset_noise_scale
        if n > 0:
            qpos = qpos + rng.uniform(-n, n, size=qpos.shape)
            qvel = qvel + rng.uniform(-n, n, size=qvel.shape)
        return step, qpos, qvel

    # --- observation and reward ------------------------------------------------------
    def observe(self, qpos, qvel, act, steps) -> np.ndarray:
        """Observations ``(B, n_obs)`` of states at ``steps`` (``act`` ``(B, 0)`` for TD)."""
        ref = self.ref
        f, cycles = self.frames(steps)
        tx = ref.tx_index
        tx_error = qpos[:, tx] - (ref.q[f, tx] + cycles * ref.advance)
        return np.concatenate([qpos[:, 1:], tx_error[:, None], qvel, act, self._obs_tail[f]],
                              axis=1)

    def evaluate(self, qpos, qvel, feet, steps, effort, assist):
        """Reward terms and errors after a step.

        Args:
            qpos, qvel: ``(B, nq)``, ``(B, nv)``; feet: ``(B, 2, 3)`` world positions of the
            reference's feet bodies; steps: ``(B,)``; effort, assist: ``(B,)`` mean squares.
        Returns:
            ``(reward, terms, dq, codes)``: rewards ``(B,)``, ``{term: (B,)}`` (weighted,
            summing to the reward), the coordinate errors ``(B, nq)`` and the termination
            codes ``(B,)`` (:data:`TERMINATIONS`).
        """
        ref = self.ref
        f, cycles = self.frames(steps)
        shift = cycles * ref.advance
        dq = qpos - ref.q[f]
        dq[:, ref.tx_index] -= shift
        jq = dq[:, self.joint_qpos]
        e_pose = (jq * jq).sum(axis=1)
        dv = qvel[:, self.joint_dofs] - self._qdot_joints[f]
        dp = dq[:, self.pelvis_qpos]
        df = feet - ref.feet[f]
        df[:, :, 0] -= shift[:, None]
        errors = np.stack([e_pose, (dv * dv).sum(axis=1), (dp * dp).sum(axis=1),
                           (df * df).sum(axis=(1, 2))])
        kernels = self._weight * np.exp(-self._kernel * errors)  # pose, velocity, pelvis, feet
        terms = {"pose": kernels[0], "velocity": kernels[1], "pelvis": kernels[2],
                 "feet": kernels[3], "effort": -self.effort_weight * effort,
                 "assist": -self.assist_weight * assist}
        reward = (terms["pose"] + terms["velocity"] + terms["pelvis"] + terms["feet"]
                  + terms["effort"] + terms["assist"])
        height = qpos[:, self.pelvis_qpos[1]]
        lo, hi = self.height_range
        # the first reason that holds, in TERMINATIONS' order
        codes = np.where(e_pose > self._max_pose_sq, 4, 0)
        codes = np.where(np.abs(dp[:, 0]) > self.max_tx, 3, codes)
        codes = np.where(np.abs(dp[:, 2]) > self.max_tilt, 2, codes)
        codes = np.where((height < lo) | (height > hi), 1, codes)
        return reward, terms, dq, codes

    def torque_error_sq(self, tau, steps) -> np.ndarray:
        """Squared joint-torque errors ``(B, 7)`` against the reference's torques."""
        return (tau - self.tau_ref[self.frames(steps)[0]]) ** 2

    def statistics(self, n, sq_q, sq_tau):
        """One episode's statistics dict from its step count and summed squared errors."""
        n = max(int(n), 1)
        rmse = np.sqrt(sq_q / n)
        tx, ty, tilt = rmse[self.pelvis_qpos].tolist()
        out = {"tracking_rmse_deg": dict(zip(JOINTS, np.degrees(rmse[self.joint_qpos])
                                             .tolist())),
               "pelvis_rmse": {"tilt_deg": math.degrees(tilt), "tx_m": tx, "ty_m": ty}}
        if sq_tau is not None:
            out["torque_rmse"] = dict(zip(JOINTS, np.sqrt(sq_tau / n).tolist()))
        return out
