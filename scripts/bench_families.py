"""Benchmark the families of worlds: each class of problem over many variants and agent seeds.

Every class of :mod:`worlds.families` (joint cues, delayed reward, memory, deep
exploration, noise, continuous state, distractors) runs in one variant per seed given
(its parameters drawn from that seed), with ``--repeats`` agent seeds each, through the
testbed's pool. Each BECCA (and tabular Q-learning) run is scored against random and
the expert of the same variant and seed: (agent - random) / (expert - random) over the
second half of the run. The table gives, per class, the median and the 10th percentile
of the normalized scores (numpy's linear interpolation), with the seeds it used.
Settings are chosen on seeds 0-11 and reported on seeds 100-111.

    python scripts/bench_families.py --seeds 100-111 [--steps 20000] [--repeats 1]
        [--classes joint memory ...] [--agents becca random expert qlearning] [--jobs 1]
        [--out out/bench_families.json] [--doc [docs/benchmarks.md]] [--from-json]
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run as a file: the testbed is importable either way

from testbed import bench, benchdoc
from testbed.pool import run_cells
from worlds.families import FAMILIES

OUT = ROOT / "out" / "bench_families.json"
AGENTS = ("becca", "random", "expert", "qlearning")
SCORED = ("becca", "qlearning")  # the agents whose normalized scores are reported
TARGET_MEDIAN, TARGET_P10 = 0.8, 0.6  # issue 44's target for every class, at 20,000 steps
SECTION = "families"


def parse_seeds(words: Sequence[str]) -> list[int]:
    """Seeds from words such as ``100-111`` (inclusive) or ``3``; ``ValueError`` for anything else."""
    seeds: list[int] = []
    for word in words:
        low, dash, high = word.partition("-")
        try:
            span = range(int(low), int(high) + 1) if dash else [int(low)]
        except ValueError:
            raise ValueError(
                f"--seeds: {word!r} is not a seed or a range such as 100-111"
            ) from None
        if not span or min(span) < 0:
            raise ValueError(f"--seeds: {word!r} gives no non-negative seeds")
        seeds.extend(span)
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"--seeds: a seed is given twice in {' '.join(words)}")
    return seeds


def seed_text(seeds: Sequence[int]) -> str:
    """Seeds as short text: ``100-111`` for a run of consecutive seeds, else a list."""
    seeds = sorted(seeds)
    if len(seeds) > 2 and seeds == list(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(map(str, seeds))


def specs_for(
    classes: Sequence[str], seeds: Sequence[int], repeats: int, agents: Sequence[str], steps: int
) -> list[dict[str, Any]]:
    """One cell per class x variant (a seed) x repeat x agent; repeat r runs with seed ``1000 r + variant``."""
    return [
        {
            "world": f"family:{name}",
            "agent": agent,
            "seed": 1000 * r + variant,
            "steps": steps,
            "options": {"variant": variant},
        }
        for name in classes
        for variant in seeds
        for r in range(repeats)
        for agent in agents
    ]


def scores(cells: list[dict[str, Any]]) -> list[float]:
    """Each cell's normalized score against the random and expert runs of its own variant and seed."""
    keyed = [{**c, "world": f"{c['world']} variant {c['options']['variant']}"} for c in cells]
    return bench.normalized_scores(keyed)


def _quantile(values: list[float], q: float) -> float:
    values = [v for v in values if not math.isnan(v)]
    return float(np.percentile(values, q)) if values else math.nan


def _raw(cells: list[dict[str, Any]], world: str, agent: str) -> float:
    """The median last-half reward per step of ``agent``'s runs in ``world``."""
    values = [
        c["last_half_mean"]
        for c in cells
        if c["world"] == world and c["agent"] == agent and not c.get("error")
    ]
    return float(np.median(values)) if values else math.nan


