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
- ``speed``: the median wall-clock cost of ``world.step`` is within the bar
  (:data:`SPEED_BAR_MS`, 1 ms: what keeps 10,000-step runs of every world quick).
  This is a measurement on the machine at hand: a busy machine inflates it, so the
  report gives the CPU time per step beside it.

Random actions are those of :class:`becca.baselines.RandomAgent` (one command or
none) on four steps in five and a vector of uniform values in [0, 1] on the fifth,
so that worlds meet both one-hot and graded actions. ``becca check-world NAME``
prints the report and exits non-zero when there is a problem.

The package exports :func:`check_world` as ``worlds.check``; the report's classes come
from this module: ``from worlds.world_checker import CheckReport, Problem``. (Named
like Gymnasium's ``utils/env_checker.py`` with ``check_env``, so that the module and
the function no longer share a name.)
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from becca.checks import check_scalar, check_vector
from becca.world import World

from .state import flatten_state, state_fields

__all__ = ["check_world", "CheckReport", "Problem", "SPEED_BAR_MS", "random_actions"]

SPEED_BAR_MS = 1.0
# Steps left out of the timing at the start of a run (caches, first frames).
WARMUP_STEPS = 10
# Numbers in a message, so that failures differing only in them count as one kind.
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|nan|inf")


@dataclass(frozen=True)
class Problem:
    """One broken rule: ``check`` names the rule (see the module docstring), ``message`` says what happened."""

    check: str
    message: str

    def __str__(self) -> str:
        return self.message


@dataclass
class CheckReport:
    """What :func:`check` found: ``problems`` (empty when the world keeps every rule), ``notes`` (worth knowing,
    not wrong) and ``measured`` (ms per step, rewards per step)."""

    world: str
    steps: int
    seed: int
    problems: list[Problem] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    measured: dict[str, float] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.problems

    def checks_failed(self) -> set[str]:
        """The names of the rules broken."""
        return {problem.check for problem in self.problems}

    def format(self) -> str:
        """The report as text, one problem or note a line."""
        lines = [f"world {self.world!r}: {self.steps} steps of random actions, seed {self.seed}"]
        m = self.measured
        if "median_ms" in m:
            lines.append(
                f"  step cost      {m['median_ms']:.3f} ms median wall-clock, {m['cpu_ms']:.3f} ms CPU (bar {m['bar_ms']:g} ms)"
            )
        if "reward_min" in m:
            lines.append(
                f"  reward         {m['reward_min']:+.3f} to {m['reward_max']:+.3f}, random actions {m['random_mean']:+.4f} per step"
            )
        if "expert_mean" in m:
            lines.append(f"  expert         {m['expert_mean']:+.4f} per step")
        lines += [f"  note: {note}" for note in self.notes]
        lines += [f"  PROBLEM ({problem.check}): {problem.message}" for problem in self.problems]
        lines.append(
            "  OK: no problems found"
            if self.ok
            else f"  {len(self.problems)} problem{'s' * (len(self.problems) != 1)} found"
        )
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.format()


def random_actions(n_actions: int, steps: int, seed: int) -> np.ndarray:
    """(steps, n_actions) random actions: RandomAgent's (one command or none) on 4 steps in 5, uniform [0, 1] values on the 5th."""
    from becca.baselines import RandomAgent

    agent = RandomAgent(n_actions, seed=seed)
    actions = np.array([agent.step(None, 0.0) for _ in range(steps)])
    rng = np.random.default_rng([seed, 1])
    graded = rng.random(steps) < 0.2
    actions[graded] = rng.random((int(graded.sum()), n_actions))
    return actions


