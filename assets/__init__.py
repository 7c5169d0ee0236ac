"""MJCF models of mtg_envs, installed as the package data ``mtg_envs.assets``."""
