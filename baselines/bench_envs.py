"""Benchmark: env steps/s of all mtg_envs environments beside Gymnasium's Walker2d-v5.

Usage: ``python baselines/bench_envs.py [--seconds 2]`` (same as ``mtg-envs bench``).
"""

import sys

from mtg_envs.cli import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
