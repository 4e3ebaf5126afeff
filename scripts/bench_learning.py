"""Benchmark learning what matters (issue 12): the target worlds with their options.

Each row is a world with options (irrelevant inputs, vision, arms, control, and the harder
``distracted:`` worlds of our own), BECCA against random, tabular Q-learning and the
expert (where the world has one), over seeds in parallel. Writes docs/benchmarks.md
section "learning" and docs/figures/bench_learning.png (learning curves).

    python scripts/bench_learning.py [--seeds 3] [--groups irrelevant vision arms control harder]
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from testbed import bench, benchdoc
from testbed.pool import run_cells

ROOT = Path(__file__).resolve().parents[1]
FIGURE = ROOT / "docs" / "figures" / "bench_learning.png"
OUT = ROOT / "out" / "bench_learning.json"
JUMPS = {"jump_fraction": 0.1, "energy_cost": 0.1}
HARD = {"n_noise": 32, "n_drift": 8}
# (group, label, world, options, steps, target normalized score or None)
ROWS = [
    ("irrelevant", "grid_1D_noise, 16 distractors", "grid_1D_noise", {"n_distractors": 16}, 20_000, 0.8),
    ("irrelevant", "grid_1D_noise, 64 distractors", "grid_1D_noise", {"n_distractors": 64}, 20_000, 0.8),
    ("vision", "mural natural, jumps", "mural", {"texture": "natural", "jump_fraction": 0.1}, 20_000, 0.8),
    *[
        ("vision", f"mural {t}, jumps, energy cost", "mural", {"texture": t, **JUMPS}, 20_000, 0.8)
        for t in ("bar", "bars", "cross")
    ],
    ("vision", "mural_2d", "mural_2d", {}, 20_000, 0.8),
    ("vision", "tracking", "tracking", {}, 20_000, 0.8),
    ("vision", "mural (defaults), 10,000 steps", "mural", {}, 10_000, 0.8),
    ("arms", "arm_camera", "arm_camera", {}, 50_000, 0.8),
    ("arms", "reach", "reach", {}, 50_000, 0.6),
    ("harder", "distracted:grid_2D, 32 flips, 8 drifting, offset 0.1", "distracted:grid_2D",
     {**HARD, "offset_drift": 0.1}, 20_000, None),
    ("harder", "distracted:mural natural, jumps, 32 flips, 8 drifting, offset 0.1", "distracted:mural",
     {"texture": "natural", "jump_fraction": 0.1, **HARD, "offset_drift": 0.1}, 20_000, None),
    ("harder", "distracted:tracking, 32 flips, 8 drifting", "distracted:tracking", HARD, 20_000, None),
]  # fmt: skip
AGENTS = ("becca", "random", "qlearning", "expert")


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--groups", nargs="+", default=["irrelevant", "vision", "arms", "harder"])
    parser.add_argument("--jobs", type=int, default=None)
    parser.add_argument(
        "--from-json", action="store_true", help=f"write the doc from {OUT.name} without running"
    )
    parser.add_argument(
        "--agents",
        nargs="+",
        choices=AGENTS,
        default=list(AGENTS),
        help=f"run only these agents and take the others' cells from {OUT.name} (a change to "
        "BECCA need not run the baselines again)",
    )
    args = parser.parse_args()
    rows = [r for r in ROWS if r[0] in args.groups]
    if args.from_json:
        cells = json.loads(OUT.read_text())
        write(rows, cells, args.seeds)
        return
    kept = []
    if set(args.agents) != set(AGENTS):
        saved = json.loads(OUT.read_text()) if OUT.exists() else []
        kept = [c for c in saved if c["agent"] not in args.agents]
        for _, label, *_ in rows:
            for agent in set(AGENTS) - set(args.agents):
                found = {c["seed"] for c in kept if c["world"] == label and c["agent"] == agent}
                if not set(range(args.seeds)) <= found:
                    parser.error(
                        f"{OUT} has no {agent} cells for {label!r}, seeds 0-{args.seeds - 1}"
                    )
    specs, labels = [], []
    for _group, label, world, options, steps, _ in rows:
        for agent in args.agents:
            for seed in range(args.seeds):
                specs.append(
                    {
                        "world": world,
                        "agent": agent,
                        "seed": seed,
                        "steps": steps,
                        "options": options,
                    }
                )
                labels.append(label)
    cells, _ = run_cells(specs, jobs=args.jobs, progress=True)
    cells = [c.as_dict() for c in cells]
    for cell, label in zip(cells, labels):
        cell["world"] = label  # so that scores pair each row's own random and expert runs
    cells = kept + cells
    OUT.parent.mkdir(exist_ok=True)
    OUT.write_text(json.dumps(cells))
    write(rows, cells, args.seeds, args.agents if kept else None)


def write(rows, cells, seeds: int, ran: list[str] | None = None) -> None:
    """The table of ``rows`` from ``cells`` into docs/benchmarks.md section "learning", and the curves."""
    scores = bench.normalized_scores(cells)
    lines = [
        "## Learning what matters (`scripts/bench_learning.py`)",
        "",
        "Issue 12's target worlds and our own harder ones: BECCA (default config), random, tabular Q-learning and",
        f"the expert, seeds 0-{seeds - 1}; normalized = (agent - random) / (expert - random) over the second half of each",
        "run, per seed against the same seed's random and expert; the table shows the median over seeds (and every seed).",
        f"Made with `python scripts/bench_learning.py --seeds {seeds}` at revision `{bench.revision()}`"
        + (
            f" (`--agents {' '.join(ran)}`: the other agents' cells are those of the previous full run, "
            f"kept in out/{OUT.name})."
            if ran
            else "."
        ),
        "Learning curves: [figures/bench_learning.png](figures/bench_learning.png).",
        "",
        "| group | world and options | steps | BECCA normalized (median; seeds) | Q-learning | target | met | BECCA pairs |",
        "|---|---|---:|---|---:|---:|---|---:|",
    ]
    for group, label, _world, _options, steps, target in rows:
        mine = [
            (s, c) for s, c in zip(scores, cells) if c["world"] == label and c["agent"] == "becca"
        ]
        q = [s for s, c in zip(scores, cells) if c["world"] == label and c["agent"] == "qlearning"]
        values = [s for s, _ in mine]
        median = float(np.median(values)) if values else math.nan
        met = "" if target is None else ("yes" if median >= target else "**no**")
        pairs = [c["stats"].get("pairs", 0) for _, c in mine]
        lines.append(
            f"| {group} | {label} | {steps:,} | {median:.2f} ({', '.join(f'{v:.2f}' for v in values)}) | "
            f"{np.median(q):.2f} | {'' if target is None else f'>= {target}'} | {met} | {int(np.median(pairs))} |"
        )
    bench.plot_curves(cells, FIGURE)
    benchdoc.update_section("learning", "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
