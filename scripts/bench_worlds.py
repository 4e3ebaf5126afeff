"""Per-step cost of every registered world, written to docs/benchmarks.md section "worlds".

A world step is what ``world.step(action)`` costs: for the MuJoCo worlds that is
actuation, physics, offscreen rendering and pixelization. Each world is reset, warmed
up for 50 steps, then timed over ``--steps`` steps of random one-hot actions; the
table gives the median and 90th-percentile wall-clock milliseconds per step and the
median CPU milliseconds per step (which other processes' load does not inflate). The mural world is
also timed at several camera resolutions, to show what its default costs.

Prefix adapters (``dmc:``, ``gym:``) are skipped unless named on the command line::

    python scripts/bench_worlds.py                      # every registered world
    python scripts/bench_worlds.py mural dmc:reacher-easy --steps 500
    python scripts/bench_worlds.py --no-doc             # print only
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

import worlds  # noqa: E402
from testbed import benchdoc
from worlds.render import ensure_backend  # noqa: E402

MURAL_RESOLUTIONS = (40, 64, 100, 200)
SPEED_BAR_MS = 1.0


def time_world(name: str, steps: int, **options) -> dict:
    """Median and 90th-percentile wall-clock ms, and median CPU ms, per ``world.step`` of ``name`` over ``steps`` random one-hot actions."""
    world = worlds.make(name, **options)
    try:
        rng = np.random.default_rng(0)
        world.reset(seed=0)
        actions = np.eye(world.n_actions)[rng.integers(world.n_actions, size=steps + 50)]
        seconds = np.empty(steps)
        cpu = np.empty(steps)
        for i, action in enumerate(actions):
            t0, c0 = time.perf_counter(), time.process_time()
            world.step(action)
            if i >= 50:
                seconds[i - 50] = time.perf_counter() - t0
                cpu[i - 50] = time.process_time() - c0
        return {
            "world": name,
            "options": options,
            "n_observations": world.n_observations,
            "n_actions": world.n_actions,
            "median_ms": float(np.median(seconds) * 1e3),
            "p90_ms": float(np.percentile(seconds, 90) * 1e3),
            "cpu_ms": float(np.median(cpu) * 1e3),
        }
    finally:
        world.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "names", nargs="*", help="worlds to time (default: every registered world without a prefix)"
    )
    parser.add_argument(
        "--steps", type=int, default=2000, help="timed steps per world (default 2000)"
    )
    parser.add_argument(
        "--no-doc", action="store_true", help="print the table without writing docs/benchmarks.md"
    )
    args = parser.parse_args(argv)
    if args.steps < 10:
        parser.error(f"--steps must be at least 10, got {args.steps}")

    backend = ensure_backend()
    names = args.names or [name for name in worlds.available() if not name.endswith(":<name>")]
    rows = []
    for name in names:
        try:
            rows.append(time_world(name, args.steps))
        except Exception as error:  # a broken world is reported, not fatal to the table
            rows.append({"world": name, "error": f"{type(error).__name__}: {error}"})
        row = rows[-1]
        print(
            f"{name:28s} "
            + (
                f"{row['median_ms']:8.3f} ms median  {row['p90_ms']:8.3f} ms p90  {row['cpu_ms']:8.3f} ms CPU"
                if "error" not in row
                else row["error"]
            ),
            flush=True,
        )

    sweep = []
    if "mural" in names:
        for resolution in MURAL_RESOLUTIONS:
            sweep.append(time_world("mural", args.steps, resolution=resolution))
            print(
                f"mural resolution={resolution:<4d} {sweep[-1]['median_ms']:8.3f} ms median  {sweep[-1]['cpu_ms']:8.3f} ms CPU",
                flush=True,
            )

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines = [
        f"Milliseconds per `world.step` (median and 90th percentile over {args.steps} steps of random one-hot actions, "
        f"after 50 warm-up steps; one process; OpenGL backend `{backend}`; 1-minute load average {load:.1f} "
        f"on {os.cpu_count()} cores when the run ended: under a load above about 1 the wall-clock figures include waiting for a core, "
        f"while the CPU column (this process's CPU time per step, all its threads) does not). "
        f"MuJoCo worlds include actuation, physics, offscreen rendering and pixelization. "
        f"Produced by `scripts/bench_worlds.py`.",
        "",
        "| world | observations | actions | median ms/step | p90 ms/step | median CPU ms/step |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for row in rows:
        if "error" in row:
            lines.append(f"| {row['world']} | | | failed: {row['error']} | | |")
        else:
            lines.append(
                f"| {row['world']} | {row['n_observations']} | {row['n_actions']} | {row['median_ms']:.3f} | {row['p90_ms']:.3f} | {row['cpu_ms']:.3f} |"
            )
    if sweep:
        lines += [
            "",
            f"The mural world at other camera resolutions (the default is 64x64; the speed bar is {SPEED_BAR_MS:g} ms median):",
            "",
            "| camera resolution | median ms/step | p90 ms/step | median CPU ms/step |",
            "|---:|---:|---:|---:|",
        ]
        lines += [
            f"| {r['options']['resolution']}x{r['options']['resolution']} | {r['median_ms']:.3f} | {r['p90_ms']:.3f} | {r['cpu_ms']:.3f} |"
            for r in sweep
        ]
    markdown = "## World step cost\n\n" + "\n".join(lines)
    if not args.no_doc:
        benchdoc.update_section("worlds", markdown)
        print(f"wrote section 'worlds' of {benchdoc.DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
