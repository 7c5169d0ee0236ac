"""Tracking of experimental walking with the planar HAT model (thesis Tables 4-6).

Inverse-dynamics formulation, as in the thesis:

* torque-driven (Table 4): states ``q, qdot``; controls ``qddot, tau`` (7 joints);
  path constraints: pelvis residuals ``= 0`` and ``tau = ID(q, qdot, qddot, GRF)``;
  cost ``sum (q - q_exp)^2 + 0.1 sum (tau - tau_exp)^2``. Table 4 prints a third term,
  ``0.01 sum adot^2``, over activation rates the TD model does not have: it is read as
  absent (:data:`TD_WEIGHTS` ``w_qddot = 0``). Reading it as ``0.01 sum qddot^2`` (as in
  Table 5) is ``weights=(1, 0.1, 0.01)``; measured on subject01's full cycle
  (trapezoidal, 73 intervals): 0.31 deg / 2.22 N m as read here, 0.87 deg / 2.85 N m
  with the qddot term (the thesis: 0.59 / 3.29), which trades coordinates for smooth
  accelerations.
* MTG-driven (Table 5): states ``q, qdot, a`` (14 activations); controls
  ``qddot, tau, adot``; path constraints: pelvis residuals ``= 0``, ``tau = ID(...)`` and
  ``tau = tau_MF + tau_ME`` per joint (plus joint damping ``-beta qdot`` when switched
  on). Keeping ``tau`` a control, as Table 5 lists it, rather than substituting the MTG
  torques into the ID constraint, took IPOPT 147 instead of 249 iterations to the same
  optimum (full cycle, cost B). Cost
  ``w1 sum (q - q_exp)^2 + w2 sum (tau - tau_exp)^2 + w3 sum adot^2 + w4 sum qddot^2``
  with the weights of Table 6 (cost functions A-D).

Costs are integrated over time (the Lagrange term GPOPS-II integrates). ``q`` sums over
the thesis' ``q0..q7`` (Table 2: pelvis tilt and the 7 joint angles; the pelvis
translations, named ``x0, y0`` there, are not tracked but bounded), ``tau`` over the 7
joints (N m). Units: the thesis' tables (0.59 deg against 3.29 N m for TD with weights
1 and 0.1) balance only with the angle errors in *degrees* (in radians a 1 deg error
would cost 3e-4, a 1 N m torque error 0.1, and the optimum trades degrees for torque:
measured 4.59 deg / 0.07 N m mean RMSE on the full cycle); angles are therefore weighted
in deg^2. Coordinate RMSEs are against the 6 Hz-filtered IK (the reference tracked; TD:
0.31 deg on the full cycle, 0.42 against the unfiltered IK). The experimental
GRF (unfiltered), ``q_exp`` (6 Hz low-pass) and ``tau_exp`` (OpenSim's ID) are
interpolated linearly at the collocation points. The MTG curves use the C2 smoothed fV
(``smooth_fv=True``) for IPOPT.

Bounds (from the data, tolerance ``q_tol``): each coordinate within its experimental
range widened by 0.35 rad (angles) or 0.2 m (translations), and within the model's joint
range where the MJCF limits the joint (a reference outside it is an error); velocities within the
experimental range widened by 3 rad/s or 1 m/s; ``|qddot| <= 200``, ``|tau| <= 500`` N m,
``0 <= a <= 1``, ``|adot| <= 50`` 1/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import mujoco
import numpy as np

from ..dynamics import inverse_dynamics
from ..dynamics.belt import belt_speed
from ..dynamics.trial_id import (check_in_joint_ranges, dof_order, in_model_coordinates, rmse,
                                 with_inverse_dynamics)
from ..models.osim_to_mjcf import R_WORLD
from ..models.planar import PELVIS, TABLE_JOINTS  # noqa: F401  (the HAT's names, once)
from ..mtg import HAT2D, MTGOptions, activations_for, joint_torques
from . import checks
from .transcription import SCHEMES, Problem, solve

#: Table 6 cost functions: (w1, w2, w3, w4).
COST_FUNCTIONS = {"A": (1.0, 0.1, 0.001, 0.01), "B": (1.0, 1.0, 0.001, 0.01),
                  "C": (1.0, 0.1, 0.01, 0.01), "D": (1.0, 0.1, 0.001, 0.1)}

#: Weight of the GRF tracking term with contact (per (% body weight)^2, so a 10 % BW
#: error of one force component costs what 3.2 deg of one coordinate does).
GRF_WEIGHT = 0.1

#: Table 4 weights of the torque-driven cost: (w_q, w_tau, w_qddot).
TD_WEIGHTS = (1.0, 0.1, 0.0)

#: The cost weights a tracking problem of each kind takes (``weights`` of :func:`track`).
WEIGHT_NAMES = {"TD": ("w_q", "w_tau", "w_qddot"), "MTG": ("w1", "w2", "w3", "w4")}

#: Default mesh density, intervals per second: subject01's 60 Hz frames (one interval
#: per frame there; a 1 kHz trial gets the same density, not 1000 intervals a second).
MESH_DENSITY = 60.0


def default_mesh_intervals(duration_s: float) -> int:
    """The tracking mesh of a window of ``duration_s`` seconds: :data:`MESH_DENSITY`."""
    return max(1, int(round(duration_s * MESH_DENSITY)))


@dataclass
class TrackingResult:
    """A tracking solve and its errors against the experiment (thesis eq. 9).

    Arrays and errors are over all the solution's points (the mesh nodes, and for
    Hermite-Simpson and Radau the points between them), the experiment interpolated there.
    """

    model: str
    solution: object
    q_rmse_deg: dict
    tau_rmse: dict
    q: np.ndarray        # (points, nq) model order
    tau: np.ndarray      # (points, 7) joint torques in model joint order
    q_exp: np.ndarray
    tau_exp: np.ndarray
    time: np.ndarray
    coordinate_names: tuple = ()  # model order: the columns of q
    joint_names: tuple = ()       # the columns of tau
    mtg_torques: np.ndarray | None = None  # (points, 14) flexor/extensor per HAT2D joint
    activations: np.ndarray | None = None
    pelvis_rmse_m: dict | None = None        # pelvis_tx, pelvis_ty RMSE, m
    pelvis_tilt_rmse_deg: float | None = None
    grf: np.ndarray | None = None       # with contact: (points, feet, 3) model GRF, N
    grf_exp: np.ndarray | None = None   # the measured GRF at the same points
    grf_rmse_bw: dict | None = None     # per foot and axis (x, z), % body weight
    ground_speed: float = 0.0           # with contact: the belt's speed of a treadmill trial, m/s
    torque_source: str | None = None    # where tau_exp came from (GaitTrial.torque_source)

    @property
    def success(self) -> bool:
        """Whether the solve converged; the errors of a failed solve are those of
        wherever IPOPT stopped (often the initial guess), not of an optimum."""
        return bool(self.solution.success)

    @property
    def status(self) -> str:
        return self.solution.status

    @property
    def mean_q_rmse_deg(self):
        return float(np.mean(list(self.q_rmse_deg.values())))

    @property
    def mean_tau_rmse(self):
        return float(np.mean(list(self.tau_rmse.values())))

    def summary(self) -> dict:
        return {**self.solution.summary(), "q_rmse_deg": self.q_rmse_deg,
                "tau_rmse_Nm": self.tau_rmse, "mean_q_rmse_deg": self.mean_q_rmse_deg,
                "mean_tau_rmse_Nm": self.mean_tau_rmse, "pelvis_rmse_m": self.pelvis_rmse_m,
                "pelvis_tilt_rmse_deg": self.pelvis_tilt_rmse_deg,
                "grf_rmse_bw": self.grf_rmse_bw, "torque_source": self.torque_source,
                "max_path_residual": float(np.abs(self.solution.extra.get(
                    "path_residual", np.zeros(1))).max())}


class TrackingData:
    """The experimental data of a window, mapped to the model, at any horizon fraction."""

    def __init__(self, cycle, model: mujoco.MjModel, mtgs=HAT2D):
        # the torques tracked (tau_exp): the trial's ID file's, or our ID where it has none
        cycle = with_inverse_dynamics(in_model_coordinates(cycle, model), model)
        self.mtgs = mtgs
        self.cycle = cycle
        cols = dof_order(cycle, model)
        self.names = [model.joint(j).name for j in range(model.njnt)]
        self.joint_dofs = np.array([i for i, n in enumerate(self.names) if n not in PELVIS])
        self.joints = [self.names[i] for i in self.joint_dofs]
        #: for each joint of the MTG table (HAT2D order): its model dof (column of q) and
        #: its column among the joint torques (columns of tau)
        self.hat_dofs = [self.names.index(j) for j in mtgs.joint_names]
        self.hat_tau_cols = [self.joints.index(j) for j in mtgs.joint_names]
        is_tr = np.array([n in ("pelvis_tx", "pelvis_ty") for n in self.names])
        #: cost scale of coordinate errors: deg per rad for the angles q0..q7 of the
        #: thesis' Table 2; the pelvis translations x0, y0 are not among its q (weight 0)
        self.q_scale = np.where(is_tr, 0.0, 180.0 / np.pi)
        self.t = cycle.time - cycle.time[0]
        self.T = float(self.t[-1])
        self.q = cycle.q[:, cols]
        check_in_joint_ranges(self.q, cycle.time, model)
        self.qdot = cycle.qdot[:, cols]
        self.qddot = cycle.qddot[:, cols]
        self.torque_source = cycle.torque_source
        self.tau = cycle.id_torques[:, cols][:, self.joint_dofs]
        self.bodies = tuple(cycle.loads)
        loads = []
        for b in self.bodies:
            ld = cycle.loads[b]
            loads.append(np.hstack([ld.force @ R_WORLD.T, ld.point @ R_WORLD.T,
                                    ld.torque @ R_WORLD.T]))
        self.loads = np.stack(loads, axis=1)  # (n, nb, 9)

    def interp(self, arr, s):
        tt = s * self.T
        flat = arr.reshape(len(self.t), -1)
        return np.array([np.interp(tt, self.t, flat[:, i]) for i in range(flat.shape[1])])

    def p_at(self, s):
        """[F (3 x nb), P, T column-major, q_exp (nq), tau_exp (7)] at fraction s."""
        ld = self.interp(self.loads, s).reshape(len(self.bodies), 9)
        F, P, T = ld[:, 0:3].T, ld[:, 3:6].T, ld[:, 6:9].T
        return np.concatenate([F.ravel(order="F"), P.ravel(order="F"), T.ravel(order="F"),
                               self.interp(self.q, s), self.interp(self.tau, s)])


def body_weight(model: mujoco.MjModel) -> float:
    """The model's weight, N (total mass times |g|)."""
    return float(model.body_mass.sum() * np.linalg.norm(model.opt.gravity))


