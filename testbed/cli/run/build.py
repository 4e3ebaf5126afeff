"""``becca run``, first step: check the arguments and every output path before the first step,
draw a seed when none is given, and make the world and the agent (or resume a saved agent and
the world's state saved beside it)."""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..common import UsageError, distinct, input_file, parse_options, plot_suffixes, writable


@dataclass
class RunPlan:
    """What a checked ``becca run`` goes on with: its world and agent, the world's seed, where a
    resumed run starts from (observation, reward; None from ``reset(seed)``), and the output
    paths (None where not asked for)."""

    world: Any
    agent: Any
    world_seed: int
    start: tuple[Any, float] | None
    save: Path | None
    plot: Path | None
    record: Path | None


def _resume(path: str, world, *, force: bool = False) -> Any:
    """The agent saved at ``path``, checked against ``world``: its sizes must match, and another
    world of the same sizes than the one it was trained in needs ``force`` (and is warned about)."""
    import becca

    p = input_file(path, "--resume")
    try:
        agent = becca.Agent.load(p)
    except (ValueError, OSError, KeyError, EOFError) as error:
        raise UsageError(f"--resume {path!r}: cannot load an agent from it ({error})") from None
    shape = (agent.n_observations, agent.n_actions)
    if shape != (world.n_observations, world.n_actions):
        raise UsageError(
            f"--resume {path!r}: the saved agent has {shape[0]} observations and {shape[1]} actions, "
            f"world {world.name!r} has {world.n_observations} and {world.n_actions}"
        )
    trained = (agent.trained_in or {}).get("name")
    if trained is not None and trained != world.name:
        if not force:
            raise UsageError(
                f"--resume {path!r}: the agent was trained in world {trained!r}, not {world.name!r} "
                "(same sizes); pass --force to resume it there"
            )
        print(
            f"becca: warning: --resume {path!r}: the agent was trained in world {trained!r}, "
            f"now runs in {world.name!r}",
            file=sys.stderr,
        )
    return agent


def _check_steps(steps: int, world) -> None:
    """``UsageError`` when the run's per-step record would not fit in memory (see
    :func:`testbed.cell.check_steps`, the bound a sweep's steps are held to as well)."""
    from ...cell import check_steps

    try:
        check_steps(steps, world.n_actions)
    except ValueError as error:
        raise UsageError(f"--steps {steps}: {error}") from None


_RUN_STATE = (
    "run.observation",
    "run.reward",
)  # what the agent has not seen yet, saved with the world


def _restore_world(world, agent, path: str) -> tuple[Any, float] | None:
    """Restore ``world`` from the snapshot saved beside ``agent``; the (observation, reward) to go on from, or None."""
    saved = agent.world_state
    if not saved:
        print(
            f"becca: note: --resume {path!r} holds no world state: {world.name!r} restarts from reset(seed)",
            file=sys.stderr,
        )
        return None
    if not world.can_snapshot:
        print(
            f"becca: note: world {world.name!r} cannot snapshot its state: it restarts from reset(seed)",
            file=sys.stderr,
        )
        return None
    if any(key not in saved for key in _RUN_STATE):
        raise UsageError(f"--resume {path!r}: the saved world state lacks {', '.join(_RUN_STATE)}")
    try:
        world.restore({k: v for k, v in saved.items() if k not in _RUN_STATE})
    except ValueError as error:
        raise UsageError(f"--resume {path!r}: {error}") from None
    return saved["run.observation"], float(saved["run.reward"])


def prepare(args: argparse.Namespace) -> RunPlan:
    """Check ``args`` and make the run's world and agent; a ``UsageError`` names what is wrong.
    Draws ``args.seed`` (and sets ``args.seed_drawn``) when no seed was given; sets it to None
    when ``--resume`` restores the world, so that no seed is used (nor claimed) at all."""
    import worlds

    from ...bench import AGENTS, make_pair, split_seed

    becca_kinds = [kind for kind in AGENTS if kind.startswith("becca")]  # a becca.Agent each

    if args.steps < 1:
        raise UsageError(f"--steps must be a positive integer, got {args.steps}")
    if (args.save or args.resume) and args.agent not in becca_kinds:
        raise UsageError(
            f"--save and --resume work with BECCA agents only (--agent {' or '.join(becca_kinds)}), not with --agent {args.agent}"
        )
    options = parse_options(args.option)
    same_file = (
        args.save is not None
        and args.resume is not None
        and Path(args.save).resolve() == Path(args.resume).resolve()
    )
    save = writable(args.save, "--save", force=args.force or same_file)
    plot = writable(args.plot, "--plot", suffixes=plot_suffixes() if args.plot else ())
    record = writable(
        args.record, "--record", suffixes=(".mcap",)
    )  # the recorder itself refuses to overwrite without --force
    distinct(
        {"--save": save, "--plot": plot, "--record": record},
        {"--resume": None if same_file else args.resume},
    )

    start = None
    if args.seed is None:
        # Drawn here so that the log, the summary and the plot can name it: a run is reproduced with --seed.
        args.seed = int.from_bytes(os.urandom(4), "little") >> 1
        args.seed_drawn = True
    if args.resume:
        world = worlds.make(args.world, **options)
        world_seed, _ = split_seed(args.seed)
        try:
            agent = _resume(args.resume, world, force=args.force)
            start = _restore_world(world, agent, args.resume)
        except BaseException:
            world.close()
            raise
        if start is not None:  # the world continues from its snapshot: no seed is used at all
            if not getattr(args, "seed_drawn", False):
                print(
                    f"becca: note: --seed {args.seed} is not used: --resume continues the agent "
                    f"and the world from {args.resume!r}",
                    file=sys.stderr,
                )
            args.seed, args.seed_drawn, world_seed = None, False, None
    else:
        world, agent, world_seed = make_pair(args.world, args.agent, args.seed, options=options)
    try:
        _check_steps(args.steps, world)
    except BaseException:
        world.close()
        raise
    return RunPlan(world, agent, world_seed, start, save, plot, record)
