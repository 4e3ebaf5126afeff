"""``becca run``, last step: the work first (the plot, the saved agent), so that nothing is lost
when stdout goes away while printing, then the summary, as text or one JSON object."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..common import EXIT_FAILED, EXIT_INTERRUPTED, describe
from .build import RunPlan
from .execute import RunOutcome


def plot_rewards(rewards, path: Path, title: str) -> None:
    """Write a PNG of the reward's trailing moving average over a twentieth of the run (1 to 1000 steps)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from ...report import moving_average

    window = int(np.clip(len(rewards) // 20, 1, 1000))
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(np.arange(window, len(rewards) + 1), moving_average(rewards, window), lw=1.5)
    ax.set_xlabel("step")
    ax.set_ylabel(f"reward, moving average\nover {window} steps")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


_STAT_NAMES = {"pairs": "model pairs"}


def finish(plan: RunPlan, outcome: RunOutcome, args: argparse.Namespace) -> int:
    """Write the plot and the saved agent, print the summary; the exit status (130 if
    interrupted, 1 if an output failed: each failure is one line on stderr after the summary)."""
    from ...bench import agent_stats

    result, world_state, failures = outcome.result, outcome.world_state, outcome.failures
    plot, save, record = plan.plot, plan.save, plan.record
    stats = agent_stats(plan.agent)
    drawn = getattr(args, "seed_drawn", False)
    # The work first, so that nothing is lost when stdout goes away while printing; an output
    # that fails (a full disk) does not keep the others from being written.
    if plot is not None and result.steps:
        try:
            plot_rewards(result.rewards, plot, f"{args.world}, {args.agent}, seed {args.seed}")
        except OSError as error:
            failures.append(f"--plot {str(plot)!r}: {describe(error)} (not written)")
            plot = None
    saved = save is not None and not result.torn  # a run stopped inside a step saves nothing
    if saved:
        try:
            plan.agent.save(save, world_state=world_state)
        except OSError as error:
            failures.append(
                f"--save {str(save)!r}: {describe(error)} (not saved; a file there keeps what it had)"
            )
            saved = False
    try:
        return _summary(
            args, result, stats, drawn, plot, save, saved, record, world_state, failures
        )
    finally:
        for failure in failures:
            print(f"becca: error: {failure}", file=sys.stderr)


def _seed_line(args: argparse.Namespace, drawn: bool) -> str:
    """What the run's seed was and what it seeded: a resumed agent continues from its saved
    generator, a restored world from its snapshot."""
    note = f" (drawn; --seed {args.seed} repeats this run)" if drawn else ""
    if not args.resume:
        return f"seed {args.seed}{note}"
    if args.seed is None:
        return (
            f"resumed from {args.resume!r}: the agent and the world continue from their saved "
            "state (no seed is used)"
        )
    return (
        f"resumed from {args.resume!r}: the agent continues from its saved state, the world "
        f"restarts from reset with seed {args.seed}{note}"
    )


def _summary(args, result, stats, drawn, plot, save, saved, record, world_state, failures) -> int:
    """Print the summary (text or JSON); the exit status."""
    from ...progress import flat_reward

    if failures:
        status = EXIT_FAILED
    else:
        status = EXIT_INTERRUPTED if result.interrupted else 0
    if args.json:
        summary = {
            "world": args.world,
            "agent": args.agent,
            "seed": args.seed,
            "seed_drawn": drawn,
            "steps": result.steps,
            "steps_requested": result.steps_requested,
            "interrupted": result.interrupted,
            "mean_reward": result.mean_reward if result.steps else None,
            "last_half_mean": result.last_half_mean if result.steps else None,
            "ms_per_step": result.ms_per_step if result.steps else None,
            "agent_stats": stats,
            "episodes": result.extra.get("episodes"),
            "flat_reward": flat_reward(result.rewards),
            "plot": None if plot is None or not result.steps else str(plot),
            "recording": None if record is None else str(record),
            "saved_agent": str(save) if saved else None,
            "world_state_saved": bool(saved and world_state),
            "errors": failures,
        }
        print(json.dumps(summary))
        return status
    done = (
        f"{result.steps}"
        if not result.interrupted
        else f"{result.steps} of {result.steps_requested} (interrupted"
        + (f" by {result.stopped_by}" if result.stopped_by else "")
        + ")"
    )
    print(f"{args.world}: agent {args.agent}, {_seed_line(args, drawn)}")
    print(f"  steps           {done}")
    print(f"  mean reward     {result.mean_reward:+.4f}")
    print(f"  last-half mean  {result.last_half_mean:+.4f}")
    if result.steps:
        agent_ms = float(result.agent_seconds.mean() * 1e3)
        world_ms = float(result.world_seconds.mean() * 1e3)
        print(
            f"  ms/step         {result.ms_per_step:.3f} median (mean: agent {agent_ms:.3f}, world {world_ms:.3f})"
        )
    if stats:
        print(
            "  agent           "
            + ", ".join(f"{v} {_STAT_NAMES.get(k, k.replace('_', ' '))}" for k, v in stats.items())
        )
    if "episodes" in result.extra:
        print(f"  episodes        {result.extra['episodes']}")
    if plot is not None and result.steps:
        print(f"  plot            {plot}")
    if record is not None:
        failed = any(f.startswith("--record ") for f in failures)
        print(
            f"  recording       {record}" + (" (unfinished: see the error below)" if failed else "")
        )
    if save is not None and result.torn:
        print(f"  saved agent     not saved: stopped inside a step ({save} keeps what it had)")
        return EXIT_FAILED if failures else EXIT_INTERRUPTED
    if save is not None and not saved:
        print(f"  saved agent     not saved: see the error below ({save} keeps what it had)")
    elif save is not None:
        print(f"  saved agent     {save}")
        print(
            "  world state     saved with it: --resume continues exactly"
            if world_state
            else f"  world state     not saved: world {args.world!r} restarts on --resume"
        )
    return status
