"""``becca report``: plot a recorded run (MCAP)."""

from __future__ import annotations

import argparse

from .common import distinct, existing_log, plot_suffixes, writable


def add_parser(commands) -> None:
    """Add ``report`` to the subcommands ``commands``."""
    p = commands.add_parser("report", help="plot a recorded run")
    p.add_argument("log", help="MCAP file written by 'becca run --record'")
    p.add_argument(
        "--out",
        metavar="PNG",
        help="the PNG to write, overwritten (default: the log's name with .png)",
    )
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    log = existing_log(args.log)
    out = writable(args.out or str(log.with_suffix(".png")), "--out", suffixes=plot_suffixes())
    distinct({"--out": out}, {"the log": str(log)})
    from ..report import write_report

    write_report(log, out)
    print(f"report: {out}")
    return 0
