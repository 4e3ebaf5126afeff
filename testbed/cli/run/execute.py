"""``becca run``, second step: run the loop (recording it when asked) and snapshot the world
for ``--save``, closing the world whatever happens."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Any

from .build import RunPlan


@dataclass
class RunOutcome:
    """A finished (or interrupted) run: ``becca.run``'s result and the world's state to save
    beside the agent (None when not saving or the world cannot snapshot)."""

    result: Any
    world_state: dict[str, Any] | None


def run_loop(plan: RunPlan, args: argparse.Namespace) -> RunOutcome:
    """Run ``plan``'s agent in its world for ``args.steps`` steps; the world is closed after."""
    import numpy as np

    import becca

    world = plan.world
    try:
        callbacks = []
        if plan.record is not None:
            from testbed.logs import Recorder

            # The recorder logs the world's seed and options itself; add what only the command line knows.
            metadata = {
                "agent": args.agent,
                "run_seed": args.seed,
                "run_seed_drawn": getattr(args, "seed_drawn", False),
                "resumed_from": args.resume,
            }
            callbacks.append(Recorder(plan.record, force=args.force, metadata=metadata))
        result = becca.run(
            plan.agent,
            world,
            args.steps,
            seed=plan.world_seed,
            progress=not args.quiet,
            callbacks=callbacks,
            start=plan.start,
        )
        world_state = None
        if plan.save is not None and world.can_snapshot and result.observation is not None:
            world_state = {
                **world.snapshot(),
                "run.observation": result.observation,
                "run.reward": np.array(result.reward),
            }
    finally:
        world.close()
    return RunOutcome(result, world_state)