class _Rules:
    """Collects problems; of a failure that repeats (the same message but for its numbers) only the first is kept, with a count."""

    def __init__(self, report: CheckReport) -> None:
        self.report = report
        self._first: dict[tuple[str, str], int] = {}
        self._count: dict[tuple[str, str], int] = {}

    def add(self, check: str, message: str, *, group: bool = False) -> None:
        if group:
            key = (check, _NUMBER.sub("#", message))
            self._count[key] = self._count.get(key, 0) + 1
            if key in self._first:
                return
            self._first[key] = len(self.report.problems)
        self.report.problems.append(Problem(check, message))

    def finish(self) -> None:
        """Add the repeat counts to the problems they belong to."""
        for key, index in self._first.items():
            if self._count[key] > 1:
                problem = self.report.problems[index]
                self.report.problems[index] = Problem(
                    problem.check, f"{problem.message} (and {self._count[key] - 1} more like it)"
                )


def _vector(rules: _Rules, check: str, values, length: int, what: str) -> np.ndarray | None:
    """``values`` checked by :func:`becca.checks.check_vector` (``length`` numbers in [0, 1]); None (and a problem) when it fails."""
    try:
        return check_vector(values, length, what=what)
    except ValueError as error:
        rules.add(check, str(error), group=True)
        return None


def _state_keys(rules: _Rules, world: World, where: str, first: set[str] | None) -> set[str] | None:
    """The flattened keys of ``world.state()``, checked against what the recorder accepts and against the first state's keys."""
    try:
        state = world.state()
    except Exception as error:
        rules.add("state", f"state() {where} raised {type(error).__name__}: {error}", group=True)
        return first
    if not isinstance(state, dict):
        rules.add(
            "state",
            f"state() {where} returned a {type(state).__name__}; expected a dict of numbers, bools, strings or arrays",
            group=True,
        )
        return first
    if first is None:
        try:
            state_fields(state)
        except ValueError as error:
            rules.add("state", f"state() {where}: {error}")
        return set(flatten_state(state))
    keys = set(flatten_state(state))
    if keys != first:
        change = sorted(keys ^ first)
        rules.add(
            "state",
            f"state() {where} has keys that differ from the first state's ({', '.join(map(repr, change))}); the recorder needs the same keys every step",
            group=True,
        )
    return first


def _rollout(
    rules: _Rules, world: World, actions: np.ndarray, seed: int, *, first: bool, label: str
) -> dict[str, Any] | None:
    """Reset with ``seed`` and apply ``actions``; the observations and rewards, with timings. None if the world raised.

    The ``first`` run also checks every observation, reward and state (the repeat is compared with it instead).
    """
    n_obs = world.n_observations
    observations, rewards, wall, cpu = [], [], [], []

    def keep(observation, what: str):
        if first:
            _vector(rules, "observation", observation, n_obs, what)
        try:
            observations.append(np.array(observation, dtype=np.float64))
        except (TypeError, ValueError):
            observations.append(None)

    try:
        start = world.reset(seed=seed)
    except Exception as error:
        rules.add("reset", f"reset(seed={seed}) raised {type(error).__name__}: {error}")
        return None
    keep(start, f"observation from reset(seed={seed})")
    keys = _state_keys(rules, world, "after reset", None) if first else None
    for index, action in enumerate(actions):
        try:
            t0, c0 = time.perf_counter(), time.process_time()
            returned = world.step(action.copy())
            t1, c1 = time.perf_counter(), time.process_time()
        except Exception as error:
            rules.add(
                "step",
                f"step {index} ({label}) raised {type(error).__name__}: {error} (action {np.round(action, 3).tolist()})",
            )
            return None
        wall.append(t1 - t0)
        cpu.append(c1 - c0)
        try:
            observation, reward = returned
        except (TypeError, ValueError):
            rules.add(
                "step",
                f"step {index} returned {type(returned).__name__} {returned!r:.80}; expected a pair (observation, reward)",
            )
            return None
        keep(observation, f"observation after step {index}")
        try:
            rewards.append(check_scalar(reward, what=f"reward after step {index}"))
        except ValueError as error:
            if first:
                rules.add("reward", str(error), group=True)
            rewards.append(None)
        if first:
            keys = _state_keys(rules, world, f"after step {index}", keys)
    return {
        "observations": observations,
        "rewards": rewards,
        "wall": np.array(wall),
        "cpu": np.array(cpu),
    }


