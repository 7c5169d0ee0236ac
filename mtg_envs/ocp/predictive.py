"""Predictive walking: half a gait cycle with the smooth contact and no reference motion.

The problem, after OpenSim Moco's predictive ``example2DWalking`` (Moco 1.x, Dembia et
al. 2020, PLoS Comput Biol 16:e1008493):

* dynamics and path constraints: those of the contact tracking
  (:func:`mtg_envs.ocp.tracking.build` with ``grf="contact"``): the smooth contact of
  the MJCF's spheres, pelvis residuals zero, ``tau = ID(q, qdot, qddot, contact)``, and
  for MTG ``tau = tau_MF + tau_ME``;
* horizon: half a gait cycle, from a right heel strike to the left one, its duration
  ``T`` free within ``duration_bounds``;
* symmetry: ``x(T) = mirror(x(0))`` (left and right exchanged: joint angles, their
  velocities, MTG activations), ``pelvis_tx(T) - pelvis_tx(0) = speed T`` (the
  prescribed average speed) and ``pelvis_tx(0)`` fixed;
* cost, per metre travelled: TD ``sum (tau / TAU_REF)^2``, MTG ``sum a^3`` (Moco's
  example: excitations squared per distance), plus a small ``W_QDD sum (qddot /
  QDD_REF)^2`` that keeps the accelerations from chattering on the mesh (MTG also
  ``W_ADOT sum (adot / ADOT_REF)^2``); nothing of the measured motion;
* bounds: the MJCF's joint ranges; pelvis and velocities as in the tracking, widened;
* initial guess: the contact tracking of subject01's half cycle.

The data enter only the guess and the comparison: the predicted half cycle is mirrored
into a full cycle and compared, time-normalised, with subject01's measured right gait
cycle (in the belt's frame: :mod:`mtg_envs.dynamics.belt`). Units: rad, m, s, N, N m.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace

import casadi as ca
import mujoco
import numpy as np

from ..contact.spheres import has_smooth_contact
from ..dynamics.belt import belt_speed
from ..dynamics.trial_id import dof_order, in_model_coordinates
from ..mtg import HAT2D, MTGOptions, load_table
from . import checks
from .tracking import (TABLE_JOINTS, TrackingData, body_weight, build, mtg_guess_from_td,
                       track)
from .transcription import SCHEMES, solve

TAU_REF = 100.0   # N m: a joint torque of this size costs 1
QDD_REF = 50.0    # rad/s^2 (m/s^2)
ADOT_REF = 10.0   # 1/s
W_QDD = 1e-1
W_ADOT = 1e-3
#: Default mesh: 100 intervals over the half cycle, the coarsest the mesh study in
#: docs/contact.md found converged (TD: cost and angles at 100 and 200 agree within 0.1 %
#: and 0.04 deg; at Moco's example's 50 the cost is 38 % higher and the knee stays stiff).
MESH_INTERVALS = 100
#: Default bounds of the half cycle's duration, s (subject01: 0.61 s; Moco's example 0.4-0.6).
DURATION_BOUNDS = (0.4, 0.7)
#: Default widening of the measured angles' ranges into the bounds, rad (10 deg). Moco's
#: example bounds its angles to walking ranges too (e.g. hip flexion -10 to 60 deg).
RANGE_MARGIN = np.radians(10.0)


def mirror_map(names) -> list:
    """For each name, the index of its other side's name (``_r`` <-> ``_l``), or its own."""
    from ..data.trial import _other_side  # the trial's mirroring uses the same rule

    return [names.index(_other_side(n)) if _other_side(n) in names else k
            for k, n in enumerate(names)]


