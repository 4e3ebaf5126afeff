"""``becca worlds``: list the worlds, what they are and where they come from."""

from __future__ import annotations

import argparse


def add_parser(commands) -> None:
    """Add ``worlds`` to the subcommands ``commands``."""
    p = commands.add_parser(
        "worlds", help="list the worlds with descriptions and where they come from"
    )
    p.set_defaults(func=command)


def source_of(entry) -> str:
    """Where a registry entry comes from: its declared source, or the module defining its factory."""
    return (
        entry.source
        if entry.source != "worlds"
        else getattr(entry.factory, "__module__", entry.source)
    )


def command(args: argparse.Namespace) -> int:
    import worlds

    shown = sorted(
        (e.name + ("<name>" if e.name.endswith(":") else ""), source_of(e), e.description)
        for e in worlds.entries()
    )
    if not shown:
        print("no worlds registered")
        return 0
    width = max(len(name) for name, _, _ in shown)
    source_width = max(len(source) for _, source, _ in shown)
    for name, source, description in shown:
        print(f"{name:<{width}}  {source:<{source_width}}  {description}")
    for problem in worlds.load_problems():
        print(f"({problem})")
    return 0
