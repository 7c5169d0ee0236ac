"""Command line: ``mtg-envs demo`` (pendulum demonstration), ``mtg-envs bench``."""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="mtg-envs", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="roll out both pendulum envs through the thesis' "
                          "four simulations with a computed-torque controller; print costs, "
                          "save a rendered frame of each")
    demo.add_argument("--out", default="out/demo", help="output folder (default out/demo)")
    demo.add_argument("--presets", nargs="+", default=["I", "II", "III", "IV"],
                      help="thesis simulations to run (I II III IV)")
    bench = sub.add_parser("bench", help="environment steps per second, as ratios to "
                           "InvertedPendulum-v5 measured in the same run")
    bench.add_argument("--seconds", type=float, default=2.0, help="timed seconds per env")
    args = parser.parse_args(argv)

    if args.command == "demo":
        from .demo import run_demo

        run_demo(args.out, tuple(args.presets))
    elif args.command == "bench":
        from .bench import run_benchmark

        run_benchmark(seconds=args.seconds)
    return 0


if __name__ == "__main__":
    sys.exit(main())