def contact_loads(model: mujoco.MjModel, feet, q, qdot):
    """The smooth contact's loads on the model at symbolic ``q, qdot``.

    Returns ``(foot_grf, F, P, bodies)``: per body of ``feet`` (the bodies the measured
    GRF act on, e.g. ``calcn_r``) the sum of the forces of the spheres on it or its
    descendants (``3 x len(feet)``, world frame), and each sphere's force, point and
    body for the inverse dynamics.
    """
    from ..contact import contact_function, read_spheres

    sph = read_spheres(model)
    F, P, _ = contact_function(model, sph)(q, qdot)
    foot_ids = [model.body(f).id for f in feet]
    cols = []
    for k, b in enumerate(sph.body_ids):
        chain = [b]
        while chain[-1] > 0:
            chain.append(int(model.body_parentid[chain[-1]]))
        owner = [f for f in foot_ids if f in chain]
        if len(owner) != 1:
            raise ValueError(f"contact sphere {sph.names[k]!r} is not on exactly one of the "
                             f"loaded feet {list(feet)}")
        cols.append(foot_ids.index(owner[0]))
    foot_grf = ca.horzcat(*[sum((F[:, k] for k, c in enumerate(cols) if c == j),
                                ca.SX.zeros(3)) for j in range(len(feet))])
    return foot_grf, F, P, sph.body_names


