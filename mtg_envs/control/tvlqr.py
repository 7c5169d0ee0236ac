"""Time-varying LQR around the contact-consistent tracking optimum, in a gait env.

:class:`CycleLQR` is a state-feedback controller for the gait envs (a model-based
baseline beside the RL agents, in the same dynamics): around the tracking OCP's
solution of the env's own reference cycle on the env's own ground
(:func:`mtg_envs.rl.feedforward.tracking_ocp`), sampled on the env's step grid as a
nominal state ``x_k`` and action ``u_k`` per reference frame ``k``, it acts

    u = clip(u_k - K_k (x - x_k))

(the clip in the metric of the one-step cost, :func:`box_projection`) with ``x`` the
simulator's full state (:mod:`mtg_envs.control.linearize`; not the
observation) and ``x_k``'s pelvis_tx carried over by the cycles walked, as the env's
reference is. ``K_k`` are the gains of the periodic discrete Riccati equation of the
env's step linearised at ``(x_k, u_k)`` (:func:`periodic_lqr`), with the cost
``sum dx' Q dx + du' R du`` per step.

Sampling: ``x_k`` at ``k dt`` and ``u_k`` at ``(k + 1/2) dt`` (an env step holds its
action for ``dt``; the midpoint is the hold's second-order match of the OCP's
piecewise-linear controls).

``lookahead`` (default) corrects each action by one step of the env's own dynamics
linearised at the actual state, with the Riccati cost-to-go as the cost of the state it
leads to (a one-step model-predictive control): the nominal's gains alone fail in the
first steps after a reset, whose state (the measured pose, plus noise) puts the feet
into the ground up to 1-2 cm deeper or shallower than the contact-consistent nominal.
"""

from __future__ import annotations

import time

import numpy as np

from .linearize import get_state, linearize, set_state, transition


def periodic_lqr(A, B, Q, R, tol: float = 1e-8, max_sweeps: int = 50):
    """Gains of the periodic discrete-time LQR problem.

    Args:
        A, B: ``(N, n, n)`` and ``(N, n, m)`` one-step linearisations ``x_{k+1} = A_k x_k
            + B_k u_k`` over one period of ``N`` steps (step ``N - 1`` leads to step 0).
        Q, R: ``(n, n)`` and ``(m, m)`` state and control weights (or per step ``(N, ...)``).
        tol: relative change of the cost-to-go at step 0 between two backward sweeps
            over the period that ends the iteration.
    Returns:
        ``(K, P, H, sweeps)``: gains ``(N, m, n)`` (``u_k = -K_k x_k``), the periodic
        cost-to-go ``(N, n, n)``, the Hessians ``R_k + B_k' P_{k+1} B_k`` of the one-step
        cost in ``u`` ``(N, m, m)`` and the sweeps the Riccati recursion needed.
    Raises ``RuntimeError`` if it has not converged after ``max_sweeps`` sweeps.
    """
    A, B = np.asarray(A, float), np.asarray(B, float)
    N, n, m = B.shape
    Q = np.broadcast_to(np.asarray(Q, float), (N, n, n))
    R = np.broadcast_to(np.asarray(R, float), (N, m, m))
    K = np.zeros((N, m, n))
    P = np.zeros((N, n, n))
    H = np.zeros((N, m, m))
    P_next = np.array(Q[0])  # cost-to-go at step N = step 0 of the next period
    P0 = None  # step 0's cost-to-go after the previous sweep
    for sweep in range(1, max_sweeps + 1):
        for k in range(N - 1, -1, -1):
            BtP = B[k].T @ P_next
            H[k] = R[k] + BtP @ B[k]
            K[k] = np.linalg.solve(H[k], BtP @ A[k])
            Acl = A[k] - B[k] @ K[k]
            Pk = Q[k] + A[k].T @ P_next @ Acl
            P[k] = P_next = 0.5 * (Pk + Pk.T)
        if P0 is not None and np.linalg.norm(P[0] - P0) <= tol * np.linalg.norm(P[0]):
            return K, P, H, sweep
        P0 = P[0].copy()
    raise RuntimeError(f"the periodic Riccati recursion did not converge in {max_sweeps} "
                       "sweeps: the linearised cycle is not stabilisable with these weights")


