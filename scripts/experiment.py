"""Quick learning experiments for the lab notebook (docs/notebook/experiments.md).

Runs BECCA with Config changes on worlds with options, over seeds, in parallel, and
prints each run's normalized score (against the same seed's random and expert runs,
cached in out/experiment-cache.json) and the median.

    python scripts/experiment.py grid_1D_noise@n_distractors=16 --seeds 3 --steps 20000 \
        --config relevance=\"value\" --config similarity_threshold=0.8
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

CACHE = Path(__file__).resolve().parents[1] / "out" / "experiment-cache.json"


def parse_world(spec: str) -> tuple[str, dict]:
    """``name@key=value,key=value`` (values in JSON, else strings) -> (name, options)."""
    name, _, rest = spec.partition("@")
    options = {}
    for item in filter(None, rest.split(",")):
        key, value = item.split("=", 1)
        try:
            options[key] = json.loads(value)
        except json.JSONDecodeError:
            options[key] = value
    return name, options


def one(job):
    world, options, agent, seed, steps, config = job
    os.environ.setdefault("MUJOCO_GL", "egl")
    from testbed.cell import run_cell

    cell = run_cell(world, agent, seed, steps, options=options, config=config).as_dict()
    return (
        job,
        cell["last_half_mean"],
        cell.get("stats", {}),
        cell["agent_ms_per_step"],
        cell["curve"],
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("worlds", nargs="+")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--config", action="append", default=[], help="field=json value")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--agent", default="becca")
    args = parser.parse_args()
    config = {}
    for item in args.config:
        key, value = item.split("=", 1)
        config[key] = json.loads(value)
    cache = json.loads(CACHE.read_text()) if CACHE.exists() else {}
    jobs, baseline_jobs = [], []
    for spec in args.worlds:
        world, options = parse_world(spec)
        for seed in range(args.seeds):
            jobs.append((world, options, args.agent, seed, args.steps, config or None))
            for kind in ("random", "expert"):
                if kind == "expert" and world.startswith(("gym:", "dmc:")):
                    continue
                key = json.dumps([world, options, kind, seed, args.steps], sort_keys=True)
                if key not in cache:
                    baseline_jobs.append((world, options, kind, seed, args.steps, None))
    with ProcessPoolExecutor(args.jobs) as pool:
        results = list(pool.map(one, baseline_jobs + jobs))
    for job, score, *_ in results[: len(baseline_jobs)]:
        world, options, kind, seed, steps, _ = job
        cache[json.dumps([world, options, kind, seed, steps], sort_keys=True)] = score
    CACHE.parent.mkdir(exist_ok=True)
    CACHE.write_text(json.dumps(cache))
    by_world: dict[str, list[float]] = {}
    for job, score, stats, ms, curve in results[len(baseline_jobs) :]:
        world, options, _, seed, steps, _ = job
        low = cache[json.dumps([world, options, "random", seed, steps], sort_keys=True)]
        key = json.dumps([world, options, "expert", seed, steps], sort_keys=True)
        high = cache.get(key)
        norm = (
            (score - low) / (high - low)
            if high is not None and abs(high - low) > 1e-12
            else float("nan")
        )
        label = f"{world} {options}" if options else world
        by_world.setdefault(label, []).append(norm if high is not None else score)
        curve_s = " ".join(f"{c:.2f}" for c in curve[:: max(1, len(curve) // 8)])
        print(
            f"{label} seed {seed}: reward {score:.3f} random {low:.3f} expert {high if high is None else round(high, 3)} "
            f"norm {norm:.2f} {stats} {ms * 1e3:.0f}us curve {curve_s}",
            flush=True,
        )
    print("config:", config or "default", file=sys.stderr)
    for label, scores in by_world.items():
        print(f"MEDIAN {label}: {np.median(scores):.2f}  ({', '.join(f'{s:.2f}' for s in scores)})")


if __name__ == "__main__":
    main()
