"""Command line of mtg_envs: ``mtg-envs <command> ...``.

Each command lives in its own module of :mod:`mtg_envs.commands` (its docstring is its
help; ``add_arguments(parser, parser_class)``, ``run(args)``: its checks, then its job from
:mod:`mtg_envs.jobs`); the modules import only the standard library at import time, so
``--help`` is fast. Every mistake of the user is one line, ``mtg-envs: ...``, exit
status 2, found before any long work.
"""

from __future__ import annotations

import argparse
import functools
import importlib
import sys

from .commands._common import UserError, check_output_folder

#: The commands, in the order --help lists them (module mtg_envs.commands.<name with _>).
COMMANDS = ("demo", "reproduce", "bench", "render", "train", "export-policy", "evaluate",
            "convergence", "gait-id", "fit-mtg", "track-contact", "predict-gait",
            "control-gait", "convert-osim", "data", "plugin")


def main(argv=None) -> int:
    from .data import (ChecksumError, DataNotFoundError, ExternalLoadsError, FetchError,
                       StorageFormatError, TRCFormatError)
    from .models import OsimFormatError
    from .rl.config import ConfigError, RunError

    try:
        return _main(argv)
    except (DataNotFoundError, ChecksumError, FetchError, ConfigError, RunError, UserError,
            OsimFormatError, StorageFormatError, TRCFormatError, ExternalLoadsError) as e:
        print(f"mtg-envs: {one_line(e)}", file=sys.stderr)
        return 2
    except (FileNotFoundError, IsADirectoryError, PermissionError) as e:
        print(f"mtg-envs: {one_line(e.filename or e)}: {one_line(e.strerror or e)}",
              file=sys.stderr)
        return 2


def one_line(message) -> str:
    """``message`` as one printable line: whitespace runs (newlines too) become one space,
    other unprintable characters their escapes (a damaged file's bytes quoted by a
    library's error must not break the one-line contract)."""
    text = " ".join(str(message).split())
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii")
                   for c in text)


def _help(command) -> str:
    """A command's help: its module docstring after "``mtg-envs <name>``: "."""
    doc = " ".join(command.__doc__.split())
    return doc.split(": ", 1)[1].rstrip(".")


def _main(argv=None) -> int:
    # every (sub)command's --help shows its defaults
    parser_class = functools.partial(argparse.ArgumentParser,
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser = parser_class(prog="mtg-envs", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=parser_class)
    for name in COMMANDS:
        command = importlib.import_module(f".commands.{name.replace('-', '_')}", __package__)
        text = _help(command)
        p = sub.add_parser(name, help=text, description=text)
        command.add_arguments(p, parser_class)
        p.set_defaults(command_run=command.run)
    args = parser.parse_args(argv)
    if getattr(args, "out", None) is not None:  # every job writing results: writable first
        check_output_folder(args.out)
    return args.command_run(args)


if __name__ == "__main__":
    sys.exit(main())