def summary(cells: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per class and scored agent: runs, median, 10th percentile, min, mean, ms/step, raw baselines."""
    norm = scores(cells)
    rows = []
    for world in dict.fromkeys(c["world"] for c in cells):
        for agent in SCORED:
            mine = [
                (s, c) for s, c in zip(norm, cells) if c["world"] == world and c["agent"] == agent
            ]
            if not mine:
                continue
            values = [s for s, _ in mine]
            good = [c for _, c in mine if not c.get("error")]
            rows.append(
                {
                    "class": world.split(":", 1)[1],
                    "agent": agent,
                    "runs": len(good),
                    "failed": len(mine) - len(good),
                    "median": _quantile(values, 50),
                    "p10": _quantile(values, 10),
                    "min": _quantile(values, 0),
                    "mean": float(np.nanmean(values)) if good else math.nan,
                    "ms_per_step": float(np.median([c["agent_ms_per_step"] for c in good]))
                    if good
                    else math.nan,
                    "random": _raw(cells, world, "random"),
                    "expert": _raw(cells, world, "expert"),
                }
            )
    return rows


def table(cells: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    """The markdown section: how it was made, the per-class table, and every variant's scores."""
    seeds = seed_text(meta["seeds"])
    lines = [
        "## Families of worlds (`scripts/bench_families.py`)",
        "",
        (
            f"Every class of `worlds.families`, one variant per seed **{seeds}** (its parameters drawn from the seed), "
            f"{meta['repeats']} agent seed(s) per variant, {meta['steps']:,} steps per run, "
            f"{meta['jobs']} parallel job(s), {meta['wall_seconds'] / 60:.1f} min wall-clock. "
            f"Made with `{meta['command']}` at revision `{meta['revision']}`. "
            "normalized = (agent - random) / (expert - random) over the second half of each run, against the random "
            "and expert runs of the same variant and seed; p10 is the 10th percentile over runs (numpy's linear "
            "interpolation); *random* and *expert* are the median last-half reward per step of those baselines. "
            f"Target (issue 44): median >= {TARGET_MEDIAN} and p10 >= {TARGET_P10} for every class, with the default `Config()`."
        ),
        "",
        f"| class | agent | runs (seeds {seeds}) | median | p10 | min | mean | met | agent ms/step | random | expert |",
        "|---|---|---:|---:|---:|---:|---:|---|---:|---:|---:|",
    ]
    for row in summary(cells):
        met = ""
        if row["agent"] == "becca":
            met = "yes" if row["median"] >= TARGET_MEDIAN and row["p10"] >= TARGET_P10 else "**no**"
        runs = f"{row['runs']}" + (f" ({row['failed']} failed)" if row["failed"] else "")
        lines.append(
            f"| {row['class']} | {row['agent']} | {runs} | {row['median']:.2f} | {row['p10']:.2f} | "
            f"{row['min']:.2f} | {row['mean']:.2f} | {met} | {row['ms_per_step']:.3f} | "
            f"{row['random']:+.3f} | {row['expert']:+.3f} |"
        )
    lines += [
        "",
        f"Every variant (seeds {seeds}): its parameters, and the normalized score of each run.",
        "",
    ]
    lines += [
        "| class | variant | parameters | " + " | ".join(SCORED) + " |",
        "|---|---:|---|" + "---:|" * len(SCORED),
    ]
    norm = scores(cells)
    for world in dict.fromkeys(c["world"] for c in cells):
        for variant in dict.fromkeys(c["options"]["variant"] for c in cells if c["world"] == world):
            here = [
                (s, c)
                for s, c in zip(norm, cells)
                if c["world"] == world and c["options"]["variant"] == variant
            ]
            parameters = next((c.get("parameters") for _, c in here if c.get("parameters")), {})
            text = ", ".join(
                f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}"
                for k, v in parameters.items()
                if k != "variant"
            )
            cols = [
                ", ".join(f"{s:.2f}" for s, c in here if c["agent"] == agent) or "—"
                for agent in SCORED
            ]
            lines.append(
                f"| {world.split(':', 1)[1]} | {variant} | {text} | " + " | ".join(cols) + " |"
            )
    errors = [
        f"{c['world']} variant {c['options']['variant']}/{c['agent']} seed {c['seed']}: {c['error']}"
        for c in cells
        if c.get("error")
    ]
    if errors:
        lines += ["", "Failed runs:", *[f"- {e}" for e in errors]]
    return "\n".join(lines)


def parameters_of(name: str, variant: int) -> dict[str, Any]:
    """The parameters variant ``variant`` of family ``name`` draws (its world's options)."""
    world = FAMILIES[name](variant=variant)
    try:
        return dict(world.options)
    finally:
        world.close()


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--seeds",
        nargs="+",
        default=["100-111"],
        help="variant seeds, e.g. 100-111 or 0 1 2 (default 100-111)",
    )
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument(
        "--repeats", type=int, default=1, help="agent seeds per variant (default 1)"
    )
    parser.add_argument("--classes", nargs="+", choices=list(FAMILIES), default=list(FAMILIES))
    parser.add_argument("--agents", nargs="+", choices=AGENTS, default=list(AGENTS))
    parser.add_argument(
        "--jobs", type=int, default=None, help="parallel processes (default: every core)"
    )
    parser.add_argument(
        "--out", type=Path, default=OUT, help=f"the cells as JSON (default {OUT.relative_to(ROOT)})"
    )
    parser.add_argument(
        "--doc",
        type=Path,
        nargs="?",
        const=benchdoc.DOC,
        default=None,
        help="write the table into this markdown file's section 'families' (default docs/benchmarks.md)",
    )
    parser.add_argument(
        "--from-json", action="store_true", help="write the table from --out without running"
    )
    args = parser.parse_args(argv)
    try:
        seeds = parse_seeds(args.seeds)
    except ValueError as error:
        parser.error(str(error))
    if args.steps < 2 or args.repeats < 1:
        parser.error(
            f"--steps must be >= 2 and --repeats >= 1, got {args.steps} and {args.repeats}"
        )
    if not {"random", "expert"} <= set(args.agents):
        parser.error(
            "--agents must include random and expert: every score is normalized against them"
        )
    if args.from_json:
        if not args.out.is_file():
            parser.error(f"--from-json: no file {args.out}")
        saved = json.loads(args.out.read_text())
        cells, meta = saved["cells"], saved["meta"]
    else:
        started = time.perf_counter()
        specs = specs_for(args.classes, seeds, args.repeats, args.agents, args.steps)
        results, interrupted = run_cells(specs, jobs=args.jobs, progress=True)
        cells = [cell.as_dict() for cell in results]
        drawn = {(n, v): parameters_of(n, v) for n in args.classes for v in seeds}
        for cell in cells:
            cell["parameters"] = drawn[(cell["world"].split(":", 1)[1], cell["options"]["variant"])]
        meta = {
            "date": datetime.datetime.now().isoformat(timespec="seconds"),
            "seeds": seeds,
            "repeats": args.repeats,
            "steps": args.steps,
            "classes": list(args.classes),
            "agents": list(args.agents),
            "jobs": int(args.jobs or os.cpu_count() or 1),
            "wall_seconds": time.perf_counter() - started,
            "interrupted": interrupted,
            "revision": bench.revision(),
            "command": "python scripts/bench_families.py "
            + " ".join(sys.argv[1:] if argv is None else argv),
            "machine": benchdoc.machine(),
        }
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(bench._json_ready({"meta": meta, "cells": cells})) + "\n")
    markdown = table(cells, meta)
    if args.doc is not None:
        benchdoc.update_section(SECTION, markdown, doc=args.doc)
    print(markdown)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
