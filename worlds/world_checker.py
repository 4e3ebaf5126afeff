"""The world checker, :func:`check_world` (``worlds.check``): what a world does wrong, in plain words.

The checker drives a world the way the runner, the benchmark and the recorder
will, and reports each rule it breaks (a :class:`Problem`) with the step and the
value that broke it:

- ``interface``: ``n_observations`` and ``n_actions`` are positive integers and
  ``timestep`` is None or a positive number of seconds;
- ``observation`` / ``reward``: over a few hundred steps of random actions, every
  observation is a vector of ``n_observations`` finite numbers in [0, 1] and every
  reward a finite number in [-1, 1] (the checks of :mod:`becca.checks`, the ones the
  runner applies);
- ``reset``: ``reset(seed)`` after those steps gives the first observation again;
- ``determinism``: the same seed and the same actions give the same observations
  and rewards;
- ``action``: an action of the wrong length is refused with a ``ValueError``;
- ``state``: ``state()`` is a dict the recorder can log, with the same keys every step;
- ``render``: ``render()`` is None or a uint8 RGB image, ``pixel_view()`` None or a
  2-D array in [0, 1];
- ``expert``: a world with an expert earns more per step with it than with random actions;
- ``snapshot``: a world that can snapshot (:meth:`becca.World.snapshot`) continues from
  ``restore(snapshot())`` exactly as it did the first time, step for step;
- ``close``: ``close()`` may be called twice, and after it ``step`` and ``render`` raise a
  ``ValueError`` of one line, ``world 'NAME': step after close(); make a new world`` (see
  :mod:`worlds.closing`), checked on a world the checker makes by name;
- ``speed``: the median wall-clock cost of ``world.step`` is within the bar
  (:data:`SPEED_BAR_MS`, 1 ms: what keeps 10,000-step runs of every world quick).
  This is a measurement on the machine at hand: a busy machine inflates it, so the
  report gives the CPU time per step beside it.

Random actions are those of :class:`becca.baselines.RandomAgent` (one command or
none) on four steps in five and a vector of uniform values in [0, 1] on the fifth,
so that worlds meet both one-hot and graded actions. ``becca check-world NAME``
prints the report and exits non-zero when there is a problem.

The package exports :func:`check_world` as ``worlds.check``; the report's classes come
from this module: ``from worlds.world_checker import CheckReport, Problem`` (they live in
:mod:`worlds.check_report`; each check is a function of :mod:`worlds.world_checks`). (Named
like Gymnasium's ``utils/env_checker.py`` with ``check_env``, so that the module and
the function no longer share a name.)
"""

from __future__ import annotations

from typing import Any

import numpy as np

from becca.checks import check_scalar
from becca.world import World

from . import world_checks as checks
from .check_report import CheckReport, Problem, Rules

__all__ = ["check_world", "CheckReport", "Problem", "SPEED_BAR_MS", "random_actions"]

SPEED_BAR_MS = 1.0
# Steps left out of the timing at the start of a run (caches, first frames).
WARMUP_STEPS = 10


def random_actions(n_actions: int, steps: int, seed: int) -> np.ndarray:
    """(steps, n_actions) random actions: RandomAgent's (one command or none) on 4 steps in 5, uniform [0, 1] values on the 5th."""
    from becca.baselines import RandomAgent

    agent = RandomAgent(n_actions, seed=seed)
    actions = np.array([agent.step(None, 0.0) for _ in range(steps)])
    rng = np.random.default_rng([seed, 1])
    graded = rng.random(steps) < 0.2
    actions[graded] = rng.random((int(graded.sum()), n_actions))
    return actions


