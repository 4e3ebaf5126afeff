"""``becca run``, second step: run the loop (recording it when asked) and snapshot the world
for ``--save``, closing the world whatever happens."""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from .build import RunPlan

if TYPE_CHECKING:
    from .signals import RunSignals


@dataclass
class RunOutcome:
    """A finished (or interrupted) run: ``becca.run``'s result, the world's state to save
    beside the agent (None when not saving or the world cannot snapshot), and a line for each
    output that failed (the same list as :attr:`RunSignals.failures`)."""

    result: Any
    world_state: dict[str, Any] | None
    failures: list[str]


def run_loop(plan: RunPlan, args: argparse.Namespace, signals: RunSignals) -> RunOutcome:
    """Run ``plan``'s agent in its world for ``args.steps`` steps; the world is closed after.
    ``signals`` holds SIGINT and SIGTERM for the whole command (its callback goes last).

    Progress: a bar when stderr is a terminal, else a line every few seconds
    (:class:`testbed.progress.StepLines`), nothing with ``--quiet``; a reward unchanged over
    the first 2,000 steps is reported on stderr when the run reaches them."""
    import numpy as np

    import becca
    from testbed.progress import FlatRewardWatch, StepLines, is_terminal

    world = plan.world
    try:
        first, last = signals.callbacks()
        callbacks = [first]
        if plan.record is not None:
            from testbed.logs import Recorder

            # The recorder logs the world's seed and options itself; add what only the command line knows.
            metadata = {
                "agent": args.agent,
                "run_seed": args.seed,
                "run_seed_drawn": getattr(args, "seed_drawn", False),
                "resumed_from": args.resume,
            }
            recorder = Recorder(plan.record, force=args.force, metadata=metadata)
            callbacks.append(signals.output(recorder, "--record", plan.record))
        bar = not args.quiet and is_terminal()
        if not args.quiet and not bar:
            callbacks.append(StepLines())
        callbacks.append(FlatRewardWatch())
        callbacks.append(last)
        result = becca.run(
            plan.agent,
            world,
            args.steps,
            seed=plan.world_seed,
            progress="bar" if bar else False,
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
    return RunOutcome(result, world_state, signals.failures)