def _interface(rules: _Rules, world: World) -> bool:
    """The sizes and the clock; False when the sizes are unusable (nothing else can be checked)."""
    usable = True
    for attribute in ("n_observations", "n_actions"):
        value = getattr(world, attribute, None)
        if (
            isinstance(value, (bool, np.bool_))
            or not isinstance(value, (int, np.integer))
            or value < 1
        ):
            rules.add("interface", f"{attribute} is {value!r}; expected a positive integer")
            usable = False
    timestep = getattr(world, "timestep", None)
    if timestep is not None:
        try:
            check_scalar(timestep, what="timestep", low=1e-9, high=np.inf)
        except ValueError as error:
            rules.add(
                "interface", f"{error} (seconds per step, or None for a world without a clock)"
            )
    return usable


def _same(first: list, second: list) -> int | None:
    """Index of the first element where two runs differ (values that are not numbers are skipped); None when they agree."""
    for index, (a, b) in enumerate(zip(first, second)):
        if a is None or b is None:
            continue
        if np.shape(a) != np.shape(b) or not np.array_equal(a, b, equal_nan=True):
            return index
    return None


def _where(a: np.ndarray, b: np.ndarray) -> str:
    """Which element of two observations differs most, as " (element i by d)"; empty when their shapes differ."""
    if a.shape != b.shape or a.ndim != 1:
        return ""
    difference = np.abs(a - b)
    return f" (element {int(np.argmax(difference))} by {difference.max():.3g})"


def _determinism(rules: _Rules, first: dict, second: dict, seed: int, steps: int) -> None:
    if _same(first["observations"][:1], second["observations"][:1]) is not None:
        rules.add(
            "reset",
            f"reset(seed={seed}) after {steps} steps returned a different first observation than the first reset(seed={seed})"
            f"{_where(first['observations'][0], second['observations'][0])}: reset must restore the start state and reseed self.rng",
        )
        return
    index = _same(first["observations"][1:], second["observations"][1:])
    reward_index = _same(first["rewards"], second["rewards"])
    if index is None and reward_index is None:
        return
    if index is not None and (reward_index is None or index <= reward_index):
        what = f"the observation after step {index}{_where(first['observations'][index + 1], second['observations'][index + 1])}"
    else:
        what = f"the reward after step {reward_index} ({first['rewards'][reward_index]!r} then {second['rewards'][reward_index]!r})"
    rules.add(
        "determinism",
        f"two runs with seed {seed} and the same actions differ in {what}: the world draws randomness "
        "outside self.rng (seeded in reset) or keeps state across resets",
    )


def _render(rules: _Rules, report: CheckReport, world: World) -> None:
    try:
        frame = world.render()
    except Exception as error:
        rules.add("render", f"render() raised {type(error).__name__}: {error}")
        frame = None
    else:
        if frame is None:
            report.notes.append(
                "render() returns None: recordings of this world have no /camera images"
            )
        else:
            frame = np.asarray(frame)
            if frame.dtype != np.uint8 or frame.ndim != 3 or frame.shape[2] != 3 or frame.size == 0:
                rules.add(
                    "render",
                    f"render() returned a {frame.dtype} array of shape {frame.shape}; expected uint8 RGB of shape (height, width, 3)",
                )
    try:
        view = world.pixel_view()
    except Exception as error:
        rules.add("render", f"pixel_view() raised {type(error).__name__}: {error}")
        return
    if view is not None:
        view = np.asarray(view, dtype=np.float64)
        if view.ndim != 2 or not np.isfinite(view).all() or view.min() < 0 or view.max() > 1:
            rules.add(
                "render",
                f"pixel_view() returned shape {view.shape} with values in [{np.nanmin(view):.3g}, {np.nanmax(view):.3g}]; expected a 2-D array in [0, 1]",
            )


