import os

# Headless rendering on CPU (Mesa); mtg_envs sets the same default without a display.
os.environ.setdefault("MUJOCO_GL", "egl")
