"""``becca check-world``: check a world's shapes, ranges, determinism, expert and step cost."""

from __future__ import annotations

import argparse
import json

from .common import parse_options, seed_value, world_names


def add_parser(commands) -> None:
    """Add ``check-world`` to the subcommands ``commands``."""
    p = commands.add_parser(
        "check-world",
        help="check a world's shapes, ranges, determinism, reset, state, rendering, expert and step cost",
    )
    p.add_argument("world", help="world name (see 'becca worlds')").completer = world_names
    p.add_argument(
        "--steps", type=int, default=300, help="random steps per run, at least 20 (default 300)"
    )
    p.add_argument(
        "--seed",
        type=seed_value,
        default=0,
        help="seed of the resets and random actions (default 0)",
    )
    p.add_argument(
        "--bar",
        type=float,
        default=None,
        metavar="MS",
        help="step-cost bar, ms median wall-clock (default 1, worlds.world_checker.SPEED_BAR_MS)",
    )
    p.add_argument(
        "--option",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="world option; repeatable",
    )
    p.add_argument(
        "--json", action="store_true", help="print the report as one JSON object (for scripts)"
    )
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    import worlds

    bar = {} if args.bar is None else {"bar_ms": args.bar}
    report = worlds.check(
        args.world, options=parse_options(args.option), steps=args.steps, seed=args.seed, **bar
    )
    if args.json:
        print(
            json.dumps(
                {
                    "world": report.world,
                    "ok": report.ok,
                    "steps": report.steps,
                    "seed": report.seed,
                    "problems": [{"check": p.check, "message": p.message} for p in report.problems],
                    "notes": report.notes,
                    "measured": report.measured,
                }
            )
        )
    else:
        print(report.format())
    return 0 if report.ok else 1