def _split_p(p, nb, nq):
    F = ca.reshape(p[0:3 * nb], 3, nb)
    P = ca.reshape(p[3 * nb:6 * nb], 3, nb)
    T = ca.reshape(p[6 * nb:9 * nb], 3, nb)
    q_exp = p[9 * nb:9 * nb + nq]
    tau_exp = p[9 * nb + nq:]
    return F, P, T, q_exp, tau_exp


def build(data: TrackingData, model: mujoco.MjModel, kind="TD", weights=None,
          options: MTGOptions = MTGOptions(smooth_fv=True), mesh_intervals=None,
          reserve_weight=None, grf="prescribed", grf_weight=GRF_WEIGHT,
          excitation_bounds=False, excitation_margin=0.0) -> Problem:
    """The tracking Problem (``kind`` "TD" or "MTG").

    ``excitation_bounds`` (MTG only; not in the thesis, whose activation rates are only
    bounded by 50 1/s): the activation rates that first-order activation dynamics with
    excitations in [0, 1] can reach, ``-a / tau_deact <= adot <= (1 - a) / tau_act``
    (the envs' activation dynamics, :func:`mtg_envs.mtg.activation_rate`), as equality
    constraints with non-negative slack controls; an optimum an env can then follow.
    ``excitation_margin`` ``m`` (with ``excitation_bounds``) narrows the excitations to
    ``[m, 1 - m]``: the nominal of a feedback controller then leaves it ``m`` of
    excitation each way to correct with (:mod:`mtg_envs.control`; not in the thesis).

    ``reserve_weight`` (MTG only; not in the thesis, whose MTG problem has no reserve):
    add a reserve torque per joint (|tau_r| <= 500 N m) to the MTG torques, penalised by
    ``reserve_weight * sum tau_r^2`` in the cost.

    ``grf``: ``"prescribed"`` (the thesis: the measured GRF are loads of the inverse
    dynamics) or ``"contact"``: the model's contact spheres push on it through the
    smooth contact law (:mod:`mtg_envs.contact`, the env's), the pelvis residuals are
    still zero, and the measured GRF are tracked instead, ``grf_weight * sum (100
    (F - F_exp) / BW)^2`` over each foot's fore-aft and vertical force (% body weight).
    """
    checks.choice("grf", grf, ("prescribed", "contact"))
    nq = model.nv
    nb = len(data.bodies)
    nj = len(data.joint_dofs)
    q, v, qdd = ca.SX.sym("q", nq), ca.SX.sym("v", nq), ca.SX.sym("qdd", nq)
    p = ca.SX.sym("p", 9 * nb + nq + nj)
    F, P, T, q_exp, tau_exp = _split_p(p, nb, nq)
    outputs = {}
    if grf == "prescribed":
        tau_id = inverse_dynamics(model, data.bodies)(q, v, qdd, F, P, T)
        L_grf = 0
    else:
        foot_grf, F_c, P_c, bodies = contact_loads(model, data.bodies, q, v)
        tau_id = inverse_dynamics(model, bodies)(q, v, qdd, F_c, P_c, ca.SX.zeros(F_c.shape))
        dgrf = (foot_grf - F)[[0, 2], :] * (100.0 / body_weight(model))
        L_grf = grf_weight * ca.sumsqr(dgrf)
    pelvis = [i for i in range(nq) if i not in data.joint_dofs]
    # coordinate errors in the thesis' units: degrees, over q0..q7 (Table 2); with
    # contact the pelvis translations are free to drift (nothing prescribes them), so
    # they are tracked too, in cm (1 cm costs what 1 deg does)
    q_scale = data.q_scale.copy()
    if grf == "contact":
        q_scale[[data.names.index(n) for n in ("pelvis_tx", "pelvis_ty")]] = 100.0
    dq = (q - q_exp) * ca.DM(q_scale)
    tau = ca.SX.sym("tau", nj)  # joint torques, a control of both models (Tables 4, 5)
    dtau = tau - tau_exp
    # f_residual = 0 and tau = tau_IDA
    g_id = ca.vertcat(tau_id[pelvis], tau_id[data.joint_dofs.tolist()] - tau)
    if kind == "TD":
        x, u = ca.vertcat(q, v), ca.vertcat(qdd, tau)
        xdot = ca.vertcat(v, qdd)
        g = g_id
        w_q, w_tau, w_qdd = weights or TD_WEIGHTS
        L = w_q * ca.sumsqr(dq) + w_tau * ca.sumsqr(dtau) + w_qdd * ca.sumsqr(qdd)
    elif kind == "MTG":
        w1, w2, w3, w4 = weights or COST_FUNCTIONS["B"]
        na = 2 * len(data.mtgs.joints)
        a, adot = ca.SX.sym("a", na), ca.SX.sym("adot", na)
        reserve = ca.SX.sym("reserve", nj if reserve_weight is not None else 0)
        x, u = ca.vertcat(q, v, a), ca.vertcat(qdd, tau, adot, reserve)
        xdot = ca.vertcat(v, qdd, adot)
        # HAT2D joint order -> model dofs
        tau_hat, tau_mtg = joint_torques(q[data.hat_dofs, 0], v[data.hat_dofs, 0], a,
                                         data.mtgs.arrays(), options)
        tau_model = ca.SX.zeros(nj)
        for k, c in enumerate(data.hat_tau_cols):
            tau_model[c] = tau_hat[k]
        if reserve_weight is not None:
            tau_model = tau_model + reserve
        g = ca.vertcat(g_id, tau - tau_model)  # and tau = tau_MF + tau_ME
        if excitation_bounds:  # m <= a + tau adot <= 1 - m, tau the rise or decay constant
            slack = ca.SX.sym("slack", 2 * na)
            u = ca.vertcat(u, slack)
            t_act = ca.DM(np.broadcast_to(data.mtgs.tau_act, (na,)).astype(float))
            t_deact = ca.DM(np.broadcast_to(data.mtgs.tau_deact, (na,)).astype(float))
            m = float(excitation_margin)
            g = ca.vertcat(g, (1 - m - a) - t_act * adot - slack[:na],
                           (a - m) + t_deact * adot - slack[na:])
        L = w1 * ca.sumsqr(dq) + w2 * ca.sumsqr(dtau) + w3 * ca.sumsqr(adot) + w4 * ca.sumsqr(qdd)
        if reserve_weight is not None:
            L = L + reserve_weight * ca.sumsqr(reserve)
        outputs["mtg"] = ca.Function("mtg", [x, u, p], [tau_mtg])
    else:
        raise ValueError(f"kind must be 'TD' or 'MTG', got {kind!r}")
    L = L + L_grf
    if grf == "contact":
        outputs["grf"] = ca.Function("grf", [x, u, p], [ca.vec(foot_grf)])
    outputs["tau"] = ca.Function("tau", [x, u, p], [tau])
    f = ca.Function("f", [x, u, p], [xdot])
    gf = ca.Function("g", [x, u, p], [g])
    Lf = ca.Function("L", [x, u, p], [L])

    # bounds from the data
    is_tr = np.array([n in ("pelvis_tx", "pelvis_ty") for n in data.names])
    q_tol = np.where(is_tr, 0.2, 0.35)
    v_tol = np.where(is_tr, 1.0, 3.0)
    lo, hi = data.q.min(0) - q_tol, data.q.max(0) + q_tol
    limited = model.jnt_limited.astype(bool)
    lo[limited] = np.maximum(lo[limited], model.jnt_range[limited, 0])  # the joint ranges
    hi[limited] = np.minimum(hi[limited], model.jnt_range[limited, 1])
    xlo = [lo, data.qdot.min(0) - v_tol]
    xhi = [hi, data.qdot.max(0) + v_tol]
    ulo, uhi = [np.full(nq, -200.0), np.full(nj, -500.0)], [np.full(nq, 200.0), np.full(nj, 500.0)]
    if kind == "MTG":
        xlo.append(np.zeros(na))
        xhi.append(np.ones(na))
        ulo.append(np.full(na, -50.0))
        uhi.append(np.full(na, 50.0))
        if reserve_weight is not None:
            ulo.append(np.full(nj, -500.0))
            uhi.append(np.full(nj, 500.0))
        if excitation_bounds:
            ulo.append(np.zeros(2 * na))
            uhi.append(np.full(2 * na, 5.0))
    guess_a = _activation_guess(data, options) if kind == "MTG" else None

    def x_guess(s):
        parts = [data.interp(data.q, s), data.interp(data.qdot, s)]
        if guess_a is not None:
            parts.append(data.interp(guess_a, s))
        return np.concatenate(parts)

    def u_guess(s):
        parts = [data.interp(data.qddot, s), data.interp(data.tau, s)]
        if kind == "MTG":
            parts.append(np.zeros(na + (nj if reserve_weight is not None else 0)))
            if excitation_bounds:  # the slacks at adot = 0
                a_s = data.interp(guess_a, s)
                parts += [1.0 - excitation_margin - a_s, a_s - excitation_margin]
        return np.concatenate(parts)

    n_int = mesh_intervals or default_mesh_intervals(data.T)
    mesh = np.linspace(0.0, 1.0, n_int + 1)
    # typical magnitudes (IPOPT sees scaled variables): coordinates 1, velocities 5,
    # activations 1, accelerations 50, torques 100, activation rates 10; path
    # constraints (N, N m) 100. Measured on the full cycle, MTG cost B (before tau was
    # a control): 311 instead of 378 iterations, the same optimum within 0.1 deg / 0.1 N m.
    n_x, n_u = f.size1_in(0), f.size1_in(1)
    x_scale = np.r_[np.ones(nq), np.full(nq, 5.0), np.ones(n_x - 2 * nq)]
    u_scale = np.r_[np.full(nq, 50.0), np.full(nj, 100.0), np.full(n_u - nq - nj, 10.0)]
    g_scale = np.full(gf.size1_out(0), 100.0)
    if kind == "MTG" and reserve_weight is not None:
        u_scale[nq + nj + na:nq + nj + na + nj] = 100.0
    if kind == "MTG" and excitation_bounds:
        u_scale[-2 * na:] = 1.0
        g_scale[-2 * na:] = 1.0
    return Problem(f=f, g=gf, L=Lf, mesh=mesh, p_at=data.p_at,
                   x_bounds=(np.concatenate(xlo), np.concatenate(xhi)),
                   u_bounds=(np.concatenate(ulo), np.concatenate(uhi)),
                   x_guess=x_guess, u_guess=u_guess, T=data.T, outputs=outputs,
                   x_scale=x_scale, u_scale=u_scale, g_scale=g_scale)


