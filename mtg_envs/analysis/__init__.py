"""Numerical studies of the library's models: timestep convergence and stability of the
MTG environments (:mod:`mtg_envs.analysis.convergence`, run by ``mtg-envs convergence``)."""