def check_world(
    world: World | str,
    *,
    options: dict[str, Any] | None = None,
    steps: int = 300,
    seed: int = 0,
    bar_ms: float = SPEED_BAR_MS,
) -> CheckReport:
    """Check ``world`` (a world, or a registry name made with ``options`` and closed at the end) and return the report.

    ``steps``: random steps per run, at least 20 (three runs: timed, repeated for
    determinism, expert); ``seed``: the seed of the world's resets and of the random
    actions; ``bar_ms``: the step-cost bar, milliseconds. Raises ``ValueError`` for
    bad arguments and for an unknown world name; everything the world does wrong is
    in the report.
    """
    if not isinstance(steps, (int, np.integer)) or steps < 20:
        raise ValueError(f"check: steps must be an integer >= 20, got {steps!r}")
    check_scalar(bar_ms, what="check: bar_ms", low=1e-6, high=np.inf)
    owned = isinstance(world, str)
    if owned:
        from worlds import registry

        world = registry.make(world, **(options or {}))
    elif options:
        raise ValueError("check: options are for a world given by name; this one is already made")
    report = CheckReport(
        world=str(getattr(world, "name", type(world).__name__)), steps=int(steps), seed=int(seed)
    )
    rules = Rules(report)
    try:
        if checks.interface(rules, world):
            _run_checks(rules, report, world, int(steps), int(seed), float(bar_ms))
    finally:
        if owned:
            checks.after_close(rules, world, seed)
    rules.finish()
    return report


def _run_checks(
    rules: Rules, report: CheckReport, world: World, steps: int, seed: int, bar_ms: float
) -> None:
    actions = random_actions(world.n_actions, steps, seed)
    first = checks.rollout(rules, world, actions, seed, first=True, label="random actions")
    if first is None:
        return
    measured = report.measured
    timed = first["wall"][WARMUP_STEPS:] if steps > 2 * WARMUP_STEPS else first["wall"]
    cpu = first["cpu"][WARMUP_STEPS:] if steps > 2 * WARMUP_STEPS else first["cpu"]
    measured.update(
        median_ms=float(np.median(timed) * 1e3), cpu_ms=float(np.median(cpu) * 1e3), bar_ms=bar_ms
    )
    if measured["median_ms"] > bar_ms:
        rules.add(
            "speed",
            f"a step costs {measured['median_ms']:.3f} ms (median wall-clock over {timed.size} steps; {measured['cpu_ms']:.3f} ms of CPU), "
            f"over the {bar_ms:g} ms bar",
        )
    rewards = np.array([r for r in first["rewards"] if r is not None])
    if rewards.size:
        measured.update(
            reward_min=float(rewards.min()),
            reward_max=float(rewards.max()),
            random_mean=float(rewards.mean()),
        )
        if rewards.min() == rewards.max():
            report.notes.append(
                f"the reward was {rewards[0]:g} on every random step: random actions never change it"
            )
    valid = [o for o in first["observations"] if o is not None]
    if len(valid) > 1 and all(
        np.shape(o) == np.shape(valid[0]) and np.array_equal(valid[0], o) for o in valid[1:]
    ):
        report.notes.append("the observation never changed over the random steps")

    checks.render(rules, report, world)
    second = checks.rollout(
        rules, world, actions, seed, first=False, label="repeat with the same seed"
    )
    if second is not None:
        checks.determinism(rules, first, second, seed, steps)
        if first["observations"][0] is not None:
            try:
                other = np.asarray(world.reset(seed=seed + 1), dtype=np.float64)
                if other.shape == first["observations"][0].shape and np.array_equal(
                    other, first["observations"][0]
                ):
                    report.notes.append(
                        f"reset(seed={seed + 1}) gave the same first observation as seed {seed}: does the seed reach the start state?"
                    )
            except Exception:
                pass  # reported by the rollouts already if reset is broken
    if world.has_expert:
        checks.expert(rules, report, world, steps, seed)
    else:
        report.notes.append("no expert_action(): the benchmark has no expert row for this world")
    checks.snapshot(rules, world, actions[: checks.SNAPSHOT_STEPS], seed)
    checks.refuses_bad_action(rules, world, seed)