def _activation_guess(data, options, q=None, qdot=None, tau=None):
    """Activations that give ``tau`` on the states ``q, qdot`` (one MTG per sign).

    Defaults: the experimental states and ID torques (rows = data frames).
    """
    q = data.q if q is None else q
    qdot = data.qdot if qdot is None else qdot
    tau = data.tau if tau is None else tau
    P = data.mtgs.arrays()
    out = np.array([activations_for(q[i, data.hat_dofs], qdot[i, data.hat_dofs],
                                    tau[i, data.hat_tau_cols], P, options)
                    for i in range(len(q))])
    return np.clip(out, 0.01, 1.0)  # a small floor keeps every MTG's gradient alive


def _warm_start_from_td(problem, data, model, cycle, options, scheme, mesh_intervals,
                        grf="prescribed", grf_weight=GRF_WEIGHT):
    """Initial guess of an MTG problem: the TD optimum (dynamically consistent) and the
    activations that reproduce its torques; measured to cut IPOPT's iterations by half."""
    td = track(cycle, model, "TD", scheme=scheme, mesh_intervals=mesh_intervals,
               warm_start=False, grf=grf, grf_weight=grf_weight).solution
    if not td.success:
        return  # keep the data guess
    x, u = mtg_guess_from_td(td, data, options, model.nv, problem.u_bounds[0].size)
    s_pts = td.t / data.T

    def at(arr, s):
        return np.array([np.interp(s, s_pts, arr[:, i]) for i in range(arr.shape[1])])

    problem.x_guess = lambda s: at(x, s)
    problem.u_guess = lambda s: at(u, s)


