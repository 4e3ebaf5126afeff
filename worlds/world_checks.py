"""The checks of the world checker (:func:`worlds.world_checker.check_world`), one rule a
function, grouped by what they drive: a run of random actions (:func:`rollout`, which checks
observations, rewards, state keys and reset as it goes), the interface, determinism,
rendering, the expert, snapshots and a bad action. Each adds what it finds to a
:class:`~worlds.check_report.Rules`; the rules are named in :mod:`worlds.world_checker`."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from becca.checks import check_scalar, check_vector
from becca.world import World

from .check_report import CheckReport, Rules
from .state import flatten_state, state_fields


def checked_vector(rules: Rules, check: str, values, length: int, what: str) -> np.ndarray | None:
    """``values`` checked by :func:`becca.checks.check_vector` (``length`` numbers in [0, 1]); None (and a problem) when it fails."""
    try:
        return check_vector(values, length, what=what)
    except ValueError as error:
        rules.add(check, str(error), group=True)
        return None


def state_keys(rules: Rules, world: World, where: str, first: set[str] | None) -> set[str] | None:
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


def rollout(
    rules: Rules, world: World, actions: np.ndarray, seed: int, *, first: bool, label: str
) -> dict[str, Any] | None:
    """Reset with ``seed`` and apply ``actions``; the observations and rewards, with timings. None if the world raised.

    The ``first`` run also checks every observation, reward and state (the repeat is compared with it instead).
    """
    n_obs = world.n_observations
    observations, rewards, wall, cpu = [], [], [], []

    def keep(observation, what: str):
        if first:
            checked_vector(rules, "observation", observation, n_obs, what)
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
    keys = state_keys(rules, world, "after reset", None) if first else None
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
            keys = state_keys(rules, world, f"after step {index}", keys)
    return {
        "observations": observations,
        "rewards": rewards,
        "wall": np.array(wall),
        "cpu": np.array(cpu),
    }


def interface(rules: Rules, world: World) -> bool:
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


def determinism(rules: Rules, first: dict, second: dict, seed: int, steps: int) -> None:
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


def render(rules: Rules, report: CheckReport, world: World) -> None:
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


def expert(rules: Rules, report: CheckReport, world: World, steps: int, seed: int) -> None:
    try:
        world.reset(seed=seed)
        total = 0.0
        for index in range(steps):
            action = checked_vector(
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


SNAPSHOT_STEPS = 40
"""Random steps of the snapshot check: half before the snapshot, half after."""


def snapshot(rules: Rules, world: World, actions: np.ndarray, seed: int) -> None:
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


def refuses_bad_action(rules: Rules, world: World, seed: int) -> None:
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


def after_close(rules: Rules, world: World, seed: int) -> None:
    """``close()`` twice, then ``step`` and ``render`` must raise :func:`worlds.closing.closed_error`."""
    from .closing import closed_error

    for attempt in ("close()", "a second close()"):
        try:
            world.close()
        except Exception as error:
            rules.add("close", f"{attempt} raised {type(error).__name__}: {error}")
            return
    name = str(getattr(world, "name", type(world).__name__))
    for call, do in (
        ("step", lambda: world.step(np.zeros(world.n_actions))),
        ("render", world.render),
    ):
        expected = str(closed_error(name, call))
        try:
            value = do()
        except ValueError as error:
            if str(error) != expected:
                rules.add("close", f"{call} after close() raised {error!r}, expected {expected!r}")
            continue
        except Exception as error:
            rules.add(
                "close",
                f"{call} after close() raised {type(error).__name__}: {error}, expected ValueError: {expected}",
            )
            continue
        if call == "step" or value is not None:
            rules.add("close", f"{call} after close() returned, expected ValueError: {expected}")
