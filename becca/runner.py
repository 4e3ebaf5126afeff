"""The loop that connects an agent to a world.

``run`` feeds each observation and reward to the agent and each action back to the
world, validates what the world returns, and hands every step to callbacks, so that
recording, plotting and checkpointing hook in without touching the loop.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from .agent import Agent
from .checks import check_scalar, check_vector
from .world import World


class StepAgent(Protocol):
    """Anything that maps (observation, reward) to an action: BECCA or a baseline."""

    def step(self, observation: np.ndarray, reward: float) -> np.ndarray: ...


@dataclass
class Step:
    """What happened at one step, as callbacks see it.

    ``observation`` and ``reward`` are what the world returned after ``action``;
    ``agent_seconds`` and ``world_seconds`` are wall-clock costs of the two calls.
    """

    index: int
    observation: np.ndarray
    action: np.ndarray
    reward: float
    agent_seconds: float
    world_seconds: float


class Callback:
    """Hooks into :func:`run`. Override any of them; all default to doing nothing."""

    def on_start(
        self, agent: StepAgent, world: World, observation: np.ndarray, steps: int, seed: int | None
    ) -> None:
        """Called once after ``world.reset``, with the first observation."""

    def on_step(self, step: Step, agent: StepAgent, world: World) -> None:
        """Called after every step."""

    def on_end(self, result: RunResult, agent: StepAgent, world: World) -> None:
        """Called once when the run ends, normally, by Ctrl-C or by an exception."""


@dataclass
class RunResult:
    """Per-step record of a run.

    Arrays have one row per completed step: ``rewards`` (steps,), ``actions``
    (steps, n_actions), ``agent_seconds`` and ``world_seconds`` (steps,).
    ``interrupted`` is True when Ctrl-C or SIGTERM ended the run early.
    """

    world: str
    steps_requested: int
    rewards: np.ndarray
    actions: np.ndarray
    agent_seconds: np.ndarray
    world_seconds: np.ndarray
    interrupted: bool = False
    error: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    torn: bool = False
    """True when an interrupt came inside a step (a second signal, or Ctrl-C where signals
    are not held): the agent may have taken part of a step the result does not count."""
    stopped_by: str | None = None
    """The signal that ended the run early (``"SIGINT"``, ``"SIGTERM"``), or None."""
    observation: np.ndarray | None = None
    """The world's last observation, which the agent has not seen yet (for resuming)."""
    reward: float = 0.0
    """The reward that came with :attr:`observation`."""

    @property
    def steps(self) -> int:
        return int(self.rewards.shape[0])

    @property
    def mean_reward(self) -> float:
        return float(self.rewards.mean()) if self.steps else float("nan")

    @property
    def last_half_mean(self) -> float:
        """Mean reward over the second half of the completed steps (the benchmark's score)."""
        return float(self.rewards[self.steps // 2 :].mean()) if self.steps else float("nan")

    @property
    def ms_per_step(self) -> float:
        """Median wall-clock milliseconds per step, agent and world together."""
        return (
            float(np.median(self.agent_seconds + self.world_seconds) * 1e3)
            if self.steps
            else float("nan")
        )


def check_observation(world: World, observation) -> np.ndarray:
    return check_vector(
        observation, world.n_observations, what=f"observation from world {world.name!r}"
    )


def run(
    agent: StepAgent,
    world: World,
    steps: int,
    *,
    seed: int | None = None,
    progress: bool | str = False,
    callbacks: Iterable[Callback] = (),
    start: tuple[np.ndarray, float] | None = None,
) -> RunResult:
    """Run ``agent`` in ``world`` for ``steps`` steps and return a :class:`RunResult`.

    The world is reset with ``seed``, and the agent's first step sees the first
    observation with reward 0; or, with ``start`` = (observation, reward), the world is
    taken as it is (restored from a snapshot) and the agent's first step sees those.
    ``progress`` shows the run's progress on stderr (:class:`ProgressBar`): True a bar where
    stderr is a terminal and lines elsewhere, ``"bar"`` or ``"lines"`` the one named.
    ``callbacks`` see every step, in order; to record the run to an MCAP file, pass
    ``callbacks=[testbed.logs.Recorder(path)]``.

    Ctrl-C (SIGINT) and SIGTERM end the run at the next step boundary, never inside a
    step or a callback (see :class:`StepBoundary`): the result, the agent and what the
    callbacks wrote cover the same completed steps. A second signal before the
    boundary stops at once, inside the step; the result is then marked ``torn``.
    Raises ``ValueError`` naming the world and the element when a world returns an
    observation or reward of the wrong shape or range.
    """
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
        raise ValueError(f"steps must be a non-negative integer, got {steps!r}")
    callbacks = list(callbacks)
    if progress not in (False, True, "bar", "lines"):
        raise ValueError(f"progress must be True, False, 'bar' or 'lines', got {progress!r}")
    if progress:
        callbacks.append(ProgressBar(bar=None if progress is True else progress == "bar"))

    columns = _Columns(steps, world.n_actions)
    error: str | None = None

    if start is None:
        observation = check_observation(world, world.reset(seed=seed))
        reward = 0.0
    else:
        observation = check_observation(world, start[0])
        reward = check_scalar(start[1], what=f"start reward for world {world.name!r}")
    if isinstance(agent, Agent):  # its saved file records where it learned
        agent.trained_in = {
            "name": world.name,
            "n_observations": world.n_observations,
            "n_actions": world.n_actions,
        }
    with StepBoundary() as boundary, single_threaded_blas():
        for callback in callbacks:
            callback.on_start(agent, world, observation, steps, seed)
        torn = False
        try:
            for index in range(steps):
                if boundary.received:
                    break
                t0 = time.perf_counter()
                action = check_vector(
                    agent.step(observation, reward),
                    world.n_actions,
                    what=f"action from {type(agent).__name__}",
                )
                t1 = time.perf_counter()
                observation, reward = world.step(action)
                t2 = time.perf_counter()
                observation = check_observation(world, observation)
                reward = check_scalar(reward, what=f"reward from world {world.name!r}")
                columns.append(reward, action, t1 - t0, t2 - t1)
                record_step = Step(index, observation, action, reward, t1 - t0, t2 - t1)
                for callback in callbacks:
                    callback.on_step(record_step, agent, world)
        except KeyboardInterrupt:
            # Not held to a step boundary: a second signal, or a run outside the main thread.
            torn = True
        except BaseException as exc:
            error = f"{type(exc).__name__}: {exc}"
            result = columns.result(world, steps, error=error)
            for callback in callbacks:
                callback.on_end(result, agent, world)
            raise
        result = columns.result(world, steps, error=error)
        result.interrupted = torn or boundary.received is not None
        result.torn = torn
        result.stopped_by = boundary.received
        result.observation, result.reward = observation, reward
        if world.episodes is not None:
            result.extra["episodes"] = int(world.episodes)
        boundary.finishing = True  # a signal now would cut a log's closing in half: noted
        for callback in callbacks:
            callback.on_end(result, agent, world)
        if boundary.late:
            result.extra["signals_while_finishing"] = list(boundary.late)
    return result


class StepBoundary:
    """A context in which SIGINT and SIGTERM are held until the code checks :attr:`received`.

    While it is active, the first SIGINT or SIGTERM only records its name in
    :attr:`received`; the code inside stops at its next boundary (for :func:`run`,
    between two steps), so no step, log record or save is cut in half. A second
    signal raises ``KeyboardInterrupt`` at once. Signals are held only in the main
    thread of a main process whose handlers are Python's defaults (or an outer
    :class:`StepBoundary`): elsewhere (pool workers, threads, programs with their own
    handlers) they behave as before. Contexts nest; an inner one passes what it
    received to the outer one. Once :attr:`finishing` is set, one more signal is noted
    and the next raises.
    """

    SIGNALS = ("SIGINT", "SIGTERM")

    def __init__(self) -> None:
        self.received: str | None = None
        self.finishing = False
        """Set once the work inside has ended and what remains finishes it (callbacks that close
        a log, say): from then on signals are noted in :attr:`late`, not obeyed, until a second
        of them, which raises ``KeyboardInterrupt``."""
        self.late: list[str] = []
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> StepBoundary:
        if (
            threading.current_thread() is not threading.main_thread()
            or multiprocessing.parent_process() is not None
        ):
            return self
        for name in self.SIGNALS:
            number = getattr(signal, name)
            current = signal.getsignal(number)
            outer = getattr(current, "__self__", None)
            ours = isinstance(outer, StepBoundary)
            if ours and outer.received and not self.received:
                self.received = outer.received  # a signal came before this context began
            if ours or current in (signal.default_int_handler, signal.SIG_DFL):
                self._previous[number] = current
                signal.signal(number, self._hold)
        return self

    def _hold(self, number: int, frame: Any) -> None:
        name = signal.Signals(number).name
        if self.finishing:
            self.late.append(name)
            if len(self.late) >= 2:
                raise KeyboardInterrupt
            return
        if self.received is not None:
            raise KeyboardInterrupt
        self.received = name

    def __exit__(self, *exc: object) -> None:
        for number, handler in self._previous.items():
            signal.signal(number, handler)
            outer = getattr(handler, "__self__", None)
            if isinstance(outer, StepBoundary) and self.received and not outer.received:
                outer.received = self.received
        self._previous.clear()


class _Columns:
    """The per-step columns of a run, grown as steps complete (a run of 10^12 steps
    requested takes memory for the steps it does, not for the steps it might do)."""

    def __init__(self, steps: int, n_actions: int) -> None:
        capacity = min(steps, 4096)
        self.done = 0
        self.rewards = np.zeros(capacity)
        self.actions = np.zeros((capacity, n_actions))
        self.agent_seconds = np.zeros(capacity)
        self.world_seconds = np.zeros(capacity)

    def append(self, reward: float, action: np.ndarray, agent: float, world: float) -> None:
        i = self.done
        if i == self.rewards.shape[0]:
            for name in ("rewards", "actions", "agent_seconds", "world_seconds"):
                old = getattr(self, name)
                grown = np.zeros((max(2 * i, 1),) + old.shape[1:])
                grown[:i] = old
                setattr(self, name, grown)
        self.rewards[i], self.actions[i] = reward, action
        self.agent_seconds[i], self.world_seconds[i] = agent, world
        self.done = i + 1

    def result(self, world: World, steps: int, *, error: str | None) -> RunResult:
        n = self.done
        return RunResult(
            world=world.name,
            steps_requested=steps,
            rewards=self.rewards[:n].copy(),
            actions=self.actions[:n].copy(),
            agent_seconds=self.agent_seconds[:n].copy(),
            world_seconds=self.world_seconds[:n].copy(),
            error=error,
        )


def single_threaded_blas():
    """Limit BLAS to one thread for the run, where threadpoolctl is installed.

    The agent's matrices are small: on a 2-core machine with other work (or a pool
    of runs, one per core) a threaded BLAS spends far more time synchronizing than
    computing (measured here: a 468x2468 float32 matrix-vector product took 0.3 ms on
    one thread and 16 ms on two while other processes were running).
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


class ProgressLines(Callback):
    """Progress as whole lines on stderr (or ``stream``), for logs and pipes where a bar's
    carriage returns would pile up: one every ``every`` seconds and one at the end,
    ``grid_1D: step 2,000 of 20,000 (10%), 1,530 steps/s, mean reward +0.012``."""

    def __init__(
        self,
        every: float = 10.0,
        stream: Any = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.every, self.stream, self.clock = float(every), stream, clock

    def on_start(self, agent, world, observation, steps, seed) -> None:
        self.name, self.total, self.sum = world.name, int(steps), 0.0
        self.started = self.last = self.clock()
        self.done = 0

    def on_step(self, step: Step, agent, world) -> None:
        self.sum += step.reward
        self.done = step.index + 1
        if self.done % 100 == 0 and self.clock() - self.last >= self.every:
            self._line()

    def on_end(self, result: RunResult, agent, world) -> None:
        self.done = result.steps
        self._line()

    def _line(self) -> None:
        now = self.last = self.clock()
        rate = self.done / max(now - self.started, 1e-9)
        share = f" ({100 * self.done / self.total:.0f}%)" if self.total else ""
        mean = f", mean reward {self.sum / self.done:+.3f}" if self.done else ""
        line = (
            f"{self.name}: step {self.done:,} of {self.total:,}{share}, {rate:,.0f} steps/s{mean}"
        )
        print(line, file=self.stream or sys.stderr, flush=True)


class ProgressBar(Callback):
    """Progress of a run on stderr: a tqdm bar (steps per second, mean reward so far) where
    stderr is a terminal (or ``bar`` is True); elsewhere :class:`ProgressLines`."""

    def __init__(self, every: int = 100, bar: bool | None = None) -> None:
        self.every = every
        self.use_bar = bar  # None: a bar where stderr is a terminal
        self.total = 0.0
        self.lines: ProgressLines | None = None

    def on_start(self, agent, world, observation, steps, seed) -> None:
        self.total = 0.0
        if not (sys.stderr.isatty() if self.use_bar is None else self.use_bar):
            self.lines = ProgressLines()
            self.lines.on_start(agent, world, observation, steps, seed)
            return
        try:
            from tqdm import tqdm
        except ImportError:
            raise ImportError(
                "becca.run(progress=True) needs tqdm, which is not installed: pip install tqdm "
                "(or install the project with its testbed extra, pip install '.[testbed]')"
            ) from None

        self.bar = tqdm(total=steps, desc=world.name, unit="step", dynamic_ncols=True)

    def on_step(self, step: Step, agent, world) -> None:
        if self.lines is not None:
            self.lines.on_step(step, agent, world)
            return
        self.total += step.reward
        if (step.index + 1) % self.every == 0:
            self.bar.update(self.every)
            self.bar.set_postfix(mean_reward=f"{self.total / (step.index + 1):+.3f}")

    def on_end(self, result: RunResult, agent, world) -> None:
        if self.lines is not None:
            self.lines.on_end(result, agent, world)
            return
        self.bar.update(result.steps - self.bar.n)
        self.bar.close()
