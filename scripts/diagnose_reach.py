"""What an agent does on reach: does it move toward the target, or earn its reward by holding still?

A last-half reward mixes reaching with not paying the energy cost (a random agent loses
about 0.05 a step to it). This script runs agents on ``reach`` and, over the last
``--window`` steps of each run, counts what their steps did:

- ``inside``: fraction of steps that end with the fingertip within the target's radius;
- ``idle out`` / ``idle in``: of the steps begun outside (inside) the target, the fraction with
  no command issued;
- ``closer``: of the steps begun outside the target with a command issued (and no target jump
  during the step), the fraction after which the fingertip is nearer the target. Choosing a
  direction at random gives about 0.5; the expert about 1;
- ``at limit``: fraction of steps ending with a held command at its joint's range limit;
- ``distance``: the median fingertip-to-target distance, metres.

    python scripts/diagnose_reach.py [--agents becca expert random] [--seeds 3] [--steps 50000]
        [--window 5000] [--config '{"reward_potential": 1.0}'] [--jobs 2]

Prints a markdown table; docs/notebook/experiments.md cites it (session 17).
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

import becca

COLUMNS = ("last-half", "inside", "idle out", "idle in", "closer", "at limit", "distance")


class StepCounts(becca.Callback):
    """Per step of the last ``window`` steps: distance before and after, the command issued,
    whether the target jumped, and whether a held command ended at its joint's limit."""

    def __init__(self, steps: int, window: int) -> None:
        self.first = max(steps - window, 0)
        self.rows: list[tuple[float, float, bool, bool, bool]] = []
        self._before = 0.0
        self._target = np.zeros(2)

    def on_start(self, agent, world, observation, steps, seed) -> None:
        self._before, self._target = world.distance(), world.physics.target()[:2].copy()

    def on_step(self, step, agent, world) -> None:
        after, target = world.distance(), world.physics.target()[:2].copy()
        if step.index >= self.first:
            ranges, command = world.physics.ranges, world.physics.command()
            at_limit = bool(
                np.any(np.isclose(command, ranges[:, 0]) | np.isclose(command, ranges[:, 1]))
            )
            jumped = not np.array_equal(target, self._target)
            self.rows.append((self._before, after, bool(np.any(step.action)), jumped, at_limit))
        self._before, self._target = after, target


def diagnose(
    agent: str, seed: int, steps: int, window: int, config: dict | None = None
) -> dict[str, Any]:
    """Run ``agent`` (a kind of :func:`becca.baselines.make_agent`) on reach from ``seed`` for
    ``steps`` steps; return the counts of the module docstring over the last ``window`` steps."""
    from testbed.cell import make_pair

    if window < 2 or window > steps:
        raise ValueError(f"window is {window}, expected 2 to steps ({steps})")
    world, agent_obj, world_seed = make_pair("reach", agent, seed, config=config)
    counts = StepCounts(steps, window)
    try:
        result = becca.run(agent_obj, world, steps, seed=world_seed, callbacks=[counts])
        radius = world.target_size
    finally:
        world.close()
    before, after, acted, jumped, at_limit = (np.array(column) for column in zip(*counts.rows))
    outside = before > radius
    moved = outside & acted & ~jumped
    return {
        "agent": agent,
        "seed": seed,
        "last-half": result.last_half_mean,
        "inside": float(np.mean(after <= radius)),
        "idle out": float(np.mean(~acted[outside])) if outside.any() else float("nan"),
        "idle in": float(np.mean(~acted[~outside])) if (~outside).any() else float("nan"),
        "closer": float(np.mean(after[moved] < before[moved])) if moved.any() else float("nan"),
        "at limit": float(np.mean(at_limit)),
        "distance": float(np.median(after)),
    }


def table(rows: list[dict[str, Any]]) -> str:
    """The rows as a markdown table, one line per agent and seed."""
    lines = [
        "| agent | seed | " + " | ".join(COLUMNS) + " |",
        "|---|---:|" + "---:|" * len(COLUMNS),
    ]
    for row in rows:
        cells = " | ".join(f"{row[c]:.3f}" for c in COLUMNS)
        lines.append(f"| {row['agent']} | {row['seed']} | {cells} |")
    return "\n".join(lines)


def _one(args: tuple) -> dict[str, Any]:
    return diagnose(*args)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--agents", nargs="+", default=["becca", "expert", "random"])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument("--window", type=int, default=5_000)
    parser.add_argument("--config", type=json.loads, default=None, help="becca.Config fields, JSON")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    jobs = [
        (agent, seed, args.steps, args.window, args.config if agent == "becca" else None)
        for agent in args.agents
        for seed in range(args.seeds)
    ]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(_one, jobs))
    print(table(rows))


if __name__ == "__main__":
    main()
