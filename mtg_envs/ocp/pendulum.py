"""The thesis' predictive pendulum problem (Table 1), torque-driven and MTG-driven.

States ``q, qdot`` (``|q| <= pi/2``, ``|qdot| <= 100``); controls ``qddot``
(``|qddot| <= 100``) and ``M_z`` in [-10, 10] N m (TD) or ``tau_reserve`` in
``[-reserve_limit, reserve_limit]`` (10 N m, the MJCF's ctrlrange, unless an env bounds it
tighter) and the two activations in [0, 1] (MTG). Path constraint: the joint torque of the
MJCF's inverse dynamics (``assets/pendulum.xml``) equals ``M_z`` (TD) or
``tau_MF + tau_ME + tau_reserve`` (MTG, thesis eq. 1-4 with the C2 smoothed fV). Cost:
``0.1 tau^2 + 0.01 qddot^2`` (TD), ``0.1 tau^2 + a_F^2 + a_E^2 + tau_reserve^2`` (MTG),
integrated over time. Start and end at rest at ``q_ini`` and ``q_fin``; the final time
is free in ``[T_MIN, T_MAX]`` s (the thesis bounds it without giving the bounds), or
fixed (``final_time``: the environments' task, whose horizon is fixed).
"""

from __future__ import annotations

import math

import casadi as ca
import mujoco
import numpy as np

from ..assets_path import asset_path
from ..dynamics import inverse_dynamics
from ..envs.pendulum import preset
from ..mtg import PENDULUM, MTGOptions, joint_torques
from . import checks
from .transcription import SCHEMES, Problem, solve

T_MIN, T_MAX = 0.2, 4.0
#: The reserve's bound by default, N m: hinge_reserve's ctrlrange in assets/pendulum_mtg.xml
#: (tests/test_pendulum_expert.py checks that they agree).
RESERVE_LIMIT = 10.0
#: The pendulum's joint range (pendulum_body.xml), rad.
Q_LIMIT = math.pi / 2


#: Initial guesses (final time s, detour amplitude rad): the problem has local optima
#: (a direct move, or a swing through the other side, as the thesis' Figure 17 shows,
#: fast or slow), so :func:`predict` starts from each and keeps the best converged
#: solution. The 3.5 s starts find MTG simulation I's slow swing (cost 0.057, 2.96 s),
#: which the shorter ones miss (0.114, 1.49 s); checked by forward simulation.
STARTS = ((1.0, 0.0), (1.5, 1.0), (1.5, -1.0), (2.5, 1.0), (2.5, -1.0), (3.5, 1.0), (3.5, -1.0))


def build(kind: str, q_ini: float, q_fin: float, intervals: int = 50,
          start=STARTS[0], final_time: float | None = None, mtg_params=PENDULUM,
          time_bounds=(T_MIN, T_MAX), reserve_limit: float = RESERVE_LIMIT) -> Problem:
    model = mujoco.MjModel.from_xml_path(asset_path("pendulum.xml"))
    ID = inverse_dynamics(model)
    q, v, qdd = ca.SX.sym("q"), ca.SX.sym("v"), ca.SX.sym("qdd")
    p = ca.SX.sym("p", 0)
    tau = ID(q, v, qdd)
    x = ca.vertcat(q, v)
    if kind == "TD":
        mz = ca.SX.sym("Mz")
        u = ca.vertcat(qdd, mz)
        g = tau - mz
        L = 0.1 * tau**2 + 0.01 * qdd**2
        ulo, uhi = [-100, -10], [100, 10]
        outputs = {"tau": ca.Function("tau", [x, u, p], [tau])}
        u_guess = lambda s: [0.0, 0.0]  # noqa: E731
    elif kind == "MTG":
        res, a = ca.SX.sym("tau_reserve"), ca.SX.sym("a", 2)
        u = ca.vertcat(qdd, res, a)
        _, tau_mtg = joint_torques(q, v, a, mtg_params.arrays(), MTGOptions(smooth_fv=True))
        g = tau - (tau_mtg[0] + tau_mtg[1] + res)
        L = 0.1 * tau**2 + ca.sumsqr(a) + res**2
        ulo, uhi = [-100, -reserve_limit, 0, 0], [100, reserve_limit, 1, 1]
        outputs = {"tau": ca.Function("tau", [x, u, p], [tau]),
                   "mtg": ca.Function("mtg", [x, u, p], [tau_mtg]),
                   "reserve": ca.Function("reserve", [x, u, p], [res])}
        u_guess = lambda s: [0.0, 0.0, 0.1, 0.1]  # noqa: E731
    else:
        raise ValueError(f"kind must be 'TD' or 'MTG', got {kind!r}")
    lim = float(model.jnt_range[0, 1])
    T0, amp = start
    if final_time is not None:
        T0 = float(final_time)

    def x_guess(s):
        q_s = q_ini + s * (q_fin - q_ini) + amp * math.sin(math.pi * s)
        v_s = ((q_fin - q_ini) + amp * math.pi * math.cos(math.pi * s)) / T0
        return [min(max(q_s, -lim), lim), v_s]

    return Problem(
        f=ca.Function("f", [x, u, p], [ca.vertcat(v, qdd)]),
        g=ca.Function("g", [x, u, p], [g]),
        L=ca.Function("L", [x, u, p], [L]),
        mesh=np.linspace(0, 1, intervals + 1), p_at=None,
        x_bounds=([-lim, -100], [lim, 100]), u_bounds=(ulo, uhi),
        x_guess=x_guess, u_guess=u_guess,
        T=((time_bounds[0], time_bounds[1], min(max(T0, time_bounds[0]), time_bounds[1]))
           if final_time is None else float(final_time)),
        x_initial=[q_ini, 0.0], x_final=[q_fin, 0.0], outputs=outputs)