#: Default state weights, per unit: 1/(tolerated error)^2.
#: Chosen on seeds 200-219 (GaitTrackTorque-v1, without the lookahead) and 200-209
#: (GaitTrackMTG-v1, fitted table); ``mtg-envs control-gait`` reports on seeds 1000 on.
DEFAULT_TOLERANCE = {"angle": np.radians(8.0), "pelvis_position": 0.02, "angular_rate": 2.0,
                     "pelvis_rate": 0.2, "pelvis_tx": 0.2, "activation": 1.0}
#: Default action tolerance (fraction of each action's half range) per actuation, chosen
#: as above: the fitted MTGs need the looser 0.4 (0.2: 8 of 10 full, 0.1: 5 of 10).
DEFAULT_ACTION_TOLERANCE = {"TD": 0.2, "MTG": 0.4}


class NominalCycleError(RuntimeError):
    """The tracking OCP that gives :class:`CycleLQR` its nominal cycle did not solve."""


class CycleLQR:
    """Periodic time-varying LQR around a nominal cycle of a gait env (module doc).

    Args:
        env: the gait env the controller drives (its unwrapped state is read each call).
        nominal_x: ``(N, n)`` nominal states per reference frame (:func:`get_state` layout).
        nominal_u: ``(N, m)`` nominal actions (env units).
        tolerance: dict overriding :data:`DEFAULT_TOLERANCE` (state error per unit that
            costs as much as an action error of ``action_tolerance``).
        action_tolerance: action error per unit of the action's half range (default
            :data:`DEFAULT_ACTION_TOLERANCE` of the env's actuation).
    Build one with :meth:`from_ocp`; :attr:`stats` holds the time spent and the sweeps.
    """

    def __init__(self, env, nominal_x, nominal_u, tolerance=None, action_tolerance=None,
                 lookahead: bool = True):
        base = env.unwrapped
        self.env = env
        self.x_nom = np.asarray(nominal_x, float)
        self.u_nom = np.asarray(nominal_u, float)
        N = base.steps_per_cycle
        if self.x_nom.shape[0] != N or self.u_nom.shape[0] != N:
            raise ValueError(f"the nominal needs one row per reference frame ({N}), got "
                             f"{self.x_nom.shape[0]} states and {self.u_nom.shape[0]} actions")
        tol = {**DEFAULT_TOLERANCE, **(tolerance or {})}
        if action_tolerance is None:
            action_tolerance = DEFAULT_ACTION_TOLERANCE["MTG" if base.n_mtg else "TD"]
        self._low, self._high = base._action_low, base._action_high
        self.lookahead = bool(lookahead)
        t0 = time.perf_counter()
        saved = get_state(env)
        A = np.empty((N, self.x_nom.shape[1], self.x_nom.shape[1]))
        B = np.empty((N, self.x_nom.shape[1], self.u_nom.shape[1]))
        for k in range(N):
            A[k], B[k] = linearize(env, self.x_nom[k], self.u_nom[k])
        set_state(env, saved)
        t1 = time.perf_counter()
        Q = np.diag(1.0 / self._state_tolerance(base, tol) ** 2)
        R = np.diag(1.0 / (action_tolerance * (self._high - self._low) / 2) ** 2)
        self.R = R
        self.K, self.P, self.H, sweeps = periodic_lqr(A, B, Q, R)
        self.stats = {"linearize_s": t1 - t0, "riccati_s": time.perf_counter() - t1,
                      "riccati_sweeps": sweeps, "frames": N}

    @staticmethod
    def _state_tolerance(base, tol):
        m = base.model
        names = [m.joint(j).name for j in range(m.njnt)]
        pos = np.array([tol["pelvis_tx"] if n == "pelvis_tx" else
                        tol["pelvis_position"] if n == "pelvis_ty" else tol["angle"]
                        for n in names])
        vel = np.array([tol["pelvis_rate"] if n in ("pelvis_tx", "pelvis_ty")
                        else tol["angular_rate"] for n in names])
        return np.concatenate([pos, vel, np.full(base.n_mtg, tol["activation"])])

    @classmethod
    def from_ocp(cls, env, result=None, excitation_margin: float = 0.0, ocp_weights=None,
                 **kwargs):
        """The controller around the env's tracking OCP solution (solved if not given:
        :func:`~mtg_envs.rl.feedforward.tracking_ocp`, periodic, so that the nominal
        repeats without a jump, and for MTGs with activation dynamics with the
        activation rates those dynamics can follow, their excitations in
        ``[excitation_margin, 1 - excitation_margin]``: the headroom the feedback has
        around a nominal that would otherwise sit at an excitation bound, 0 or 1).
        ``ocp_weights``: that OCP's cost weights (``weights`` of
        :func:`~mtg_envs.rl.feedforward.tracking_ocp`; None: its default)."""
        from ..rl.feedforward import ocp_nominal, tracking_ocp

        if result is not None and ocp_weights is not None:
            raise ValueError("ocp_weights are the weights of the OCP from_ocp solves; the "
                             "result given was solved with its own")
        t0 = time.perf_counter()
        if result is None:
            act = env.unwrapped.actuation
            dynamics = bool(act is not None and act.activation_dynamics)
            if excitation_margin and not dynamics:
                raise ValueError("excitation_margin needs an MTG env with activation dynamics")
            result = tracking_ocp(env, periodic=True, excitation_bounds=dynamics,
                                  excitation_margin=excitation_margin, weights=ocp_weights)
        if not result.success:
            raise NominalCycleError(
                f"the periodic contact-tracking OCP of {env.spec.id if env.spec else 'the env'}"
                f"'s cycle failed ({result.status}): no nominal cycle for the TVLQR")
        ocp_s = time.perf_counter() - t0
        x, u = ocp_nominal(env, result)
        ctrl = cls(env, x, u, **kwargs)
        ctrl.stats["ocp_s"] = ocp_s
        ctrl.result = result
        return ctrl

    def nominal(self, ahead: int = 0):
        """The nominal state and action ``ahead`` steps after the env's current step,
        and their reference frame."""
        base = self.env.unwrapped
        i, cycles = base.ref.index(base._step_index + ahead)
        x = self.x_nom[i].copy()
        x[base.ref.tx_index] += cycles * base.ref.advance
        return x, self.u_nom[i], i

    def __call__(self, obs=None):
        """The action for the env's current state (``obs`` is not used)."""
        x_ref, u_ref, i = self.nominal()
        x = get_state(self.env)
        u = box_projection(u_ref - self.K[i] @ (x - x_ref), self.H[i], self._low, self._high)
        if self.lookahead:
            u = self._one_step_correction(x, u, u_ref, i)
        return u

    def _one_step_correction(self, x, u0, u_ref, i):
        """Re-solve the first step with the env's own step linearised at the actual state
        (not the nominal's): ``min_u (u - u_k)' R (u - u_k) + dx_{k+1}' P_{k+1} dx_{k+1}``
        with ``dx_{k+1}`` the next state's error, ``P`` the periodic cost-to-go. Where the
        actual contact differs from the nominal's (a foot down earlier or later, deeper
        or shallower), the gains of the nominal point the wrong way; this step sees it."""
        x_next, _, _ = self.nominal(1)
        P = self.P[(i + 1) % len(self.P)]
        f0 = transition(self.env, x, u0)
        m = u0.size
        B = np.empty((f0.size, m))
        eps = 1e-6
        for j in range(m):  # one-sided, inward at the bounds
            du = eps if u0[j] + eps <= self._high[j] else -eps
            uj = u0.copy()
            uj[j] += du
            B[:, j] = (transition(self.env, x, uj) - f0) / du
        set_state(self.env, x)
        H = self.R + B.T @ P @ B
        g = self.R @ (u0 - u_ref) + B.T @ P @ (f0 - x_next)
        return box_projection(u0 - np.linalg.solve(H, g), H, self._low, self._high)


def box_projection(u, H, low, high, iterations: int = 200, tol: float = 1e-10):
    """``argmin_v (v - u)' H (v - u)`` over ``low <= v <= high``: the action closest to
    the unconstrained LQR action in the metric of the one-step cost, so that what a
    bound takes from one action the others make up where they can (an MTG's extensor
    for its flexor's excitation that cannot go below 0). Projected gradient descent
    with Nesterov momentum; ``u`` itself when it is inside the box."""
    if np.all(u >= low) and np.all(u <= high):
        return u
    step = 1.0 / np.linalg.eigvalsh(H)[-1]
    v = np.clip(u, low, high)
    y, v_prev, t = v.copy(), v.copy(), 1.0
    for _ in range(iterations):
        v = np.clip(y - step * (H @ (y - u)), low, high)
        if np.max(np.abs(v - v_prev)) < tol:
            break
        t_next = 0.5 * (1.0 + np.sqrt(1.0 + 4.0 * t * t))
        y = v + ((t - 1.0) / t_next) * (v - v_prev)
        v_prev, t = v, t_next
    return v