def _expert(rules: _Rules, report: CheckReport, world: World, steps: int, seed: int) -> None:
    try:
        world.reset(seed=seed)
        total = 0.0
        for index in range(steps):
            action = _vector(
                rules,
                "expert",
                world.expert_action(),
                world.n_actions,
                f"expert_action() at step {index}",
            )
            if action is None:
                return
            _, reward = world.step(action)
            total += float(reward)
    except Exception as error:
        rules.add("expert", f"running the expert raised {type(error).__name__}: {error}")
        return
    report.measured["expert_mean"] = total / steps
    random_mean = report.measured.get("random_mean")
    if random_mean is not None and not report.measured["expert_mean"] > random_mean:
        rules.add(
            "expert",
            f"the expert earned {report.measured['expert_mean']:+.4f} per step over {steps} steps, "
            f"no more than random actions ({random_mean:+.4f}): the expert or the reward is wrong",
        )


SNAPSHOT_STEPS = 40  # random steps of the snapshot check: half before the snapshot, half after


def _snapshot(rules: _Rules, world: World, actions: np.ndarray, seed: int) -> None:
    """Step, snapshot, step on; restore the snapshot and step on again: the two continuations agree."""
    if not world.can_snapshot:
        return
    half = len(actions) // 2
    try:
        world.reset(seed=seed)
        for action in actions[:half]:
            world.step(action)
        snapshot = world.snapshot()
        runs = []
        for attempt in range(2):
            if attempt:
                world.restore(snapshot)
            runs.append([world.step(action) for action in actions[half:]])
    except Exception as error:
        rules.add("snapshot", f"snapshot() or restore() raised {type(error).__name__}: {error}")
        return
    for index, ((o1, r1), (o2, r2)) in enumerate(zip(*runs)):
        if not (np.array_equal(np.asarray(o1), np.asarray(o2)) and r1 == r2):
            rules.add(
                "snapshot",
                f"after restore(snapshot()) the world differs from its first continuation at step "
                f"{half + index} (reward {r1!r} then {r2!r}): the snapshot misses part of its state",
            )
            return


def _refuses_bad_action(rules: _Rules, world: World, seed: int) -> None:
    wrong = np.full(world.n_actions + 1, 0.5)
    try:
        world.reset(seed=seed)
        world.step(wrong)
    except ValueError:
        return
    except Exception as error:
        rules.add(
            "action",
            f"step() with an action of length {wrong.size} raised {type(error).__name__} ({error}); expected a ValueError saying the length should be {world.n_actions} (becca.checks.check_vector)",
        )
        return
    rules.add(
        "action",
        f"step() accepted an action of length {wrong.size}; expected a ValueError saying the length should be {world.n_actions} (becca.checks.check_vector)",
    )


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
    rules = _Rules(report)
    try:
        if _interface(rules, world):
            _run_checks(rules, report, world, int(steps), int(seed), float(bar_ms))
    finally:
        if owned:
            for attempt in ("close()", "a second close()"):
                try:
                    world.close()
                except Exception as error:
                    rules.add("close", f"{attempt} raised {type(error).__name__}: {error}")
                    break
    rules.finish()
    return report


def _run_checks(
    rules: _Rules, report: CheckReport, world: World, steps: int, seed: int, bar_ms: float
) -> None:
    actions = random_actions(world.n_actions, steps, seed)
    first = _rollout(rules, world, actions, seed, first=True, label="random actions")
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

    _render(rules, report, world)
    second = _rollout(rules, world, actions, seed, first=False, label="repeat with the same seed")
    if second is not None:
        _determinism(rules, first, second, seed, steps)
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
        _expert(rules, report, world, steps, seed)
    else:
        report.notes.append("no expert_action(): the benchmark has no expert row for this world")
    _snapshot(rules, world, actions[:SNAPSHOT_STEPS], seed)
    _refuses_bad_action(rules, world, seed)
