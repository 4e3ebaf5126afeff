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
    p.add_argument("name", help="the world's name: lower-case letters, digits and _")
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
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    from ..scaffold import new_world

    written = new_world(args.name, template=args.template, directory=args.dir, force=args.force)
    print("\n".join(f"wrote {path}" for path in written))
    found = (
        ""
        if Path(args.dir).resolve() == Path("becca_worlds").resolve()
        else f"BECCA_WORLDS_DIR={args.dir} "
    )
    print(
        f"next: {found}becca check-world {args.name}; pytest {written[-1]}; {found}becca run {args.name}"
    )
    return 0
