"""``mtg-envs render``: GIF of a gait env's reference motion and of a policy's rollout."""

from __future__ import annotations

import os

from ._common import UserError, check_policy_folder, mtg_env_ids, registry, require_data, require_run_data


def add_arguments(p, parser_class) -> None:
    p.add_argument("--env", default="mtg_envs/GaitTrackTorque-v1", help="environment id")
    p.add_argument("--out", default="out/render", help="output folder")
    p.add_argument("--policy", default="zero",
                   help="'zero', 'random' or a run / policy folder of mtg-envs train (its "
                        "environment replaces --env)")
    p.add_argument("--steps", type=int, default=250, help="rollout length limit")


def run(args) -> int:
    if args.steps < 1:
        raise UserError(f"--steps must be positive, got {args.steps}")
    if args.policy not in ("zero", "random"):
        check_policy_folder(args.policy)
        require_run_data(args.policy)
    elif args.env not in registry():
        raise UserError(f"unknown --env {args.env!r}; registered: {mtg_env_ids()}")
    else:
        require_data(args.env)
    from ..jobs.render import render_reference, render_rollout

    roll = os.path.join(args.out, "rollout.gif")
    res = render_rollout(roll, args.env, policy=args.policy, steps=args.steps)
    print(f"wrote {roll} ({res['steps']} steps, return {res['return']:.3f})")
    from ..envs import env_kinds

    if env_kinds(res["env_id"])[0] == "gait":
        ref = os.path.join(args.out, "reference.gif")
        print(f"wrote {ref} ({render_reference(ref, res['env_id'])} frames)")
    return 0
