"""The gait tracking task on a batch of simulations: initial states, observations, reward
terms, terminations and the episode statistics' squared errors.

One implementation for the single gait envs (:mod:`mtg_envs.envs.gait_track`, a batch of
one) and their vector env (:mod:`mtg_envs.envs.gait_vector`, N simulations stepped in C
threads). Arrays have a leading batch axis; ``steps`` are the envs' absolute step
indices, ``frames = task.frames(steps)`` their reference frames and completed cycles
(computed once per step by the caller). The definitions
(what each term is, its units) are in the gait env's module docstring.
"""

from __future__ import annotations

import math

import numpy as np

from ..models.planar import JOINTS, PELVIS

#: ``info["termination"]`` by :meth:`GaitTask.terminations` code (0: none).
TERMINATIONS = (None, "pelvis height", "pelvis tilt", "pelvis position", "pose")
REWARD_TERMS = ("pose", "velocity", "pelvis", "feet", "effort", "assist")
# termination reasons 1-4 as bits 8, 4, 2, 1; per bit pattern the code of the first set
_REASON_BITS = np.array([8, 4, 2, 1], dtype=np.intp)
_FIRST_REASON = np.array([0, 4, 3, 3] + [2] * 4 + [1] * 8, dtype=np.intp)


def mean_square(x: np.ndarray) -> np.ndarray:
    """Mean of squares over the last axis (the effort of actions or activations)."""
    return (x * x).sum(axis=-1) / x.shape[-1]