def mtg_guess_from_td(td, data, options, nq: int, n_u: int):
    """States and controls ``(x, u)`` of an MTG problem at a TD solution's points: its
    states and the activations that give its torques on them (:func:`_activation_guess`;
    TD controls are qddot, tau), its controls, and zeros for the rest of the ``n_u``
    controls (activation rates, reserves)."""
    acts = _activation_guess(data, options, td.x[:, :nq], td.x[:, nq:2 * nq], td.u[:, nq:])
    u = np.hstack([td.u, np.zeros((len(td.t), n_u - td.u.shape[1]))])
    return np.hstack([td.x, acts]), u


def _make_periodic(problem, tx: int, advance: float) -> None:
    """Constrain ``x(T) = x(0)``, but the forward position ``tx``: ``x_tx(T) = x_tx(0) +
    advance``."""
    nx = len(problem.x_scale)
    x0, xT, T = ca.SX.sym("x0", nx), ca.SX.sym("xT", nx), ca.SX.sym("T")
    gap = xT - x0
    gap[tx] -= advance
    problem.boundary = ca.Function("periodic", [x0, xT, T], [gap])
    problem.boundary_scale = np.asarray(problem.x_scale, float) * 0.1


def track(cycle, model: mujoco.MjModel, kind="TD", cost="B", passive_and_damping=False,
          scheme="trapezoidal", mesh_intervals=None, warm_start=True, reserve_weight=None,
          weights=None, mtg_params=HAT2D, grf="prescribed", grf_weight=GRF_WEIGHT,
          periodic=False, excitation_bounds=False, excitation_margin=0.0,
          **solver_kwargs) -> TrackingResult:
    """Solve one tracking study and compute its RMSE against the experiment.

    ``grf``: ``"prescribed"`` (measured GRF as loads, the thesis) or ``"contact"`` (the
    smooth contact model, GRF tracked with ``grf_weight``; see :func:`build`).

    ``weights`` overrides the cost weights: ``(w_q, w_tau, w_qddot)`` for TD (default
    Table 4, :data:`TD_WEIGHTS`), ``(w1, w2, w3, w4)`` for MTG (default Table 6's ``cost``).

    ``warm_start`` (MTG only): start from the TD optimum instead of the raw data. The
    TD solve's time is not included in the MTG solution's statistics.

    ``excitation_bounds``, ``excitation_margin`` (MTG): see :func:`build`.

    ``periodic``: the final state equals the initial one (pelvis_tx moved on by the
    measured cycle's advance, in the frame the OCP solves in), so the solution can be repeated cycle after cycle: the
    nominal of a feedback controller (:mod:`mtg_envs.control`). A measured cycle is not
    exactly periodic (subject01's ends up to 6 deg from its start), so its optimum,
    repeated, jumps at every wrap.
    """
    checks.choice("kind", kind, ("TD", "MTG"))
    checks.choice("cost", cost, sorted(COST_FUNCTIONS))
    checks.choice("scheme", scheme, SCHEMES)
    if mesh_intervals is not None:
        checks.positive_int("mesh_intervals", mesh_intervals)
    if reserve_weight is not None:
        if kind != "MTG":
            raise ValueError("reserve_weight applies to MTG tracking only")
        checks.real("reserve_weight", reserve_weight, low=0, low_open=True)
    if weights is not None:
        n = len(WEIGHT_NAMES[kind])
        if len(weights) != n:
            raise ValueError(f"weights of {kind} tracking are {n} numbers, got {len(weights)}")
        for k, w in enumerate(weights):
            checks.real(f"weights[{k}]", w, low=0)
    checks.solver_options(**{k: v for k, v in solver_kwargs.items()
                             if k in ("tol", "max_iter", "print_level", "linear_solver",
                                      "ipopt_options")})
    from ..mtg import load_table

    mtg_params = load_table(mtg_params)
    belt = 0.0
    if grf == "contact":  # the floor is static: a treadmill trial goes to the belt's frame
        belt = belt_speed(cycle, model)
        cycle = cycle.in_belt_frame(belt)
    data = TrackingData(cycle, model, mtg_params)
    opts = MTGOptions(passive=passive_and_damping, damping=passive_and_damping, smooth_fv=True)
    if weights is None and kind == "MTG":
        weights = COST_FUNCTIONS[cost]
    checks.real("grf_weight", grf_weight, low=0)
    if excitation_bounds and kind != "MTG":
        raise ValueError("excitation_bounds applies to MTG tracking only")
    checks.real("excitation_margin", excitation_margin, low=0, high=0.5, high_open=True)
    if excitation_margin and not excitation_bounds:
        raise ValueError("excitation_margin needs excitation_bounds=True")
    problem = build(data, model, kind, weights, opts, mesh_intervals, reserve_weight, grf,
                    grf_weight, excitation_bounds, excitation_margin)
    if kind == "MTG" and warm_start:
        _warm_start_from_td(problem, data, model, cycle, opts, scheme, mesh_intervals, grf,
                            grf_weight)
    if periodic:  # the cycle repeats, pelvis_tx moved on by the measured cycle's advance
        tx = data.names.index("pelvis_tx")
        _make_periodic(problem, tx, float(data.q[-1, tx] - data.q[0, tx]))
    sol = solve(problem, scheme=scheme, **solver_kwargs)
    t = sol.t  # every point of the solution
    nq = model.nv
    q = sol.x[:, :nq]
    tau = sol.extra["tau"]
    q_exp = np.array([data.interp(data.q, s) for s in t / data.T])
    tau_exp = np.array([data.interp(data.tau, s) for s in t / data.T])
    q_err = np.degrees(rmse(q, q_exp))
    tau_err = rmse(tau, tau_exp)
    q_rmse = {j: float(q_err[data.names.index(j)]) for j in TABLE_JOINTS}
    tau_rmse = {j: float(tau_err[data.joints.index(j)]) for j in TABLE_JOINTS}
    pelvis = {n: float(np.radians(q_err[data.names.index(n)]))  # q_err is in deg
              for n in ("pelvis_tx", "pelvis_ty") if n in data.names}
    pelvis_tilt = float(q_err[data.names.index("pelvis_tilt")]) \
        if "pelvis_tilt" in data.names else None
    res = TrackingResult(model=kind, solution=sol, q_rmse_deg=q_rmse, tau_rmse=tau_rmse, q=q,
                         tau=tau, q_exp=q_exp, tau_exp=tau_exp, time=t,
                         coordinate_names=tuple(data.names), joint_names=tuple(data.joints),
                         pelvis_rmse_m=pelvis, pelvis_tilt_rmse_deg=pelvis_tilt,
                         torque_source=data.torque_source)
    if kind == "MTG":
        res.mtg_torques = sol.extra["mtg"]
        res.activations = sol.x[:, 2 * nq:]
    if grf == "contact":
        nb = len(data.bodies)
        res.grf = sol.extra["grf"].reshape(len(t), nb, 3)
        res.grf_exp = np.array([data.interp(data.loads, si).reshape(nb, 9)[:, :3] for si in t / data.T])
        err = 100.0 * rmse(res.grf, res.grf_exp) / body_weight(model)   # (nb, 3)
        res.ground_speed = belt
        res.grf_rmse_bw = {f"{b}_{axis}": float(err[i, c]) for i, b in enumerate(data.bodies)
                           for c, axis in ((0, "x"), (2, "z"))}
    return res


def capacity_shortfall(data: TrackingData, options: MTGOptions = MTGOptions(smooth_fv=True)):
    """Where the MTGs cannot produce the experimental torques on the experimental motion:
    :func:`mtg_envs.mtg.identify.shortfall` (the one capacity check) on the data's
    frames, at full activation. What the tracking must trade coordinates for."""
    from ..mtg.identify import TorqueSamples, shortfall

    mtgs = data.mtgs
    samples = TorqueSamples.from_model_coordinates(
        mtgs, data.q[:, data.hat_dofs], data.qdot[:, data.hat_dofs],
        data.tau[:, list(data.hat_tau_cols)])
    return shortfall(samples, mtgs, 1.0, options.smooth_fv)
