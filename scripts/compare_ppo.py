"""PPO and DQN beside BECCA at the same step counts, written to docs/benchmarks.md section "ppo".

Both learn online from the first step, and both are scored the way ``becca bench``
scores a run: the mean reward per step over the second half of the run
(``last_half_mean``), plus the mean over the whole run. BECCA (and the random agent,
for scale) run through :func:`testbed.cell.run_cell`; PPO is stable-baselines3's
``PPO("MlpPolicy")`` learning in the same world through the Gymnasium adapter
(:class:`worlds.gym_adapter.BeccaEnv`: the world's observation as a float32 Box,
``Discrete(n_actions + 1)`` actions with 0 = no action, episodes cut every 1000 steps
as in the registered ``becca/<name>-v0`` envs; BECCA worlds never end, so the cut is
bookkeeping only, and PPO bootstraps through it). The reward of every step PPO takes
while learning is recorded, so the two columns measure the same thing: reward earned
while learning. PPO uses stable-baselines3's defaults except ``n_steps`` (rollout
length, default 1024 here so a 10,000-step run makes ten updates), on one CPU thread.
DQN (``--algorithms ppo dqn``) is stable-baselines3's ``DQN("MlpPolicy")`` with its defaults
except ``learning_starts`` (1,000 steps, so that a short run learns). Tabular Q-learning
(``becca.baselines``) runs beside them.

Needs the optional extra ``ppo`` (stable-baselines3, which needs torch: install the
CPU build first, ``pip install torch==2.13.0``, then ``pip install -e '.[ppo]'``).
Not part of the test suite.

    python scripts/compare_ppo.py                                # mural, reach, grid_2D; 10,000 steps; 2 seeds
    python scripts/compare_ppo.py --worlds mural_2d tracking arm_camera --algorithms ppo dqn --steps 20000
    python scripts/compare_ppo.py --worlds reach --steps 2000 --seeds 1 --no-doc
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from testbed import benchdoc

WORLDS = ("mural", "reach", "grid_2D")


def run_ppo(world: str, seed: int, steps: int, n_steps: int, algorithm: str = "ppo") -> dict:
    """PPO (or DQN) learning for ``steps`` steps in ``world``; the reward of each step it took,
    scored like a bench cell."""
    import gymnasium
    import torch
    from stable_baselines3 import DQN, PPO

    from testbed.bench import split_seed
    from worlds.gym_adapter import MAX_EPISODE_STEPS, BeccaEnv

    torch.set_num_threads(1)
    rewards: list[float] = []
    seconds: list[float] = []

    class Record(gymnasium.Wrapper):
        """Keeps every reward and the wall-clock time of every env step."""

        def step(self, action):
            t0 = time.perf_counter()
            out = self.env.step(action)
            seconds.append(time.perf_counter() - t0)
            rewards.append(float(out[1]))
            return out

    world_seed, agent_seed = split_seed(seed)
    env = Record(gymnasium.wrappers.TimeLimit(BeccaEnv(world), MAX_EPISODE_STEPS))
    env.reset(seed=world_seed)
    started = time.perf_counter()
    if algorithm == "dqn":
        model = DQN(
            "MlpPolicy", env, learning_starts=1000, seed=agent_seed, device="cpu", verbose=0
        )
    else:
        model = PPO("MlpPolicy", env, n_steps=n_steps, seed=agent_seed, device="cpu", verbose=0)
    model.learn(total_timesteps=steps)
    wall = time.perf_counter() - started
    env.close()
    earned = np.asarray(rewards[:steps])
    return {
        "world": world,
        "agent": algorithm,
        "seed": seed,
        "steps": int(earned.size),
        "last_half_mean": float(earned[earned.size // 2 :].mean()),
        "mean": float(earned.mean()),
        # PPO's cost per step, learning included: wall time over steps taken.
        "ms_per_step": wall / max(1, len(rewards)) * 1e3,
    }


def run_all(
    worlds: list[str],
    seeds: int,
    steps: int,
    n_steps: int,
    algorithms: tuple[str, ...] = ("ppo",),
    agents: tuple[str, ...] = ("random", "becca", "qlearning"),
    first_seed: int = 0,
) -> list[dict]:
    from testbed.bench import run_cell

    cells = []
    for world in worlds:
        for seed in range(first_seed, first_seed + seeds):
            for agent in agents:
                started = time.perf_counter()
                cell = run_cell(world, agent, seed, steps).as_dict()
                cell["ms_per_step"] = (time.perf_counter() - started) / max(1, cell["steps"]) * 1e3
                cells.append(
                    {
                        key: cell[key]
                        for key in (
                            "world",
                            "agent",
                            "seed",
                            "steps",
                            "last_half_mean",
                            "mean",
                            "ms_per_step",
                        )
                    }
                )
                print(
                    f"{world:10s} {agent:6s} seed {seed}: last-half {cell['last_half_mean']:+.3f}",
                    file=sys.stderr,
                )
            for algorithm in algorithms:
                cells.append(run_ppo(world, seed, steps, n_steps, algorithm))
                print(
                    f"{world:10s} {algorithm:6s} seed {seed}: last-half {cells[-1]['last_half_mean']:+.3f}",
                    file=sys.stderr,
                )
    return cells


def _mean_std(values: list[float]) -> str:
    values = np.asarray(values, dtype=np.float64)
    if values.size > 1:
        return f"{values.mean():+.3f} ± {values.std(ddof=1):.3f}"
    return f"{values.mean():+.3f}"


def table(cells: list[dict], steps: int, seeds: int, n_steps: int) -> str:
    from testbed.bench import revision

    agents = tuple(
        a
        for a in ("random", "becca", "qlearning", "ppo", "dqn")
        if any(c["agent"] == a for c in cells)
    )
    timed = tuple(a for a in ("becca", "ppo") if a in agents)  # ms/step columns
    at = revision()
    lines = [
        f"Reward earned while learning, {steps:,} steps per run, {seeds} seed(s) per world "
        f"(`python scripts/compare_ppo.py --steps {steps} --seeds {seeds}`). "
        "*last-half*: mean reward per step over the second half of each run (mean ± sample std over seeds); "
        "*whole run*: over all steps; *ms/step*: wall-clock per step, learning included. "
        f"PPO: stable-baselines3 `PPO(\"MlpPolicy\")`, defaults except n_steps={n_steps}, one CPU thread, "
        "through `worlds.gym_adapter.BeccaEnv` (Discrete(n_actions + 1), 0 = no action)"
        + (f"; code at revision `{at}`." if at else "."),
        "",
        "| world | "
        + " | ".join(f"{a} last-half" for a in agents)
        + " | "
        + " | ".join(f"{a} whole run" for a in agents)
        + "".join(f" | {a} ms/step" for a in timed)
        + " |",
        "|---|" + "---:|" * (2 * len(agents) + len(timed)),
    ]
    for world in dict.fromkeys(c["world"] for c in cells):

        def pick(agent: str, key: str, world: str = world) -> list[float]:
            return [c[key] for c in cells if c["world"] == world and c["agent"] == agent]

        row = [_mean_std(pick(a, "last_half_mean")) for a in agents] + [
            _mean_std(pick(a, "mean")) for a in agents
        ]
        row += [
            f"{np.median(pick(a, 'ms_per_step')):.2f}" if pick(a, "ms_per_step") else ""
            for a in timed
        ]
        lines.append(f"| {world} | " + " | ".join(row) + " |")
    return "\n".join(lines)


def doc_section(cells: list[dict], steps: int) -> tuple[str, str]:
    """The default section of docs/benchmarks.md for a table of ``cells`` at ``steps`` steps,
    and its title: BECCA alone, the peers alone (random, Q-learning, PPO, DQN), or both."""
    agents = {cell["agent"] for cell in cells}
    size = f"{steps // 1000}k" if steps % 1000 == 0 else str(steps)
    if agents == {"becca"}:
        return f"becca-{size}", f"BECCA at {steps:,} steps"
    if "becca" not in agents:
        return f"peers-{size}", f"The peers at {steps:,} steps"
    return f"beside-{size}", f"Peers beside BECCA ({steps:,} steps)"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--worlds",
        nargs="+",
        default=list(WORLDS),
        help=f"registered worlds (default: {' '.join(WORLDS)})",
    )
    parser.add_argument("--steps", type=int, default=10_000, help="steps per run (default 10000)")
    parser.add_argument("--seeds", type=int, default=2, help="seeds per world (default 2)")
    parser.add_argument(
        "--first-seed",
        type=int,
        default=0,
        help="the first seed (default 0): seeds first .. first + seeds - 1, so that one seed's "
        "runs can go to another process and be joined with --from-json",
    )
    parser.add_argument(
        "--n-steps", type=int, default=1024, help="PPO rollout length (default 1024)"
    )
    parser.add_argument(
        "--json", type=Path, default=None, help="also write the cells to this JSON file"
    )
    parser.add_argument(
        "--section",
        default=None,
        help="the docs/benchmarks.md section to write, one per table, replaced on every run "
        "(default: becca-<K>k for BECCA alone, peers-<K>k for the others, beside-<K>k for both)",
    )
    parser.add_argument(
        "--algorithms",
        nargs="*",
        choices=("ppo", "dqn"),
        default=["ppo"],
        help="stable-baselines3 algorithms to run (default: ppo; none: the testbed's agents only)",
    )
    parser.add_argument(
        "--agents",
        nargs="*",
        choices=("random", "becca", "qlearning"),
        default=["random", "becca", "qlearning"],
        help="the testbed's agents to run beside them (default: all three)",
    )
    parser.add_argument(
        "--from-json",
        type=Path,
        nargs="+",
        default=None,
        help="run nothing: write the table from cells saved by earlier --json runs",
    )
    parser.add_argument(
        "--note",
        default="",
        help="a sentence to add to the table's caption (where cells came from)",
    )
    parser.add_argument(
        "--no-doc",
        action="store_true",
        help="print the table only; do not write docs/benchmarks.md",
    )
    args = parser.parse_args(argv)
    if args.steps < 2 or args.seeds < 1 or args.n_steps < 2 or args.first_seed < 0:
        parser.error(
            "--steps and --n-steps must be at least 2, --seeds at least 1 and --first-seed at least 0"
        )
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        parser.error(
            "stable-baselines3 is not installed: pip install torch==2.13.0, then pip install -e '.[ppo]'"
        )
    if args.from_json:
        cells = [cell for path in args.from_json for cell in json.loads(path.read_text())]
    else:
        cells = run_all(
            args.worlds,
            args.seeds,
            args.steps,
            args.n_steps,
            tuple(args.algorithms),
            tuple(args.agents),
            args.first_seed,
        )
    markdown = table(cells, args.steps, args.seeds, args.n_steps)
    if args.note:
        markdown = markdown.replace("\n\n", f" {args.note}\n\n", 1)
    print(markdown)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(cells, indent=1))
    if not args.no_doc:
        section, title = doc_section(cells, args.steps)
        section = args.section or section
        benchdoc.update_section(section, f"## {title}\n\n" + markdown)
        print(f"written to {benchdoc.DOC} (section {section!r})", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
