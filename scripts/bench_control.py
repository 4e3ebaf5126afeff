"""Benchmark control (issue 12): gym:CartPole-v1, scored by the mean episode length.

Each agent (BECCA with the default config, tabular Q-learning, random) runs
``--steps`` steps of ``gym:CartPole-v1`` with the world's default options (the reward is
-1 on the step the pole falls and 0 on every other; the env is reset after a fall or
after the time limit of 500 steps, and :class:`worlds.gym_adapter.GymWorld` counts
the episodes). The score is the mean length of the episodes that end in the second
half of the run: the steps of the second half over the episodes ending in it (an
episode cut by the time limit counts as one of 500 steps). Target: >= 195 steps.
Writes docs/benchmarks.md section "control".

    python scripts/bench_control.py [--seeds 3] [--steps 100000]
"""

from __future__ import annotations

import argparse
import json
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from testbed import benchdoc
from testbed.bench import revision

WORLD = "gym:CartPole-v1"
TARGET = 195
AGENTS = ("becca", "qlearning", "random")
OUT = Path(__file__).resolve().parents[1] / "out" / "bench_control.json"


def run_one(job: tuple[str, int, int, dict | None]) -> dict:
    """One agent's run; its episodes and falls in the second half and its mean episode length."""
    agent_kind, seed, steps, config = job
    os.environ.setdefault("MUJOCO_GL", "egl")
    import becca
    import worlds
    from becca.baselines import make_agent
    from becca.runner import Callback
    from testbed.cell import split_seed

    class Halves(Callback):
        """Counts the world's episodes and falls (terminations) in the second half."""

        def __init__(self) -> None:
            self.episodes_at_half = 0
            self.falls = 0

        def on_step(self, step, agent, world) -> None:
            if step.index + 1 == steps // 2:
                self.episodes_at_half = world.episodes
            if step.index + 1 > steps // 2 and world.terminated:
                self.falls += 1

    world_seed, agent_seed = split_seed(seed)
    world = worlds.make(WORLD)
    agent = make_agent(  # make_agent gives the config to BECCA only
        agent_kind, world, seed=agent_seed, config=becca.Config(**config) if config else None
    )
    halves = Halves()
    started = time.perf_counter()
    result = becca.run(agent, world, steps, seed=world_seed, callbacks=[halves])
    wall = time.perf_counter() - started
    episodes = world.episodes - halves.episodes_at_half
    second_half = steps - steps // 2
    world.close()
    return {
        "agent": agent_kind,
        "seed": seed,
        "steps": steps,
        "episodes_second_half": int(episodes),
        "falls_second_half": int(halves.falls),
        "mean_episode": second_half / max(episodes, 1),
        "last_half_mean": float(np.mean(result.rewards[steps // 2 :])),
        "wall_seconds": wall,
    }


def table(cells: list[dict], steps: int, seeds: int) -> str:
    lines = [
        "## Control: gym:CartPole-v1 (`scripts/bench_control.py`)",
        "",
        (
            f"`python scripts/bench_control.py --seeds {seeds} --steps {steps}` at revision "
            f"`{revision()}`: {steps:,} steps per run, seeds 0-{seeds - 1}, world defaults (-1 "
            "when the pole falls, 0 per step otherwise; reset after a fall or the 500-step time "
            "limit). *mean episode*: steps of the second half over the episodes that end in it "
            "(median over seeds, then every seed); *falls*: pole falls in the second half. "
            f"Target: BECCA >= {TARGET} steps."
        ),
        "",
        "| agent | mean episode, steps (median; seeds) | falls in the second half (seeds) | last-half reward | met |",
        "|---|---|---|---:|---|",
    ]
    for agent in AGENTS:
        mine = sorted((c for c in cells if c["agent"] == agent), key=lambda c: c["seed"])
        if not mine:
            continue
        lengths = [c["mean_episode"] for c in mine]
        median = float(np.median(lengths))
        met = ("yes" if median >= TARGET else "**no**") if agent == "becca" else ""
        lines.append(
            f"| {agent} | {median:.0f} ({', '.join(f'{x:.0f}' for x in lengths)}) | "
            f"{', '.join(str(c['falls_second_half']) for c in mine)} | "
            f"{np.median([c['last_half_mean'] for c in mine]):+.4f} | {met} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--agents", nargs="+", choices=AGENTS, default=list(AGENTS))
    parser.add_argument(
        "--config",
        action="append",
        default=[],
        help="field=json: a becca.Config change for BECCA (an experiment; implies --no-doc)",
    )
    parser.add_argument("--no-doc", action="store_true", help="print the table only")
    args = parser.parse_args()
    if args.seeds < 1 or args.steps < 2:
        parser.error("--seeds must be at least 1 and --steps at least 2")
    config = {k: json.loads(v) for k, v in (item.split("=", 1) for item in args.config)}
    jobs = [
        (agent, seed, args.steps, config or None)
        for agent in args.agents
        for seed in range(args.seeds)
    ]
    with ProcessPoolExecutor(args.jobs) as pool:
        cells = list(pool.map(run_one, jobs))
    markdown = table(cells, args.steps, args.seeds)
    print(markdown)
    if not (args.no_doc or config or set(args.agents) != set(AGENTS)):
        OUT.parent.mkdir(exist_ok=True)
        OUT.write_text(json.dumps(cells, indent=1))
        benchdoc.update_section("control", markdown)


if __name__ == "__main__":
    main()
