"""The pendulum's optimal control problem as a feedback controller (an expert for DAgger).

:class:`PendulumOCPExpert` answers, from the state a pendulum env is in now, with the
first control of the fixed-final-time OCP (:mod:`mtg_envs.ocp.pendulum`, Table 1's cost)
from that state (``q``, ``qdot``: not necessarily at rest) to rest at the episode's goal
``q_fin`` when the episode's time runs out: model-predictive control with the OCP's own
horizon, the remaining one. One interval per env step (the mesh the evaluation's
fixed-horizon optimum uses: 100 intervals for 1 s at ``dt`` 0.01 s); each horizon
length's NLP is transcribed once (:func:`mtg_envs.ocp.transcribe`) and re-solved with
new ends. The first solve of an episode starts from each of the OCP's detours (the
problem has local optima: a direct move or a swing through the other side) and keeps
the cheapest; each later one is warm-started from the previous solution shifted by one
interval (Bellman's principle: along its own trajectory the expert re-finds the tail of
its first solution in a few IPOPT iterations).

The action is the control's mean over the env step (Simpson's rule over the interval,
which an env step holds constant): ``M_z`` (TD) or the flexor and extensor activations
and ``tau_reserve`` (MTG). The MTG env must be the OCP's problem: reserve, C2-smoothed
fV, no activation dynamics, no passive element or damping (``ValueError`` otherwise);
its reserve's bound is the env's (``reserve_limit``).
Near the end of an episode, a state that cannot reach rest at the goal in the time left
makes the OCP infeasible: IPOPT's last iterate (saturated controls towards the goal) is
used and counted in ``stats["failed"]``.
"""

from __future__ import annotations

import time

import numpy as np

#: Detour amplitudes (rad) of the first solve of an episode (as the OCP's STARTS).
DETOURS = (0.0, 1.0, -1.0)


def reserve_bound(env) -> dict:
    """The OCP keyword that gives it ``env``'s reserve bound (``{}`` for a TD env)."""
    limit = getattr(env.unwrapped, "reserve_limit", None)
    return {} if limit is None else {"reserve_limit": limit}


