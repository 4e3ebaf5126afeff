"""``becca run``: one agent in one world, with a progress bar and a summary.

A run goes through three steps, a module each: :mod:`.build` checks the arguments and every
output path and makes the world and the agent (or resumes a saved one); :mod:`.execute` runs
the loop, recording it when asked, and snapshots the world; :mod:`.report` writes the plot and
the saved agent and prints the summary.
"""

from __future__ import annotations

import argparse

from ..common import EXIT_INTERRUPTED, EXIT_TERMINATED, seed_value, world_names
from . import build, execute, report


def add_parser(commands) -> None:
    """Add ``run`` to the subcommands ``commands``."""
    from ...bench import AGENTS

    p = commands.add_parser("run", help="run one agent in one world")
    p.add_argument("world", help="world name (see 'becca worlds')").completer = world_names
    p.add_argument("--steps", type=int, default=1000, help="steps to run (default 1000)")
    p.add_argument(
        "--seed",
        type=seed_value,
        default=None,
        help="seed of the world and the agent (default: one drawn at random, printed and recorded)",
    )
    p.add_argument("--agent", choices=AGENTS, default="becca", help="agent kind (default becca)")
    p.add_argument("--plot", metavar="PNG", help="write the reward's moving average to this PNG")
    p.add_argument(
        "--save", metavar="NPZ", help="save the agent here at the end (BECCA agents only)"
    )
    p.add_argument(
        "--resume", metavar="NPZ", help="start from an agent saved with --save (BECCA agents only)"
    )
    p.add_argument("--record", metavar="MCAP", help="record the run to this MCAP file")
    p.add_argument(
        "--force", action="store_true", help="overwrite existing --record and --save files"
    )
    p.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="world option; repeatable; values are int, float, true/false, JSON or text",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument(
        "--json", action="store_true", help="print the summary as one JSON object (for scripts)"
    )
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    """``becca run``. SIGINT and SIGTERM end it at a step boundary; what it writes then covers
    the same completed steps, and signals during the final save are noted, not obeyed
    (see :mod:`.signals`)."""
    from .signals import RunSignals  # imports becca (numpy): not before a run

    with RunSignals() as boundary:
        status = _run(args, boundary)
    if boundary.failures:
        return status
    if boundary.received == "SIGTERM":
        return EXIT_TERMINATED
    return EXIT_INTERRUPTED if boundary.received else status


def _run(args: argparse.Namespace, boundary) -> int:
    plan = build.prepare(args)
    outcome = execute.run_loop(plan, args, boundary)
    return report.finish(plan, outcome, args)