def predict(kind: str, simulation: str = "I", scheme: str = "hermite-simpson",
            intervals: int = 50, starts=STARTS, final_time: float | None = None,
            q_ini: float | None = None, q_fin: float | None = None, mtg_params=PENDULUM,
            time_bounds=(T_MIN, T_MAX), reserve_limit: float = RESERVE_LIMIT,
            **solver_kwargs):
    """Solve one of the thesis' simulations I-IV (Figure 13) for the TD or MTG model.

    Solved from every initial guess in ``starts``; the converged solution of lowest cost
    is returned (with ``extra["starts"]`` listing each start's status, cost, iterations
    and solve time; ``iterations`` and ``solve_s`` of the returned solution are its own,
    ``extra["total_solve_s"]`` the sum). If no start converges, the best failed one is
    returned with ``success`` False.

    ``final_time`` (s) fixes the horizon instead of leaving it free in ``time_bounds``
    (default ``[T_MIN, T_MAX]``; the starts' time guesses are then unused, their detours
    still differ). ``q_ini``/``q_fin`` (rad) replace the simulation's angles;
    ``mtg_params`` the MTG table (e.g. another ``qdot_max``); ``reserve_limit`` (N m, MTG)
    the reserve's bound (an env's ``reserve_limit``). Every start's solution is
    kept in ``extra["solutions"]`` (same order as ``extra["starts"]``).
    """
    checks.choice("kind", kind, ("TD", "MTG"))
    checks.choice("scheme", scheme, SCHEMES)
    checks.positive_int("intervals", intervals)
    try:
        t_lo, t_hi = (checks.real("time_bounds", t, low=0, low_open=True) for t in time_bounds)
    except (TypeError, ValueError):
        raise ValueError(f"time_bounds must be a pair 0 < T_min < T_max in s, got "
                         f"{time_bounds!r}") from None
    if not t_lo < t_hi:
        raise ValueError(f"time_bounds must have T_min < T_max, got {time_bounds!r}")
    if final_time is not None:
        checks.real("final_time", final_time, low=T_MIN, high=T_MAX)
    starts = list(starts)
    if not starts:
        raise ValueError("starts must hold at least one (T_guess, detour) initial guess")
    for k, st in enumerate(starts):
        if not (isinstance(st, (tuple, list)) and len(st) == 2):
            raise ValueError(f"starts[{k}] must be a pair (T_guess s, detour rad), got {st!r}")
        checks.real(f"starts[{k}] T_guess", st[0], low=0, low_open=True)
        checks.real(f"starts[{k}] detour", st[1])
    checks.solver_options(**{k: v for k, v in solver_kwargs.items()
                             if k in ("tol", "max_iter", "print_level", "linear_solver",
                                      "ipopt_options")})
    reserve_limit = checks.real("reserve_limit", reserve_limit, low=0, low_open=True)
    sim_ini, sim_fin = preset(simulation)
    lim = Q_LIMIT
    q_ini = sim_ini if q_ini is None else checks.real("q_ini", q_ini, low=-lim, high=lim)
    q_fin = sim_fin if q_fin is None else checks.real("q_fin", q_fin, low=-lim, high=lim)
    if final_time is not None:  # only the detours differ between starts
        starts = list({amp: (T, amp) for T, amp in starts}.values())
    tried = []
    for start in starts:
        sol = solve(build(kind, q_ini, q_fin, intervals, start, final_time, mtg_params,
                          (t_lo, t_hi), reserve_limit), scheme=scheme, **solver_kwargs)
        tried.append((start, sol))
    ok = [s for _, s in tried if s.success] or [s for _, s in tried]
    best = min(ok, key=lambda s: s.cost)
    best.extra["simulation"] = simulation
    best.extra["final_time_fixed"] = final_time is not None
    best.extra["q_ini_deg"], best.extra["q_fin_deg"] = math.degrees(q_ini), math.degrees(q_fin)
    best.extra["starts"] = [{"T_guess": st[0], "detour_rad": st[1], **s.summary()}
                            for st, s in tried]
    best.extra["total_solve_s"] = sum(s.solve_s + s.setup_s for _, s in tried)
    best.extra["solutions"] = [s for _, s in tried]
    return best
