"""The thesis' optimal control experiments (same as ``mtg-envs reproduce``).

Usage: ``MTG_ENVS_DATA=... python baselines/reproduce_thesis.py [--quick] [--fraction 0.8]``
"""

import sys

from mtg_envs.cli import main

if __name__ == "__main__":
    sys.exit(main(["reproduce", *sys.argv[1:]]))