def ground_lift(model, ref, spheres) -> np.ndarray:
    """Per reference frame, how far (m, >= 0) the reference pose must be raised for its
    lowest contact sphere to touch the floor (z = 0) instead of entering it; 0 where no
    sphere is below the floor (a flight phase is not lowered). The spheres' lowest points
    come from :func:`~mtg_envs.contact.spheres.contact_function`, the contact's own."""
    from ..contact.spheres import contact_function

    points = contact_function(model, spheres).map(ref.n)(ref.q.T, np.zeros_like(ref.q.T))[1]
    lowest = np.asarray(points).reshape(3, spheres.n, ref.n, order="F")[2].min(axis=0)
    return np.maximum(0.0, -lowest)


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
        reset_lift: m, per reference frame, added to pelvis_ty at a reset (before the
            noise; :func:`ground_lift`), or None (no lift).
    """

    def __init__(self, ref, model, *, reward_weights, effort_weight, assist_weight,
                 reference_steps, height_range, max_tilt, max_pose, max_tx,
                 reset_noise_scale, reset_lift=None):
        self.ref = ref
        self.effort_weight, self.assist_weight = effort_weight, assist_weight
        self.reset_noise_scale = reset_noise_scale
        self.reset_lift = None if reset_lift is None else np.asarray(reset_lift, float)
        self.joint_qpos = np.array([model.joint(j).qposadr[0] for j in JOINTS])
        self.joint_dofs = np.array([model.joint(j).dofadr[0] for j in JOINTS])
        self.pelvis_qpos = np.array([model.joint(j).qposadr[0] for j in PELVIS])
        self._joint_list, self._pelvis_list = self.joint_qpos.tolist(), self.pelvis_qpos.tolist()
        self.tau_ref = None if ref.tau is None else ref.tau[:, self.joint_dofs]
        # The tracked vector, per frame of the reference: qpos, the joints' qvel, the feet's
        # world positions; its squared errors summed per reward term by one matrix product
        nq, nj, nf = model.nq, len(JOINTS), ref.feet.shape[1]
        self._tracked = np.concatenate([ref.q, ref.qdot[:, self.joint_dofs],
                                        ref.feet.reshape(ref.n, -1)], axis=1)
        self._advance = np.zeros(self._tracked.shape[1])  # where a cycle's advance adds
        self._advance[ref.tx_index] = ref.advance
        self._advance[nq + nj::3] = ref.advance  # the feet's x
        groups = np.zeros((self._tracked.shape[1], 4))  # pose, velocity, pelvis, feet
        groups[self.joint_qpos, 0] = 1.0
        groups[nq:nq + nj, 1] = 1.0
        groups[self.pelvis_qpos, 2] = 1.0
        groups[nq + nj:nq + nj + 3 * nf, 3] = 1.0
        self._groups = groups
        names = ("pose", "velocity", "pelvis", "feet")
        self._weight = np.array([reward_weights[k][0] for k in names])
        self._kernel = np.array([-reward_weights[k][1] for k in names])
        # termination: (pelvis height, tilt error, tx error, pose error) outside
        # (low, high); sqrt(e_pose / 7) > max_pose without the root
        self._low = np.array([height_range[0], -max_tilt, -max_tx, -np.inf])
        self._high = np.array([height_range[1], max_tilt, max_tx,
                               max_pose * max_pose * len(JOINTS)])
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

    def phase(self, steps: np.ndarray, frames=None) -> np.ndarray:
        """Phases in [0, 1) of absolute steps (``frames``: their :meth:`frames`, if known)."""
        ref = self.ref
        f = self.frames(steps)[0] if frames is None else frames[0]
        return f / (ref.n if ref.cyclic else ref.n - 1)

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
        if self.reset_lift is not None:
            qpos[self.pelvis_qpos[1]] += self.reset_lift[step]
        n = self.reset_noise_scale
        if n > 0:
            qpos = qpos + rng.uniform(-n, n, size=qpos.shape)
            qvel = qvel + rng.uniform(-n, n, size=qvel.shape)
        return step, qpos, qvel

    # --- observation and reward ------------------------------------------------------
    def observe(self, qpos, qvel, act, frames) -> np.ndarray:
        """Observations ``(B, n_obs)`` of states at ``frames`` (``act`` ``(B, 0)`` for TD)."""
        ref = self.ref
        f, cycles = frames
        tx = ref.tx_index
        tx_error = qpos[:, tx] - (ref.q[f, tx] + cycles * ref.advance)
        return np.concatenate([qpos[:, 1:], tx_error[:, None], qvel, act, self._obs_tail[f]],
                              axis=1)

    def evaluate(self, qpos, qvel, feet, frames, effort, assist):
        """Reward terms and errors after a step.

        Args:
            qpos, qvel: ``(B, nq)``, ``(B, nv)``; feet: ``(B, 2, 3)`` world positions of the
            reference's feet bodies; frames: :meth:`frames` of the steps; effort, assist:
            ``(B,)`` mean squares.
        Returns:
            ``(reward, terms, dq, codes)``: rewards ``(B,)``, ``{term: (B,)}`` (weighted,
            summing to the reward), the coordinate errors ``(B, nq)`` and the termination
            codes ``(B,)`` (:data:`TERMINATIONS`).
        """
        f, cycles = frames
        nq = qpos.shape[1]
        error = np.concatenate([qpos, qvel[:, self.joint_dofs], feet.reshape(len(f), -1)],
                               axis=1)  # the state, made its error in place
        error -= self._tracked[f]
        error -= cycles[:, None] * self._advance
        e = (error * error) @ self._groups  # (B, 4) squared errors per term
        kernels = self._weight * np.exp(self._kernel * e)
        terms = {"pose": kernels[:, 0], "velocity": kernels[:, 1], "pelvis": kernels[:, 2],
                 "feet": kernels[:, 3], "effort": -self.effort_weight * effort,
                 "assist": -self.assist_weight * assist}
        reward = kernels.sum(axis=1) + terms["effort"] + terms["assist"]
        dq = error[:, :nq]
        tx, ty, tilt = self.pelvis_qpos
        watched = np.concatenate([qpos[:, ty:ty + 1], error[:, tilt:tilt + 1],
                                  error[:, tx:tx + 1], e[:, :1]], axis=1)
        bad = (watched < self._low) | (watched > self._high)
        # the first reason that holds, in TERMINATIONS' order (codes 1-4): the reasons as
        # bits (the first the highest), their code by table
        codes = _FIRST_REASON[bad @ _REASON_BITS]
        return reward, terms, dq, codes

    def torque_error_sq(self, tau, frames) -> np.ndarray:
        """Squared joint-torque errors ``(B, 7)`` against the reference's torques."""
        return (tau - self.tau_ref[frames[0]]) ** 2

    def statistics(self, n, sq_q, sq_tau):
        """One episode's statistics dict from its step count and summed squared errors."""
        n = max(int(n), 1)
        rmse = np.sqrt(sq_q / n).tolist()
        tx, ty, tilt = (rmse[i] for i in self._pelvis_list)
        out = {"tracking_rmse_deg": {j: math.degrees(rmse[i])
                                     for j, i in zip(JOINTS, self._joint_list)},
               "pelvis_rmse": {"tilt_deg": math.degrees(tilt), "tx_m": tx, "ty_m": ty}}
        if sq_tau is not None:
            out["torque_rmse"] = dict(zip(JOINTS, np.sqrt(sq_tau / n).tolist()))
        return out
