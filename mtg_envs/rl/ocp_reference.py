"""The optimal control solution of the task an agent is evaluated on, solved once.

:func:`pendulum_ocp`: the episode's task (start, goal, the env's horizon as fixed final
time) by :func:`mtg_envs.ocp.predict`; :func:`pendulum_band_ocp`: the same with its end
anywhere in the goal flag's band; :func:`gait_ocp`: the env's reference cycle by
:func:`mtg_envs.rl.feedforward.tracking_ocp` (the env's own model, MTG table and ground).
Solutions are cached per process by what defines the problem.
"""

from __future__ import annotations

from ..envs import env_kinds
from .feedforward import ocp_grf, ocp_mtg_table, tracking_ocp

_OCP_CACHE: dict = {}
#: Mesh intervals of the pendulum's reference optima (the expert's and the evaluation's).
PENDULUM_INTERVALS = 100


def _pendulum_key(what, kind, task, bound):
    """What defines a pendulum reference optimum: its kind of end, model, task and bound."""
    return (what, kind, round(task["q_ini"], 9), round(task["q_fin"], 9),
            round(task["horizon"], 9), bound.get("reserve_limit"))


def pendulum_ocp(kind, task, env):
    """The fixed-horizon optimum of ``task`` on ``env``'s problem (its reserve's bound,
    ``reserve_limit``, is the OCP's)."""
    from ..control.pendulum_expert import reserve_bound
    from ..ocp import predict

    bound = reserve_bound(env)
    key = _pendulum_key("exact", kind, task, bound)
    if key not in _OCP_CACHE:
        _OCP_CACHE[key] = predict(kind, q_ini=task["q_ini"], q_fin=task["q_fin"],
                                  final_time=task["horizon"], intervals=PENDULUM_INTERVALS,
                                  **bound)
    return _OCP_CACHE[key]


def pendulum_band_ocp(kind, task, env):
    """The optimum of ``task`` as :func:`pendulum_ocp`'s, but with its end anywhere in the
    goal flag's band (within :data:`~mtg_envs.rl.evaluation.GOAL_ANGLE_DEG` of the goal and
    :data:`~mtg_envs.rl.evaluation.GOAL_VELOCITY` of rest) instead of at rest on the goal:
    about the least a policy whose episode counts as reaching the goal can cost (a local
    optimum, solved from the exact end's, which is the best of :func:`mtg_envs.ocp.predict`'s starts;
    the same mesh and scheme)."""
    import math

    from ..control.pendulum_expert import reserve_bound
    from ..ocp.pendulum import build
    from ..ocp.transcription import transcribe
    from .evaluation import GOAL_ANGLE_DEG, GOAL_VELOCITY

    exact = pendulum_ocp(kind, task, env)
    bound = reserve_bound(env)
    key = _pendulum_key("band", kind, task, bound)
    if key not in _OCP_CACHE:
        nlp = transcribe(build(kind, task["q_ini"], task["q_fin"], intervals=PENDULUM_INTERVALS,
                               final_time=task["horizon"], **bound))
        _OCP_CACHE[key] = nlp.solve(guess=(exact.x, exact.u), final_tolerance=[
            math.radians(GOAL_ANGLE_DEG), GOAL_VELOCITY])
    return _OCP_CACHE[key]


def gait_ocp(env, kind):
    """:func:`~mtg_envs.rl.feedforward.tracking_ocp`, once per model, MTG table and cycle."""
    base = env.unwrapped
    key = ("gait", kind, getattr(base, "fullpath", None), ocp_grf(env),
           ocp_mtg_table(env).name if kind == "MTG" else None,
           base.cycle.time[0], base.cycle.time[-1])
    if key not in _OCP_CACHE:
        _OCP_CACHE[key] = tracking_ocp(env, kind)
    return _OCP_CACHE[key]


def same_problem_note(config):
    """Why an MTG pendulum run is not the OCP's problem, or ''."""
    if env_kinds(config.env_id) == ("pendulum", "MTG"):
        kw = config.eval_kwargs()
        missing = [k for k in ("reserve", "smooth_fv") if not kw.get(k)]
        if missing:
            return (f"not the OCP's problem: the OCP has {' and '.join(missing)}; set "
                    f"them in env_kwargs")
    return ""