@dataclass
class PredictionResult:
    """A predicted gait and its comparison with the measured cycle.

    ``time``, ``q`` (points, nq; model order), ``grf`` (points, feet, 3; N): the full
    predicted cycle (the half cycle and its mirror); ``q_measured``, ``grf_measured``:
    subject01's cycle at the same fractions of the cycle.
    """

    model: str
    success: bool
    status: str
    iterations: int
    setup_s: float
    solve_s: float
    speed: float
    stride_duration_s: float
    stride_length_m: float
    q_rmse_deg: dict
    pelvis_tilt_rmse_deg: float
    vgrf_peaks_bw: dict
    measured_stride_duration_s: float
    time: np.ndarray
    q: np.ndarray
    grf: np.ndarray
    q_measured: np.ndarray
    grf_measured: np.ndarray
    coordinate_names: tuple
    feet: tuple
    extra: dict = field(default_factory=dict)

    @property
    def mean_q_rmse_deg(self) -> float:
        return float(np.mean(list(self.q_rmse_deg.values())))

    def summary(self) -> dict:
        """The figures of ``results.json`` (no arrays)."""
        return {"model": self.model, "success": self.success, "status": self.status,
                "mean_q_rmse_deg": self.mean_q_rmse_deg, "q_rmse_deg": self.q_rmse_deg,
                "cost": float(self.extra["cost"]) if "cost" in self.extra else None,
                "pelvis_tilt_rmse_deg": self.pelvis_tilt_rmse_deg,
                "solve_s": self.solve_s, "setup_s": self.setup_s,
                "iterations": self.iterations, "speed_m_s": self.speed,
                "stride_duration_s": self.stride_duration_s,
                "measured_stride_duration_s": self.measured_stride_duration_s,
                "stride_length_m": self.stride_length_m, "vgrf_peaks_bw": self.vgrf_peaks_bw}


def check_request(model: mujoco.MjModel, kind, speed, duration_bounds, mesh_intervals, scheme):
    """One clear error for a request the problem cannot meet, before anything is solved."""
    checks.choice("kind", kind, ("TD", "MTG"))
    checks.choice("scheme", scheme, SCHEMES)
    checks.positive_int("mesh_intervals", mesh_intervals)
    if not has_smooth_contact(model):
        raise ValueError("predictive walking needs foot contact spheres: the model declares "
                         "none (<custom><text name=\"smooth_contact_spheres\">; the models of "
                         "`mtg-envs convert-osim` have them)")
    t_min, t_max = (checks.real(n, v, low=0, low_open=True)
                    for n, v in zip(("duration_bounds[0]", "duration_bounds[1]"),
                                    duration_bounds))
    if not t_min < t_max:
        raise ValueError(f"duration bounds contradict each other: min {t_min:g} s is not "
                         f"below max {t_max:g} s")
    checks.real("speed", speed, low=0, low_open=True)
    if speed > 3.0:
        raise ValueError(f"speed {speed:g} m/s is beyond walking (the bounds allow up to "
                         "3 m/s; running needs flight phases this problem does not have)")


