"""Measure the agent's variants: the paper's version, the default, and the default with one change undone.

Each variant is a ``becca.Config``; each runs on the same worlds and seeds, scored
against random and the expert of the same world and seed. Writes docs/benchmarks.md
section "variants".

    python scripts/bench_variants.py [--seeds 2] [--steps 10000] [--worlds ...]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from becca import Config  # noqa: E402
from testbed import bench  # noqa: E402

DEFAULT = Config()
VARIANTS = {
    "default": DEFAULT,
    "paper (Config.paper())": Config.paper(),
    # The general learner with one part taken out, each by its weight.
    "no coarse-coded value (coarse_weight 0: untried actions worth unknown_value, learned)": (
        DEFAULT.replace(coarse_weight=0.0)
    ),
    "no eligibility traces (coarse_trace 0: the coarse value learns from the last step only)": (
        DEFAULT.replace(coarse_trace=0.0)
    ),
    "no reward potential (reward_potential 0)": DEFAULT.replace(reward_potential=0.0),
    "no lookahead (effect_lookahead 0)": DEFAULT.replace(effect_lookahead=0.0),
    "no conjunction model in the lookahead (conjunction_effect 0)": DEFAULT.replace(
        conjunction_effect=0.0
    ),
    "created features count in the contexts (feature_context_weight 1)": DEFAULT.replace(
        feature_context_weight=1.0
    ),
    "no optimism for untried actions (unknown_value 0)": DEFAULT.replace(unknown_value=0.0),
    "working memory keeps a trace (the paper's decay 0.4)": DEFAULT.replace(
        working_memory_decay=0.4
    ),
    "random exploration on 2% of steps (alpha 0.02)": DEFAULT.replace(exploration=0.02),
    "paper's exploration (alpha 0.2)": DEFAULT.replace(exploration=0.2),
    # A reading Config.paper() replaced (docs/paper.md).
    "paper preset, threshold2 0.2 (its value before 2026-12-15)": Config.paper().replace(
        growth_threshold=0.2
    ),
}
PAPER_ROWS = 1  # the last rows change the paper preset, not the default
WORLDS = ("grid_1D", "grid_1D_ms", "grid_2D", "grid_2D_dc", "fruit", "image_1D", "mural")


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--steps", type=int, default=10_000)
    parser.add_argument("--worlds", nargs="+", default=list(WORLDS))
    parser.add_argument("--jobs", type=int, default=None)
    parser.add_argument("--no-doc", action="store_true")
    args = parser.parse_args()
    seeds = range(args.seeds)
    specs = [
        {"world": w, "agent": a, "seed": s, "steps": args.steps}
        for w in args.worlds
        for a in ("random", "expert")
        for s in seeds
    ]
    labels = []
    for label, config in VARIANTS.items():
        for w in args.worlds:
            for s in seeds:
                specs.append(
                    {
                        "world": w,
                        "agent": "becca",
                        "seed": s,
                        "steps": args.steps,
                        "config": config.to_dict(),
                    }
                )
                labels.append(label)
    started = time.perf_counter()
    results, interrupted = bench.run_cells(specs, jobs=args.jobs, progress=True)
    cells = [cell.as_dict() for cell in results]
    if interrupted:
        sys.exit("interrupted: nothing written")
    reference = {
        (c["world"], c["agent"], c["seed"]): c["last_half_mean"]
        for c in cells
        if c["agent"] != "becca"
    }
    scores: dict[tuple[str, str], list[float]] = {}
    for label, cell in zip(labels, [c for c in cells if c["agent"] == "becca"]):
        low, high = (
            reference[(cell["world"], "random", cell["seed"])],
            reference[(cell["world"], "expert", cell["seed"])],
        )
        scores.setdefault((label, cell["world"]), []).append(
            (cell["last_half_mean"] - low) / (high - low)
        )
    header = "| variant | " + " | ".join(args.worlds) + " | mean |"
    lines = [
        "## Agent variants (`scripts/bench_variants.py`)",
        "",
        f"Normalized score (agent - random) / (expert - random) over the second half of {args.steps:,}-step runs, "
        f"mean over {args.seeds} seeds (random and expert of the same world and seed); "
        f"{len(cells)} runs, {(time.perf_counter() - started) / 60:.1f} min on {args.jobs or 'all'} cores. "
        "Each row below the first two changes one thing of the default back toward the paper; "
        f"the last {PAPER_ROWS} change one reading of `Config.paper()` back to the one it replaced "
        "([docs/paper.md](paper.md)).",
        "",
        header,
        "|---|" + "---:|" * (len(args.worlds) + 1),
    ]
    for label in VARIANTS:
        means = [float(np.mean(scores[(label, w)])) for w in args.worlds]
        lines.append(
            f"| {label} | " + " | ".join(f"{m:.2f}" for m in means) + f" | {np.mean(means):.2f} |"
        )
    text = "\n".join(lines)
    print(text)
    if not args.no_doc:
        from testbed import benchdoc

        benchdoc.update_section("variants", text)


if __name__ == "__main__":
    main()
