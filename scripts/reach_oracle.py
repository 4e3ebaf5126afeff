"""How far reach can be got by a lookahead that knows the world exactly: the ceiling of a rule.

The agent's lookahead rates each move by the change of predicted reward one step of it brings,
times how long that change is expected to last, plus its energy cost. This script puts a
perfect model under the same rule and under a longer one, and runs them on ``reach``:

- ``one-step``: each step, the move (or idling) with the largest
  ``horizon`` x (reward after one step of it - reward now) - its energy cost;
- ``held``: each move rated by its best gain per step when held for 1 to ``--hold`` steps,
  (``horizon`` x (reward after k steps of it - reward now) - k x its energy cost) / k.

The reward is the world's, at the fingertip the held commands would put it at (forward
kinematics of the commands; the joints lag them a little), so the model is exact but for
that lag. Seeds are those of ``scripts/diagnose_reach.py`` (the same targets), and so are
the columns printed (last-half reward, the fraction of steps inside the target).

    python scripts/reach_oracle.py [--seeds 3] [--steps 20000] [--horizon 10] [--hold 40]

docs/notebook/experiments.md cites it (session 24, "what holding a move is worth").
"""

from __future__ import annotations

import argparse

import numpy as np

import worlds
from testbed.cell import split_seed

RULES = ("one-step", "held")


def run(rule: str, seed: int, steps: int, horizon: float, hold: int) -> tuple[float, float]:
    """Last-half reward and fraction of steps inside the target of ``rule`` on reach."""
    if rule not in RULES:
        raise ValueError(f"rule is {rule!r}, expected one of {RULES}")
    world = worlds.make("reach")
    physics = world.physics
    l1, l2 = physics.lengths
    moves = np.vstack([np.zeros(2), world.actions.table])  # idling first
    energy = world.energy_cost * np.abs(moves).sum(axis=1) / max(world.actions.magnitudes)
    low, high = physics.ranges[:, 0], physics.ranges[:, 1]

    def reward_at(command: np.ndarray, target: np.ndarray) -> np.ndarray:
        shoulder, elbow = command[..., 0], command[..., 1]
        tip = physics.origin[:2] + np.stack(
            [
                l1 * np.cos(shoulder) + l2 * np.cos(shoulder + elbow),
                l1 * np.sin(shoulder) + l2 * np.sin(shoulder + elbow),
            ],
            axis=-1,
        )
        return world.reward_at(np.linalg.norm(target - tip, axis=-1))

    world.reset(seed=split_seed(seed)[0])
    rewards, inside = np.zeros(steps), np.zeros(steps, dtype=bool)
    longest = 1 if rule == "one-step" else hold
    try:
        for t in range(steps):
            command, target = physics.command(), physics.target()
            now = reward_at(command, target)
            score = np.full(len(moves), -np.inf)
            for k in range(1, longest + 1):
                after = reward_at(np.clip(command + k * moves, low, high), target)
                score = np.maximum(score, (horizon * (after - now) - k * energy) / k)
            best = int(np.argmax(score))
            action = np.zeros(world.n_actions)
            if best > 0:
                action[best - 1] = 1.0
            _, rewards[t] = world.step(action)
            inside[t] = world.distance() <= world.target_size
    finally:
        world.close()
    return float(rewards[steps // 2 :].mean()), float(inside[steps // 2 :].mean())


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--horizon", type=float, default=10.0)
    parser.add_argument("--hold", type=int, default=40)
    args = parser.parse_args()
    if args.seeds < 1 or args.steps < 2 or args.hold < 1 or args.horizon <= 0:
        parser.error("--seeds and --hold must be at least 1, --steps at least 2, --horizon > 0")
    print("| rule | seed | last-half | inside |\n|---|---:|---:|---:|")
    for rule in RULES:
        for seed in range(args.seeds):
            reward, inside = run(rule, seed, args.steps, args.horizon, args.hold)
            print(f"| {rule} | {seed} | {reward:.3f} | {inside:.3f} |", flush=True)


if __name__ == "__main__":
    main()
