"""Inverse dynamics of a :class:`~mtg_envs.data.trial.GaitTrial` on an MJCF model.

Maps the trial's OpenSim coordinates onto the model's degrees of freedom (by name, or
through the model's coordinate map for a model reduced to the planar HAT:
:func:`in_model_coordinates`) and its ground reactions (OpenSim ground frame) into MuJoCo's world frame with the
converter's rotation, then evaluates :func:`~mtg_envs.dynamics.rnea.inverse_dynamics`
on every frame. ``compare_with_opensim`` gives the RMSE (thesis eq. 9) against the
trial's OpenSim ID torques; ``with_inverse_dynamics`` makes our ID a trial's torques
where it has no ID file.
"""

from __future__ import annotations

import mujoco
import numpy as np

from ..models.osim_to_mjcf import R_WORLD
from .rnea import inverse_dynamics


def in_model_coordinates(trial, model: mujoco.MjModel):
    """The trial with one coordinate per model joint, in model order, named as the model's
    joints and signed as the model's coordinates (the MJCF's coordinate map, see
    :mod:`mtg_envs.models.planar`; by name where the model has none). The trial's other
    coordinates (locked in the model) are dropped; its ID torques follow the same map.
    """
    from dataclasses import replace

    from ..models.planar import coordinate_map

    cmap = coordinate_map(model)
    names = [model.joint(j).name for j in range(model.njnt)]
    if trial.in_model_coordinates:
        return trial
    for n in names:  # read with a warning (GaitTrial.implausible); this model needs them
        if cmap[n][0] in trial.implausible:
            raise ValueError(trial.implausible[cmap[n][0]])
    if list(trial.coordinate_names) == names and all(cmap[n] == (n, 1) for n in names):
        return trial
    cols, signs = [], []
    for n in names:
        src, sign = cmap[n]
        if src not in trial.coordinate_names:
            raise ValueError(f"model coordinate {n!r} (from the trial's {src!r}) is not in "
                             f"trial {trial.name}; it has {list(trial.coordinate_names)}")
        cols.append(trial.coordinate_names.index(src))
        signs.append(sign)
    s = np.array(signs, float)
    tau = None if trial.id_torques is None else trial.id_torques[:, cols] * s
    if tau is not None and np.isnan(tau).all(axis=0).any():
        missing = [cmap[n][0] for n, c in zip(names, np.isnan(tau).all(axis=0)) if c]
        raise ValueError(f"trial {trial.name}'s ID file has no column for {missing}, which "
                         "the model maps (give the ID file of these coordinates, or none: "
                         "then our inverse dynamics gives the torques)")
    return replace(trial, coordinate_names=tuple(names), q=trial.q[:, cols] * s,
                   qdot=trial.qdot[:, cols] * s, qddot=trial.qddot[:, cols] * s, id_torques=tau,
                   in_model_coordinates=True)


def check_in_joint_ranges(q, time, model, tol=1e-3):
    """``ValueError`` if a reference coordinate leaves its model joint's range (rad, m):
    a wrong sign convention or a mapping to the wrong coordinate shows up here."""
    for j in range(model.njnt):
        if not model.jnt_limited[j]:
            continue
        lo, hi = model.jnt_range[j]
        col = q[:, model.jnt_qposadr[j]]
        out = np.flatnonzero((col < lo - tol) | (col > hi + tol))
        if out.size:
            i = int(out[0])
            raise ValueError(
                f"the reference's {model.joint(j).name} leaves the model's joint range "
                f"[{lo:.3f}, {hi:.3f}] in {out.size} of {len(col)} frames (first at t = "
                f"{time[i]:.3f} s: {col[i]:.3f}); check the coordinate's sign and units")


def dof_order(trial, model: mujoco.MjModel) -> np.ndarray:
    """Column of the trial's q for each model dof (model order); error if any is missing."""
    cols = []
    for j in range(model.njnt):
        name = model.joint(j).name
        if name not in trial.coordinate_names:
            raise ValueError(f"model joint {name!r} has no coordinate in trial {trial.name}; "
                             f"it has {trial.coordinate_names}")
        cols.append(trial.coordinate_names.index(name))
    return np.array(cols)


def trial_inverse_dynamics(trial, model: mujoco.MjModel) -> np.ndarray:
    """Generalized forces ``(n_frames, nv)`` that reproduce the trial with its GRF."""
    trial = in_model_coordinates(trial, model)
    cols = dof_order(trial, model)
    bodies = tuple(trial.loads)
    fun = inverse_dynamics(model, bodies)
    n = len(trial.time)
    F = np.stack([trial.loads[b].force @ R_WORLD.T for b in bodies], axis=2)   # n, 3, nb
    P = np.stack([trial.loads[b].point @ R_WORLD.T for b in bodies], axis=2)
    T = np.stack([trial.loads[b].torque @ R_WORLD.T for b in bodies], axis=2)
    mapped = fun.map(n)
    tau = mapped(trial.q[:, cols].T, trial.qdot[:, cols].T, trial.qddot[:, cols].T,
                 np.hstack(list(F)), np.hstack(list(P)), np.hstack(list(T)))
    return np.asarray(tau).T


#: ``GaitTrial.torque_source`` of torques from :func:`with_inverse_dynamics`.
OWN_ID_SOURCE = "mtg_envs inverse dynamics (RNEA on the model with the trial's GRF; no ID file)"


def with_inverse_dynamics(trial, model: mujoco.MjModel):
    """The trial with torques: as it is if it has an OpenSim ID file's, else in the
    model's coordinates with our inverse dynamics on ``model`` as ``id_torques`` (the
    pelvis columns are then the residual forces and moment the GRF leave, N and N m)
    and ``torque_source`` saying so."""
    from dataclasses import replace

    if trial.id_torques is not None:
        return trial
    trial = in_model_coordinates(trial, model)
    return replace(trial, id_torques=trial_inverse_dynamics(trial, model),
                   torque_source=OWN_ID_SOURCE)


def rmse(x, ref, axis=0):
    """Root mean square error over frames (thesis eq. 9)."""
    return np.sqrt(np.mean((np.asarray(x) - np.asarray(ref)) ** 2, axis=axis))


def compare_with_opensim(trial, model: mujoco.MjModel) -> dict:
    """RMSE per coordinate between our ID and the trial's OpenSim ID torques (N m or N)."""
    if trial.id_torques is None:
        raise ValueError(f"trial {trial.name} has no inverse-dynamics file to compare with")
    trial = in_model_coordinates(trial, model)
    cols = dof_order(trial, model)
    ours = trial_inverse_dynamics(trial, model)
    theirs = trial.id_torques[:, cols]
    names = [model.joint(j).name for j in range(model.njnt)]
    return {n: float(e) for n, e in zip(names, rmse(ours, theirs))}
