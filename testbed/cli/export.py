"""``becca export``: write a recorded run (or a directory of them) as a Minari dataset."""

from __future__ import annotations

import argparse


def add_parser(commands) -> None:
    """Add ``export`` to the subcommands ``commands``."""
    p = commands.add_parser("export", help="write recorded runs as an offline-RL dataset (Minari)")
    p.add_argument(
        "logs", help="an MCAP log written by 'becca run --record', or a directory of them"
    )
    p.add_argument(
        "--minari",
        required=True,
        metavar="NAME",
        help="the Minari dataset id to write, e.g. becca/mural-v0 (under MINARI_DATASETS_PATH)",
    )
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    import warnings

    from ..export import export_minari

    with warnings.catch_warnings():
        # Minari warns that no author email and no separate evaluation env are given (none apply).
        warnings.filterwarnings("ignore", category=UserWarning, module="minari")
        summary = export_minari(args.logs, args.minari)
    print(
        f"minari: {summary['dataset_id']} in {summary['path']} "
        f"({summary['logs']} logs, {summary['episodes']} episodes, {summary['steps']} steps)"
    )
    return 0