class PendulumOCPExpert:
    """``expert()`` -> the OCP's action (base env units) for ``env``'s current state."""

    def __init__(self, env, scheme: str = "hermite-simpson", tol: float = 1e-6):
        base = env.unwrapped
        if getattr(base, "task_family", None) != "pendulum":
            raise ValueError("PendulumOCPExpert needs a pendulum env (mtg_envs/Pendulum*)")
        self.env, self.base, self.kind = env, base, base.model_kind
        if self.kind == "MTG":
            act = base.actuation
            wrong = [name for name, bad in (
                ("reserve=True", not base._reserve), ("smooth_fv=True", not act.options.smooth_fv),
                ("activation_dynamics=False", act.activation_dynamics),
                ("passive=False", act.options.passive), ("damping=False", act.options.damping))
                if bad]
            if wrong:
                raise ValueError("the OCP expert's problem is the OCP's: the MTG env needs "
                                 + ", ".join(wrong))
            self._mtg_params = act.mtgs
        self.scheme, self.tol = scheme, tol
        self._nlps: dict[int, object] = {}
        self._last = None  # (steps left, Solution) of the previous call
        self.stats = {"solves": 0, "failed": 0, "iterations": 0, "solve_s": 0.0, "setup_s": 0.0}
        #: Table 1's cost of the latest solution (from the state it was asked at to rest at
        #: the goal); after an episode's first call, the task's fixed-horizon optimum.
        self.last_cost = float("nan")

    def reset(self) -> None:
        """Forget the warm start (call after the env's reset; done automatically when the
        steps left do not follow on from the previous call's)."""
        self._last = None

    def _nlp(self, steps: int):
        nlp = self._nlps.get(steps)
        if nlp is None:
            from ..mtg import PENDULUM
            from ..ocp.pendulum import build
            from ..ocp.transcription import transcribe

            problem = build(self.kind, 0.0, 0.0, intervals=steps, final_time=steps * self.base.dt,
                            mtg_params=getattr(self, "_mtg_params", PENDULUM),
                            **reserve_bound(self.base))
            # warm-started re-solves start near the optimum: a small initial barrier
            # parameter halves IPOPT's iterations (TD 8 -> 4, MTG 20 -> 11, measured)
            nlp = transcribe(problem, self.scheme, tol=self.tol,
                             ipopt_options={"mu_init": 1e-4})
            self._nlps[steps] = nlp
            self.stats["setup_s"] += nlp.setup_s
        return nlp

    def solve(self):
        """The OCP's solution from the env's current state (a :class:`~mtg_envs.ocp.Solution`)."""
        base = self.base
        steps = int(round(base.time_left / base.dt))
        if steps < 1:
            raise RuntimeError("the episode has ended: no time left to control")
        q, qdot = float(base.data.qpos[0]), float(base.data.qvel[0])
        q_fin = float(base.task["q_fin"])
        nlp = self._nlp(steps)
        x0, xf = [q, qdot], [q_fin, 0.0]
        t0 = time.perf_counter()
        if self._last is not None and self._last[0] == steps + 1:
            prev = self._last[1]
            per = 2 if self.scheme == "hermite-simpson" else 1  # points per interval
            guess = (prev.x[per:], prev.u[per:])
            guesses = [guess]
        else:
            guesses = [self._straight_guess(nlp, x0, q_fin, steps * base.dt, amp)
                       for amp in DETOURS]
        tried = [nlp.solve(x_initial=x0, x_final=xf, guess=g) for g in guesses]
        ok = [s for s in tried if s.success] or tried
        sol = min(ok, key=lambda s: s.cost)
        self.stats["solves"] += len(tried)
        self.stats["failed"] += int(not sol.success)
        self.stats["iterations"] += sum(s.iterations for s in tried)
        self.stats["solve_s"] += time.perf_counter() - t0
        self._last = (steps, sol)
        self.last_cost = float(sol.cost)
        return sol

    def _straight_guess(self, nlp, x0, q_fin, T, amp):
        s = nlp.t_fraction
        lim = float(self.base.model.jnt_range[0, 1])
        q = np.clip(x0[0] + s * (q_fin - x0[0]) + amp * np.sin(np.pi * s), -lim, lim)
        v = ((q_fin - x0[0]) + amp * np.pi * np.cos(np.pi * s)) / T
        u = np.array([nlp.problem.u_guess(si) for si in s], float)
        return np.column_stack([q, v]), u

    def _actions(self, sol) -> np.ndarray:
        """Per interval of ``sol``, the control's mean as the env's action ``(N, nu_env)``."""
        if self.scheme == "hermite-simpson":  # Simpson's rule over each interval
            u = (sol.u[0:-1:2] + 4 * sol.u[1::2] + sol.u[2::2]) / 6
        else:
            u = 0.5 * (sol.u[:-1] + sol.u[1:])
        action = u[:, [1]] if self.kind == "TD" else u[:, [2, 3, 1]]
        space = self.base.action_space
        return np.clip(action, space.low, space.high)

    def __call__(self) -> np.ndarray:
        """The action (the base env's units) for the env's current state."""
        return self._actions(self.solve())[0]

    def demonstration(self):
        """The OCP's solution from the env's current state as ``(observations, actions)``,
        one row per remaining env step: the solution's own state at each step (not the
        env's simulation of it) with the goal and time left, in the env's observation
        layout ``[q, qdot, q_fin, time_left]``, and the control's mean over that step.
        By Bellman's principle each row is the expert's answer from that state; one solve
        labels a whole episode (behaviour cloning on OCP trajectories)."""
        base = self.base
        if base.observation_structure["activation"]:
            raise ValueError("demonstrations need the env's observation without activations")
        sol = self.solve()
        self._last = None
        x = sol.x[sol.node][:-1]
        steps = len(x)
        time_left = (steps - np.arange(steps)) * base.dt
        obs = np.column_stack([x, np.full(steps, base.task["q_fin"]), time_left])
        return obs, self._actions(sol)
