"""``becca sweep``: run a sweep file (worlds, options, agents, settings, seeds); resumable."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import UsageError, sigterm_as_ctrl_c


def add_parser(commands) -> None:
    """Add ``sweep`` to the subcommands ``commands``."""
    p = commands.add_parser(
        "sweep", help="run a sweep file: worlds x options x agents x config x seeds; resumable"
    )
    p.add_argument("file", help="the sweep's TOML file (see examples/sweeps/ and testbed/sweep/)")
    p.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="local: a process pool here (default); ray: Ray tasks",
    )
    p.add_argument(
        "--address",
        metavar="ADDR",
        help="Ray cluster to join, e.g. 'auto' or HOST:6379 (default: RAY_ADDRESS, else start Ray here)",
    )
    p.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="parallel processes here, or CPUs of a Ray started here (default: one per core)",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        help="where results.csv, summary.png and logs/ go (default: the file's 'out', else out/sweeps/NAME)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    import importlib.util

    from .. import sweep

    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs must be a positive integer, got {args.jobs}")
    if args.address is not None and args.backend != "ray":
        raise UsageError("--address goes with --backend ray")
    if args.backend == "ray" and importlib.util.find_spec("ray") is None:
        raise UsageError(
            "--backend ray needs Ray, which is not installed: .venv/bin/pip install -e '.[ray]'"
        )
    if args.out is not None and Path(args.out).exists() and not Path(args.out).is_dir():
        raise UsageError(f"--out {args.out!r} is a file, expected a directory")
    spec = sweep.load(args.file)  # a SweepFileError (ValueError) names the file and key: exit 2
    with sigterm_as_ctrl_c() as stop:
        result = sweep.run(
            spec,
            args.out,
            backend=args.backend,
            address=args.address,
            jobs=args.jobs,
            progress=not args.quiet,
        )
    print(sweep.summary_markdown(result.rows))
    from ..progress import flat_reward_lines

    for line in flat_reward_lines(result.rows):
        print(f"becca: {line}", file=sys.stderr)
    done = f"{len(spec)} cells: {result.ran} run, {result.skipped} already done, {result.failed} failed"
    if result.interrupted:
        done += f", {len(spec) - result.skipped - result.ran} not run (interrupted: rerun to go on)"
    print(f"\n{done}\ntable: {result.table}\nplot:  {result.plot}", file=sys.stderr)
    if result.interrupted:
        return stop.status
    return 1 if result.failed else 0
