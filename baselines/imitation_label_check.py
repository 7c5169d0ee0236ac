"""Where a pendulum imitation's fit error lies, by env steps left (issue 18; docs: rl).

Runs a configuration's imitation as ``mtg-envs train`` does (behaviour cloning on the OCP's
solution, DAgger from :class:`mtg_envs.control.PendulumOCPExpert`; no RL after it) and keeps
its labels. Prints, per number of env steps left before the episode's end: the labels, the
spread of the expert's answers between neighbouring states (each label against its nearest
neighbour's, normalised observations, same steps left) and the share of the last fit's
squared error. Then refits the same labels from a fresh policy (the configuration's
network, epochs and seed) two ways, all of them and all but the last ``--last`` steps',
and prints each refit's error on the labels with more than ``--last`` steps left and on
the others: what the last steps' labels cost the fit of the rest. With ``--epochs N ...``
it refits, for each N, a fresh policy with N epochs on the labels of nine in ten episodes
and prints its error on them and on the tenth held out: whether a fit stops short.
``--behaviour-cloning-only`` stops the imitation after its behaviour cloning (no DAgger).

Usage: ``python baselines/imitation_label_check.py pendulum-mtg-IV-dagger-r1 --seed 1
[--last 10]`` (about 10 min here: the imitation, then two fits);
``python baselines/imitation_label_check.py pendulum-mtg-goal-dagger-r1
--behaviour-cloning-only --epochs 20 200`` (about 5 min: 400 OCP solutions, two fits).
"""

import argparse

import numpy as np

import mtg_envs  # noqa: F401  (registers the envs)
from mtg_envs.rl import imitation
from mtg_envs.rl.config import load_config
from mtg_envs.rl.envs import make_single_env, make_vec_env, normalize
from mtg_envs.rl.training import new_model


def fresh(config, seed):
    """A model and its normalising vec env, as ``mtg-envs train`` makes them."""
    venv = normalize(make_vec_env(config, seed), config)
    return new_model(config, venv, seed), venv


def squared_errors(policy, X, Y):
    import torch

    with torch.no_grad():
        mean = imitation._action_mean(policy, torch.as_tensor(X, dtype=torch.float32))
    return ((mean.numpy() - Y) ** 2).mean(axis=1)


def neighbour_spread(X, Y):
    """RMS difference between each label and its nearest neighbour's (observations)."""
    d = ((X[:, None, :] - X[None, :, :]) ** 2).sum(-1)
    np.fill_diagonal(d, np.inf)
    j = d.argmin(axis=1)
    return float(np.sqrt(((Y - Y[j]) ** 2).mean())), float(np.sqrt(np.median(d.min(axis=1))))


def refit(config, seed, X, Y, keep, epochs=None):
    """A fresh policy fitted as the imitation fits (``epochs``: the configuration's unless
    given), to the labels ``keep`` selects; its squared errors on all labels."""
    import torch

    opts = {**imitation.DEFAULTS, **config.imitation}
    model, venv = fresh(config, seed)
    optim = torch.optim.Adam(imitation._mean_parameters(model.policy), lr=opts["learning_rate"])
    imitation._fit(model.policy, optim, X[keep], Y[keep], epochs or opts["epochs"],
                   opts["batch_size"], np.random.default_rng(seed),
                   schedule=opts["fit_schedule"])
    venv.close()
    return squared_errors(model.policy, X, Y)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--last", type=int, default=10, help="env steps before the end (10)")
    ap.add_argument("--epochs", type=int, nargs="+", default=[],
                    help="refit with each number of epochs, a tenth of the episodes held out")
    ap.add_argument("--behaviour-cloning-only", action="store_true",
                    help="stop the imitation after its behaviour cloning (no DAgger)")
    args = ap.parse_args(argv)
    if any(n < 1 for n in args.epochs):
        raise SystemExit(f"--epochs: each must be >= 1, got {args.epochs}")
    import torch

    torch.set_num_threads(1)  # as mtg-envs train: the same labels as its run of the seed
    config = load_config(args.config)
    if config.imitation.get("expert") != "ocp":
        raise SystemExit(f"{args.config}: not an OCP imitation ([imitation] expert = \"ocp\")")
    # the labels come back through bc_replay's hook; bc_replay does not change the fit
    config = config.replace(imitation={**config.imitation, "bc_replay": 1})
    if args.behaviour_cloning_only:
        if not config.imitation.get("trajectories"):
            raise SystemExit(f"{args.config}: no behaviour cloning ([imitation] trajectories)")
        config = config.replace(imitation={**config.imitation, "iterations": 0,
                                           "policy_iterations": 0})
    model, venv = fresh(config, args.seed)
    labels = []
    imitation.pretrain(model, venv, config, args.seed, labels=labels)
    X, Y, _ = labels[0]
    env = make_single_env(config)
    if env.observation_space.shape != (4,):
        raise SystemExit(f"{args.config}: expected the observation [q, qdot, q_fin, time_left]")
    left = np.round(venv.unnormalize_obs(X)[:, 3] / env.unwrapped.dt).astype(int)
    err = squared_errors(model.policy, X, Y)
    print(f"\n{args.config} seed {args.seed}: {len(X)} labels, the last fit's mean squared "
          f"error {err.mean():.3g} (labels' variance {Y.var(axis=0).mean():.3g})")
    print("steps left | labels | label std | neighbour's label, rms diff (at distance) | "
          "share of the fit's squared error")
    for k in sorted(set(range(1, args.last + 1)) | {20, 50}):
        sel = left == k
        if sel.sum() < 2:
            continue
        spread, dist = neighbour_spread(X[sel], Y[sel])
        print(f"{k:10d} | {sel.sum():6d} | {Y[sel].std():9.3f} | {spread:.3f} ({dist:.4f}) | "
              f"{err[sel].sum() / err.sum():.3f}")
    tail = left <= args.last
    print(f"the last {args.last} steps: {tail.mean():.0%} of the labels, "
          f"{err[tail].sum() / err.sum():.0%} of the squared error")
    for name, keep in (("all labels", np.ones(len(X), bool)),
                       (f"without the last {args.last} steps' labels", ~tail)):
        e = refit(config, args.seed, X, Y, keep)
        print(f"refit, {name}: mean squared error {e[~tail].mean():.3g} on the labels with "
              f"more than {args.last} steps left, {e[tail].mean():.3g} on the others",
              flush=True)
    # episodes: a label's steps left do not fall from the one before it
    episode = np.cumsum(np.r_[True, left[1:] >= left[:-1]]) - 1
    held_out = episode % 10 == 9
    if args.epochs and not held_out.any():
        raise SystemExit(f"--epochs: {episode[-1] + 1} episodes of labels, fewer than the 10 "
                         "that hold one out")
    for n in args.epochs:
        e = refit(config, args.seed, X, Y, ~held_out, epochs=n)
        print(f"refit, {n} epochs on {(~held_out).sum()} labels ({episode[-1] + 1} episodes, "
              f"every tenth held out): mean squared error {e[~held_out].mean():.3g} on them, "
              f"{e[held_out].mean():.3g} on the {held_out.sum()} held out", flush=True)


if __name__ == "__main__":
    main()
