"""``becca bench``: worlds x agents x seeds in parallel; a table, JSON and a plot (and with
``--doc``, the classic section of docs/benchmarks.md)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import UsageError, sigterm_as_ctrl_c


def add_parser(commands) -> None:
    """Add ``bench`` to the subcommands ``commands``."""
    from ..bench import AGENTS, CLASSIC_WORLDS, DEFAULT_AGENTS

    p = commands.add_parser(
        "bench", help="run worlds x agents x seeds in parallel and tabulate the scores"
    )
    p.add_argument(
        "--worlds",
        nargs="+",
        default=list(CLASSIC_WORLDS),
        metavar="WORLD",
        help="default: the classic worlds",
    )
    p.add_argument(
        "--agents",
        nargs="+",
        default=list(DEFAULT_AGENTS),
        choices=AGENTS,
        metavar="AGENT",
        help=f"any of {' '.join(AGENTS)}; default: {' '.join(DEFAULT_AGENTS)}",
    )
    p.add_argument("--seeds", type=int, default=5, help="number of seeds, 0..N-1 (default 5)")
    p.add_argument("--steps", type=int, default=20_000, help="steps per run (default 20000)")
    p.add_argument(
        "--jobs", type=int, default=None, help="parallel processes (default: one per core)"
    )
    p.add_argument(
        "--out",
        default="out/bench",
        metavar="DIR",
        help="where results.json, table.md and curves.png go (default out/bench)",
    )
    p.add_argument(
        "--doc",
        action="store_true",
        help="also write the table into docs/benchmarks.md (section 'classic') and the plot into docs/figures/bench_classic.png",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    from .. import bench

    if args.seeds < 1:
        raise UsageError(f"--seeds must be a positive integer, got {args.seeds}")
    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs must be a positive integer, got {args.jobs}")
    if args.steps < 2:
        raise UsageError(f"--steps must be at least 2, got {args.steps}")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {args.out!r} is a file, expected a directory")
    with sigterm_as_ctrl_c() as stop:
        results = bench.run_bench(
            args.worlds,
            args.agents,
            range(args.seeds),
            args.steps,
            jobs=args.jobs,
            progress=not args.quiet,
        )
    print(bench.table_markdown(results["cells"]))
    from ..progress import flat_reward_lines

    for line in flat_reward_lines(results["cells"]):
        print(f"becca: {line}", file=sys.stderr)
    paths = bench.write_outputs(results, out)
    print(
        f"\nresults: {paths['json']}\ntable:   {paths['table']}\nplot:    {paths['plot']}",
        file=sys.stderr,
    )
    if args.doc:
        from testbed import benchdoc

        bench.write_doc(results)
        print(
            f"doc:     {benchdoc.DOC} (section 'classic'), {bench.DOC_FIGURE}",
            file=sys.stderr,
        )
    if results["meta"]["interrupted"]:
        return stop.status
    return 1 if any(c.get("error") for c in results["cells"]) else 0
