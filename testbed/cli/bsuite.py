"""``becca bsuite IDS|quick|full``: bsuite ids x agents x seeds with bsuite's CSV logs, scored by
bsuite's own analysis; resumable (:mod:`testbed.bsuite_sweep`, :mod:`testbed.bsuite_score`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import UsageError, seed_value, sigterm_as_ctrl_c

DEFAULT_AGENTS = ("becca", "random")


def add_parser(commands) -> None:
    """Add ``bsuite`` to the subcommands ``commands``."""
    p = commands.add_parser(
        "bsuite",
        help="run bsuite ids (quick, full, experiments or ids) x agents x seeds; bsuite's scores and plots",
    )
    p.add_argument(
        "ids",
        nargs="+",
        help="quick (one id per experiment and memory_len, deep_sea, umbrella_length at more sizes), "
        "full (all 468), experiment names (all their ids) or ids like deep_sea/0",
    )
    p.add_argument(
        "--agents",
        nargs="+",
        default=list(DEFAULT_AGENTS),
        help="becca, becca-paper, random, qlearning (where observations are discrete), dqn, ppo "
        "(the ppo extra); default: becca random",
    )
    p.add_argument(
        "--seeds", type=int, default=3, help="agent seeds 0..N-1 per id and agent (default 3)"
    )
    p.add_argument(
        "--first-seed", type=seed_value, default=0, help="the first agent seed (default 0)"
    )
    p.add_argument(
        "--backend", choices=("local", "ray"), default="local", help="local processes or Ray tasks"
    )
    p.add_argument("--address", metavar="ADDR", help="Ray cluster to join (with --backend ray)")
    p.add_argument(
        "--jobs", type=int, default=None, help="parallel processes (default: one per core)"
    )
    p.add_argument(
        "--out", metavar="DIR", default="out/bsuite", help="results directory (default out/bsuite)"
    )
    p.add_argument(
        "--report-only", action="store_true", help="score what is in --out without running anything"
    )
    p.add_argument(
        "--doc",
        action="store_true",
        help="write the tables into docs/benchmarks.md (section bsuite) and the radar and bar plots into docs/figures/",
    )
    p.add_argument("--quiet", action="store_true", help="no line per finished run")
    p.set_defaults(func=command)


def command(args: argparse.Namespace) -> int:
    from .. import bsuite_score, bsuite_sweep

    if args.jobs is not None and args.jobs < 1:
        raise UsageError(f"--jobs must be a positive integer, got {args.jobs}")
    if args.seeds < 1:
        raise UsageError(f"--seeds must be a positive integer, got {args.seeds}")
    if args.address is not None and args.backend != "ray":
        raise UsageError("--address goes with --backend ray")
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise UsageError(f"--out {args.out!r} is a file, expected a directory")
    ids = bsuite_sweep.resolve_ids(args.ids)  # a ValueError naming the valid form: exit 2
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    result = None
    if not args.report_only:
        with sigterm_as_ctrl_c() as stop:
            result = bsuite_sweep.run(
                ids,
                args.agents,
                seeds,
                args.out,
                backend=args.backend,
                address=args.address,
                jobs=args.jobs,
                progress=not args.quiet,
            )
    paths = bsuite_score.write_report(args.out)
    print(paths["summary"].read_text())
    if args.doc:
        import shutil

        from .. import benchdoc

        command = (
            " ".join(["becca", *sys.argv[1:]]) if sys.argv[1:2] == ["bsuite"] else "becca bsuite"
        )
        benchdoc.update_section("bsuite", bsuite_score.doc_markdown(args.out, command))
        for plot in ("radar", "bar"):
            if plot in paths:
                shutil.copyfile(paths[plot], benchdoc.docs_dir() / "figures" / f"bsuite-{plot}.png")
        print(f"docs: {benchdoc.DOC}", file=sys.stderr)
    if result is not None:
        print(
            f"{len(ids)} ids: {result['ran']} runs ended, {result['skipped']} already complete, "
            f"{result['failed']} failed, {result['not_applicable']} agent-id pairs not applicable"
            + (" (interrupted: rerun to go on)" if result["interrupted"] else ""),
            file=sys.stderr,
        )
    print("\n".join(f"{name}: {path}" for name, path in paths.items()), file=sys.stderr)
    if result is not None and result["interrupted"]:
        return stop.status
    return 1 if result is not None and result["failed"] else 0
