"""``becca new-world``: write a new world (module, MJCF scene, test) that runs out of the box."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(commands) -> None:
    """Add ``new-world`` to the subcommands ``commands``."""
    from ..scaffold import TEMPLATES

    p = commands.add_parser(
        "new-world", help="write a new world (module, MJCF scene, test) that runs out of the box"
    )
    p.add_argument("name", nargs="?", help="the world's name: lower-case letters, digits and _")
    p.add_argument(
        "--from",
        dest="template",
        choices=TEMPLATES,
        default="blank",
        help="what to start from (default blank: a slider on a rail)",
    )
    p.add_argument(
        "--dir",
        default="becca_worlds",
        metavar="DIR",
        help="where to write it (default ./becca_worlds, where the registry looks)",
    )
    p.add_argument("--force", action="store_true", help="overwrite the world's files if they exist")
    p.add_argument(
        "--guide",
        action="store_true",
        help="print the guide to writing a world (docs/authoring-worlds.md, installed with the package)",
    )
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    from ..scaffold import guide_path, new_world
    from .common import UsageError

    if args.guide:
        print(guide_path().read_text(encoding="utf-8"), end="")
        return 0
    if args.name is None:
        raise UsageError("new-world needs the NAME of the world to write (or --guide)")
    written = new_world(args.name, template=args.template, directory=args.dir, force=args.force)
    print("\n".join(f"wrote {path}" for path in written))
    found = (
        ""
        if Path(args.dir).resolve() == Path("becca_worlds").resolve()
        else f"BECCA_WORLDS_DIR={args.dir} "
    )
    print(
        f"next: {found}becca check-world {args.name}; python {written[-1]}; "
        f"{found}becca run {args.name}; becca new-world --guide for the rules"
    )
    return 0
