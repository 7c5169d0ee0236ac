"""The CLI's commands, one module each (see :mod:`mtg_envs.cli`): argument parsing and the
checks of the user's input, then the job of :mod:`mtg_envs.jobs` that does the work."""
