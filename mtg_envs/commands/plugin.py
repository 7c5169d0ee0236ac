"""``mtg-envs plugin``: build the mtg_envs.mtg MuJoCo actuator plugin (once; cached) and
say where it and its pendulum example are, and how to open the example in MuJoCo's viewer."""

from __future__ import annotations

from ._common import UserError


def add_arguments(p, parser_class) -> None:
    p.add_argument("--path", action="store_true",
                   help="print only the library's path (after building it)")


def run(args) -> int:
    from ..assets_path import asset_path
    from ..native import NativeUnavailable
    from ..plugin import load
    from ..plugin.mjcf import EXAMPLE

    try:
        lib = load()
    except NativeUnavailable as e:
        raise UserError(f"the MTG plugin cannot be built: {e}") from None
    if args.path:
        print(lib)
        return 0
    example = asset_path(EXAMPLE)
    print(f"mtg_envs.mtg plugin: {lib}\n"
          "registered by `import mujoco` in this environment (the mujoco.plugins entry point)\n"
          f"example (one MTG pair on the thesis' pendulum): {example}\n"
          f"view it: python -m mujoco.viewer --mjcf={example}")
    return 0
