"""The loop that connects an agent to a world.

``run`` feeds each observation and reward to the agent and each action back to the
world, validates what the world returns, and hands every step to callbacks, so that
recording, plotting and checkpointing hook in without touching the loop.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field
from typing import Any, Iterable, Protocol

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

    def on_end(self, result: "RunResult", agent: StepAgent, world: World) -> None:
        """Called once when the run ends, normally, by Ctrl-C or by an exception."""


@dataclass
class RunResult:
    """Per-step record of a run.

    Arrays have one row per completed step: ``rewards`` (steps,), ``actions``
    (steps, n_actions), ``agent_seconds`` and ``world_seconds`` (steps,).
    ``interrupted`` is True when Ctrl-C ended the run early.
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
    progress: bool = False,
    callbacks: Iterable[Callback] = (),
) -> RunResult:
    """Run ``agent`` in ``world`` for ``steps`` steps and return a :class:`RunResult`.

    The world is reset with ``seed``. The agent's first step sees the first
    observation with reward 0. ``progress`` shows a progress bar (steps per second,
    mean reward so far). ``callbacks`` see every step, in order; to record the run to an
    MCAP file, pass ``callbacks=[testbed.logs.Recorder(path)]``. Ctrl-C ends the run
    cleanly with the steps done so far.
    Raises ``ValueError`` naming the world and the element when a world returns an
    observation or reward of the wrong shape or range.
    """
    if not isinstance(steps, (int, np.integer)) or steps < 0:
        raise ValueError(f"steps must be a non-negative integer, got {steps!r}")
    callbacks = list(callbacks)
    if progress:
        callbacks.append(ProgressBar())

    rewards = np.zeros(steps)
    actions = np.zeros((steps, world.n_actions))
    agent_seconds = np.zeros(steps)
    world_seconds = np.zeros(steps)
    done = 0
    interrupted = False
    error: str | None = None

    observation = check_observation(world, world.reset(seed=seed))
    if isinstance(agent, Agent):  # its saved file records where it learned
        agent.trained_in = {
            "name": world.name,
            "n_observations": world.n_observations,
            "n_actions": world.n_actions,
        }
    reward = 0.0
    for callback in callbacks:
        callback.on_start(agent, world, observation, steps, seed)
    with single_threaded_blas():
        try:
            for index in range(steps):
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
                rewards[index] = reward
                actions[index] = action
                agent_seconds[index] = t1 - t0
                world_seconds[index] = t2 - t1
                done = index + 1
                record_step = Step(index, observation, action, reward, t1 - t0, t2 - t1)
                for callback in callbacks:
                    callback.on_step(record_step, agent, world)
        except KeyboardInterrupt:
            interrupted = True
        except BaseException as exc:
            error = f"{type(exc).__name__}: {exc}"
            result = _result(
                world,
                steps,
                done,
                rewards,
                actions,
                agent_seconds,
                world_seconds,
                interrupted,
                error,
            )
            for callback in callbacks:
                callback.on_end(result, agent, world)
            raise
    result = _result(
        world, steps, done, rewards, actions, agent_seconds, world_seconds, interrupted, error
    )
    if world.episodes is not None:
        result.extra["episodes"] = int(world.episodes)
    for callback in callbacks:
        callback.on_end(result, agent, world)
    return result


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


def _result(
    world, steps, done, rewards, actions, agent_seconds, world_seconds, interrupted, error
) -> RunResult:
    return RunResult(
        world=world.name,
        steps_requested=steps,
        rewards=rewards[:done].copy(),
        actions=actions[:done].copy(),
        agent_seconds=agent_seconds[:done].copy(),
        world_seconds=world_seconds[:done].copy(),
        interrupted=interrupted,
        error=error,
    )


class ProgressBar(Callback):
    """A tqdm progress bar showing steps per second and the mean reward so far."""

    def __init__(self, every: int = 100) -> None:
        self.every = every
        self.total = 0.0

    def on_start(self, agent, world, observation, steps, seed) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=steps, desc=world.name, unit="step", dynamic_ncols=True)
        self.total = 0.0

    def on_step(self, step: Step, agent, world) -> None:
        self.total += step.reward
        if (step.index + 1) % self.every == 0:
            self.bar.update(self.every)
            self.bar.set_postfix(mean_reward=f"{self.total / (step.index + 1):+.3f}")

    def on_end(self, result: RunResult, agent, world) -> None:
        self.bar.update(result.steps - self.bar.n)
        self.bar.close()