def predict(trial, model: mujoco.MjModel, kind="TD", mtg_params=HAT2D, speed=None,
            duration_bounds=DURATION_BOUNDS, mesh_intervals=MESH_INTERVALS,
            scheme="trapezoidal", range_margin=RANGE_MARGIN, passive_and_damping=False,
            guess=None, **solver_kwargs) -> PredictionResult:
    """Predict a symmetric walking cycle; compare it with ``trial``'s right gait cycle.

    ``speed`` (m/s): the average speed over the floor; default the trial's own (its belt
    speed plus its pelvis' mean speed). ``trial`` gives the guess (the contact tracking
    of its first right half cycle) and the measured cycle; not the cost. ``guess``: a
    previous :class:`PredictionResult` of the same model (e.g. on another mesh), or for
    MTG of a TD one (its activations derived from its torques), to start from instead of
    the contact tracking (the problem is not convex: where two guesses
    end in different gaits, the lower ``extra["cost"]`` is the better optimum).
    """
    check_request(model, kind, 1.0 if speed is None else speed, duration_bounds,
                  mesh_intervals, scheme)
    mtg_params = load_table(mtg_params)
    half = trial.half_cycle("calcn_r")
    meas = measured_cycle(trial, model)
    names, tx, v_belt = meas.names, meas.tx, meas.belt_speed
    if speed is None:
        speed = meas.speed
        check_request(model, kind, speed, duration_bounds, mesh_intervals, scheme)

    # the guess: the contact tracking of the half cycle (TD, or MTG warm-started by TD)
    if guess is None:
        tracking = track(half, model, kind, scheme=scheme, grf="contact",
                         mtg_params=mtg_params, mesh_intervals=mesh_intervals,
                         passive_and_damping=passive_and_damping, print_level=0)
        if not tracking.success:
            raise RuntimeError(f"the contact tracking that gives the guess failed "
                               f"({tracking.status}): no prediction attempted")
        start, tracking_deg = tracking.solution, tracking.mean_q_rmse_deg
    elif not isinstance(guess, PredictionResult) or guess.model not in (kind, "TD"):
        raise ValueError(f"guess must be a PredictionResult of a {kind} prediction"
                         + (" or of a TD one" if kind == "MTG" else "") + ", got "
                         f"{getattr(guess, 'model', type(guess).__name__)!r}")
    else:
        start, tracking_deg = guess.extra["solution"], guess.extra["guess_tracking_deg"]
    t_lo, t_hi = duration_bounds
    T_guess = float(np.clip(start.T, t_lo, t_hi))

    data = TrackingData(half.in_belt_frame(v_belt), model, mtg_params)
    opts = MTGOptions(passive=passive_and_damping, damping=passive_and_damping, smooth_fv=True)
    problem = build(data, model, kind, None, opts, mesh_intervals, grf="contact")
    if guess is not None and guess.model != kind:  # an MTG prediction from a TD one
        x_td, u_td = mtg_guess_from_td(start, data, opts, model.nv, problem.f.size1_in(1))
        start = SimpleNamespace(t=start.t, T=start.T, x=x_td, u=u_td)
    nq, nj = model.nv, len(data.joint_dofs)
    nx, nu = problem.f.size1_in(0), problem.f.size1_in(1)
    x, u, p = ca.SX.sym("x", nx), ca.SX.sym("u", nu), ca.SX.sym("p", problem.f.size1_in(2))
    qdd, tau = u[:nq], u[nq:nq + nj]
    L = W_QDD * ca.sumsqr(qdd / QDD_REF)
    if kind == "TD":
        L = L + ca.sumsqr(tau / TAU_REF)
    else:
        na = 2 * len(data.mtgs.joints)
        a, adot = x[2 * nq:2 * nq + na], u[nq + nj:nq + nj + na]
        L = L + ca.sum1(a ** 3) + W_ADOT * ca.sumsqr(adot / ADOT_REF)
    problem.L = ca.Function("L", [x, u, p], [L])
    x0, xT, T = ca.SX.sym("x0", nx), ca.SX.sym("xT", nx), ca.SX.sym("T")
    J = ca.SX.sym("J")
    problem.objective = ca.Function("per_distance", [J, x0, xT, T],
                                    [J / (xT[tx] - x0[tx])])
    # symmetry: x(T) is x(0) with the sides exchanged, moved on by speed T
    perm = mirror_map(names)
    x_perm = perm + [nq + k for k in perm]
    if kind == "MTG":
        joints = list(data.mtgs.joint_names)
        jperm = mirror_map(joints)
        x_perm += [2 * nq + 2 * jperm[k // 2] + k % 2 for k in range(2 * len(joints))]
    target = x0[x_perm]
    target[tx] = x0[tx] + speed * T
    problem.boundary = ca.Function("mirror", [x0, xT, T], [xT - target])
    problem.boundary_scale = np.asarray(problem.x_scale) * 0.1
    problem.T = (t_lo, t_hi, T_guess)
    # bounds: the walking ranges of the angles (the measured cycle's, widened by
    # range_margin; within the MJCF's joint ranges), velocities as the tracking's, the
    # pelvis' travel from its start to speed T
    lo, hi = (np.array(b, float).copy() for b in problem.x_bounds)
    angles = np.array([n not in ("pelvis_tx", "pelvis_ty") for n in names])
    a_lo, a_hi = angle_bounds(meas, model, range_margin)
    lo[:nq] = np.where(angles, a_lo, np.maximum(lo[:nq], a_lo))
    hi[:nq] = np.where(angles, a_hi, np.minimum(hi[:nq], a_hi))
    x_start = start.x[0, tx]
    lo[tx], hi[tx] = x_start - 0.1, x_start + speed * t_hi + 0.1
    problem.x_bounds = (lo, hi)
    x_fixed = np.full(nx, np.nan)
    x_fixed[tx] = x_start
    problem.x_initial = x_fixed
    s_pts = start.t / start.T

    def at(arr, s):
        return np.array([np.interp(s, s_pts, arr[:, i]) for i in range(arr.shape[1])])

    problem.x_guess = lambda s: at(start.x, s)
    problem.u_guess = lambda s: at(start.u, s)
    sol = solve(problem, scheme=scheme, **solver_kwargs)

    grf_half = sol.extra["grf"].reshape(len(sol.t), len(data.bodies), 3)
    cmp = against_measured(meas, sol.t, sol.x[:, :nq], grf_half, tuple(data.bodies), speed,
                           half.threshold, body_weight(model))
    return PredictionResult(
        model=kind, success=sol.success, status=sol.status, iterations=sol.iterations,
        setup_s=sol.setup_s, solve_s=sol.solve_s, speed=float(speed),
        stride_duration_s=2 * sol.T, stride_length_m=2 * speed * sol.T,
        measured_stride_duration_s=meas.duration, coordinate_names=tuple(names), **cmp,
        extra={"guess_tracking_deg": tracking_deg, "half_cycle_s": sol.T,
               "cost": sol.cost, "solution": sol, "body_weight": body_weight(model)})


@dataclass(frozen=True)
class MeasuredCycle:
    """A trial's right gait cycle in the model's coordinates and the belt's frame.

    ``q`` (frames, nq; model order), ``t`` (s from the heel strike), ``speed`` (m/s over
    the belt), ``loads`` (the trial's GRF per foot body, OpenSim axes).
    """

    names: tuple
    tx: int
    t: np.ndarray
    q: np.ndarray
    loads: dict
    speed: float
    belt_speed: float

    @property
    def duration(self) -> float:
        return float(self.t[-1])


def measured_cycle(trial, model: mujoco.MjModel) -> MeasuredCycle:
    """``trial``'s first right gait cycle, what every prediction is compared with."""
    cycle = trial.gait_cycle("calcn_r")
    v_belt = belt_speed(cycle, model)
    measured = in_model_coordinates(cycle.in_belt_frame(v_belt), model)
    names = tuple(model.joint(j).name for j in range(model.njnt))
    tx = names.index("pelvis_tx")
    q = measured.q[:, dof_order(measured, model)]
    t = measured.time - measured.time[0]
    return MeasuredCycle(names, tx, t, q, measured.loads,
                         float((q[-1, tx] - q[0, tx]) / t[-1]), float(v_belt))


def angle_bounds(meas: MeasuredCycle, model: mujoco.MjModel, margin=RANGE_MARGIN):
    """``(lo, hi)`` per model coordinate (rad, m): the angles' measured ranges widened by
    ``margin``, every coordinate within its MJCF joint range (``pelvis_tx`` and
    ``pelvis_ty``: that range only, +-inf where unlimited)."""
    angles = np.array([n not in ("pelvis_tx", "pelvis_ty") for n in meas.names])
    lo = np.where(angles, meas.q.min(0) - margin, -np.inf)
    hi = np.where(angles, meas.q.max(0) + margin, np.inf)
    limited = model.jnt_limited.astype(bool)
    lo[limited] = np.maximum(lo[limited], model.jnt_range[limited, 0])
    hi[limited] = np.minimum(hi[limited], model.jnt_range[limited, 1])
    return lo, hi


def against_measured(meas: MeasuredCycle, t_half, q_half, grf_half, feet, speed, threshold,
                     body_weight) -> dict:
    """A predicted half cycle, mirrored into a full one, against the measured cycle.

    ``t_half`` (s from 0), ``q_half`` (points, nq; model order), ``grf_half`` (points,
    feet, 3; N, model axes) of a half cycle whose end is its start with the sides
    exchanged and ``pelvis_tx`` moved on by ``speed`` times its duration. The full cycle is
    started at its right heel strike (vertical GRF above ``threshold`` N) and compared,
    time-normalised, with ``meas``. Returns :class:`PredictionResult`'s fields ``time``,
    ``q``, ``grf``, ``q_measured``, ``grf_measured``, ``q_rmse_deg``,
    ``pelvis_tilt_rmse_deg``, ``vgrf_peaks_bw``, ``feet``. The same code judges our
    predictions and the anchors' (``baselines/moco_predictive.py``).
    """
    names, tx = list(meas.names), meas.tx
    T = float(t_half[-1] - t_half[0])
    t_half = np.asarray(t_half, float) - t_half[0]
    perm, foot_perm = mirror_map(names), mirror_map(list(feet))
    q2 = q_half[1:, perm].copy()
    q2[:, tx] += speed * T
    time = np.r_[t_half, t_half[1:] + T]
    q_full = np.vstack([q_half, q2])
    grf_full = np.concatenate([grf_half, grf_half[1:, foot_perm]], axis=0)
    # the cycle is periodic: start it at the predicted right heel strike, as the measured
    time, q_full, grf_full = _from_heel_strike(time, q_full, grf_full, tx, speed * 2 * T,
                                               threshold)
    phase = time / time[-1]
    s_meas = meas.t / meas.t[-1]
    q_ref = np.column_stack([np.interp(phase, s_meas, meas.q[:, i])
                             for i in range(len(names))])
    grf_ref = np.stack([np.column_stack([np.interp(phase, s_meas, meas.loads[b].force[:, c])
                                         for c in (0, 1, 2)]) for b in feet], axis=1)
    from ..models.osim_to_mjcf import R_WORLD
    grf_ref = grf_ref @ R_WORLD.T  # OpenSim's axes to the model's
    err = np.degrees(np.sqrt(np.mean((q_full - q_ref) ** 2, axis=0)))
    return {"time": time, "q": q_full, "grf": grf_full, "q_measured": q_ref,
            "grf_measured": grf_ref, "feet": tuple(feet),
            "q_rmse_deg": {j: float(err[names.index(j)]) for j in TABLE_JOINTS},
            "pelvis_tilt_rmse_deg": float(err[names.index("pelvis_tilt")]),
            "vgrf_peaks_bw": {"predicted": _vgrf_peaks(phase, grf_full[:, 0, 2], body_weight),
                              "measured": _vgrf_peaks(phase, grf_ref[:, 0, 2], body_weight)}}


def _vgrf_peaks(phase, fz, body_weight):
    """The first (loading, 0-30 % of the cycle) and second (push-off, 30-65 %) peaks of a
    right-foot vertical GRF, in body weights."""
    return [float(fz[(phase >= lo) & (phase < hi)].max() / body_weight)
            for lo, hi in ((0.0, 0.3), (0.3, 0.65))]


def _from_heel_strike(time, q, grf, tx, advance, threshold):
    """A periodic cycle (last point = first, ``pelvis_tx`` on by ``advance``) rotated to
    start where the right foot's vertical GRF first rises above ``threshold`` N after
    being below it."""
    fz = grf[:, 0, 2]
    up = np.flatnonzero((fz[1:] > threshold) & (fz[:-1] <= threshold))
    if not up.size:
        return time, q, grf
    k = int(up[0] + 1)
    period = time[-1]
    body = slice(0, len(time) - 1)  # one period without the repeated end point
    qb = np.vstack([q[body][k:], q[body][:k] + np.where(np.arange(q.shape[1]) == tx, advance, 0)])
    gb = np.concatenate([grf[body][k:], grf[body][:k]], axis=0)
    tb = np.r_[time[body][k:] - time[k], time[body][:k] + period - time[k]]
    q_end = qb[:1].copy()
    q_end[0, tx] += advance
    return np.r_[tb, period], np.vstack([qb, q_end]), np.concatenate([gb, gb[:1]], axis=0)
