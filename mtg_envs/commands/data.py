"""``mtg-envs data``: the example data (subject01 walking, subject02 running)."""

from __future__ import annotations

import os


def add_arguments(p, parser_class) -> None:
    data_sub = p.add_subparsers(dest="data_command", required=True,
                                 parser_class=parser_class)
    fetch = data_sub.add_parser("fetch", help="download the files (sha256-checked) into the "
                                "cache, or into --dest")
    fetch.add_argument("--dest", help="target folder (None: the user cache)")
    fetch.add_argument("--base-url", help="download from this URL prefix instead of the "
                       "pinned upstream (e.g. a mirror)")
    fetch.add_argument("--force", action="store_true", help="download even if present")
    datasets = ("subject01", "subject02-running")  # mtg_envs.data.DATASETS (lazy: --help)
    fetch.add_argument("--dataset", choices=datasets, default="subject01",
                       help="which example data")
    path = data_sub.add_parser("path", help="print the folder the data are read from")
    path.add_argument("--dataset", choices=datasets, default="subject01",
                      help="which example data")


def run(args) -> int:
    from .. import data as data_mod

    if args.data_command == "fetch":
        if os.environ.get(data_mod.ENV_VAR) and not args.dest:
            # the setting names a local folder: verify it instead of downloading
            for name in data_mod.DATASETS[args.dataset][2]:
                data_mod.data_path(name)
            print(f"{data_mod.data_dir(args.dataset)}: all files present, "
                  "checksums ok (nothing downloaded)")
            return 0
        paths = data_mod.fetch(args.dest, base_url=args.base_url, force=args.force,
                               dataset=args.dataset)
        print(os.path.dirname(next(iter(paths.values()))))
    else:
        print(data_mod.data_dir(args.dataset))
    return 0
