"""becca.run: every agent kind on every classic world, clear errors for bad worlds, Ctrl-C."""

from __future__ import annotations

import sys

import numpy as np
import pytest

import becca
import worlds
from becca import Callback, World
from becca.baselines import make_agent
from testbed.bench import AGENTS, CLASSIC_WORLDS


class Log(Callback):
    """Remembers every hook call."""

    def __init__(self) -> None:
        self.started = None
        self.steps: list[becca.Step] = []
        self.ended: becca.RunResult | None = None
        self.end_calls = 0

    def on_start(self, agent, world, observation, steps, seed) -> None:
        self.started = (observation.copy(), steps, seed)

    def on_step(self, step, agent, world) -> None:
        self.steps.append(step)

    def on_end(self, result, agent, world) -> None:
        self.ended = result
        self.end_calls += 1


class Counter(World):
    """A tiny world whose reward at step t (1-based) is ``rewards[t - 1]``; faults can be planted at one step.

    ``fault`` is one of None, "short" (observation one element short), "nan"
    (observation element 2 is NaN), "high" (observation element 1 is 1.5),
    "reward_high" (reward 1.5), "reward_nan", "reward_str", "interrupt"
    (KeyboardInterrupt) or "crash" (RuntimeError), raised at step ``at`` (1-based);
    at=0 plants an observation fault in ``reset``.
    """

    name = "counter"
    n_observations = 4
    n_actions = 2

    def __init__(self, fault: str | None = None, at: int = 1, rewards=None) -> None:
        super().__init__(fault=fault, at=at)
        self.fault, self.at = fault, at
        self.rewards = rewards
        self.t = 0
        self.seen_actions: list[np.ndarray] = []

    def _observation(self) -> np.ndarray:
        obs = np.full(4, 0.25)
        obs[self.t % 4] = 1.0
        if self.t == self.at:
            if self.fault == "short":
                return obs[:3]
            if self.fault == "nan":
                obs[2] = np.nan
            if self.fault == "high":
                obs[1] = 1.5
        return obs

    def reset(self, seed=None):
        self.rng = np.random.default_rng(seed)
        self.t = 0
        return self._observation()

    def step(self, action):
        self.t += 1
        self.seen_actions.append(np.array(action))
        reward = (
            float(self.rewards[self.t - 1])
            if self.rewards is not None
            else float(self.rng.uniform(-1, 1))
        )
        if self.t == self.at:
            if self.fault == "interrupt":
                raise KeyboardInterrupt
            if self.fault == "crash":
                raise RuntimeError("the simulator fell over")
            reward = {"reward_high": 1.5, "reward_nan": float("nan"), "reward_str": "0.5"}.get(
                self.fault, reward
            )
        return self._observation(), reward


class FirstAction:
    """An agent that always issues action 0 and remembers what it was given."""

    def __init__(self) -> None:
        self.given: list[tuple[np.ndarray, float]] = []

    def step(self, observation, reward):
        self.given.append((np.array(observation), reward))
        return np.array([1.0, 0.0])


# Every agent kind on every classic world -----------------------------------------------------


@pytest.mark.parametrize("kind", AGENTS)
@pytest.mark.parametrize("name", CLASSIC_WORLDS)
def test_each_agent_runs_in_each_classic_world(name, kind):
    steps = 40
    results = []
    for _ in range(2):
        with worlds.make(name) as world:
            agent = make_agent(kind, world, seed=3)
            log = Log()
            result = becca.run(agent, world, steps, seed=3, callbacks=[log])
        results.append(result)
        assert result.world == name
        assert result.steps == steps and not result.interrupted and result.error is None
        assert result.actions.shape == (steps, world.n_actions)
        assert np.all((result.actions >= 0) & (result.actions <= 1))
        assert np.all((result.rewards >= -1) & (result.rewards <= 1))
        assert np.all(result.agent_seconds > 0) and np.all(result.world_seconds > 0)
        # callbacks saw exactly what the result holds
        assert [s.index for s in log.steps] == list(range(steps))
        np.testing.assert_array_equal([s.reward for s in log.steps], result.rewards)
        np.testing.assert_array_equal(np.array([s.action for s in log.steps]), result.actions)
        assert log.started[1:] == (steps, 3) and log.started[0].shape == (world.n_observations,)
        assert log.ended is not None and log.end_calls == 1 and log.ended.steps == steps
    # same seeds, same run
    np.testing.assert_array_equal(results[0].rewards, results[1].rewards)
    np.testing.assert_array_equal(results[0].actions, results[1].actions)


# The loop itself -----------------------------------------------------------------------------


def test_agent_sees_reset_observation_with_zero_reward_then_world_outputs():
    world = Counter(rewards=np.linspace(-1, 1, 10))
    agent = FirstAction()
    result = becca.run(agent, world, 10, seed=0)
    first_obs, first_reward = agent.given[0]
    np.testing.assert_array_equal(first_obs, [1.0, 0.25, 0.25, 0.25])
    assert first_reward == 0.0
    # the agent's step t+1 sees the reward of world step t
    assert [r for _, r in agent.given[1:]] == pytest.approx(np.linspace(-1, 1, 10)[:9])
    np.testing.assert_array_equal(world.seen_actions, [[1.0, 0.0]] * 10)
    np.testing.assert_allclose(result.rewards, np.linspace(-1, 1, 10))


def test_result_scores():
    rewards = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 0.5])
    result = becca.run(FirstAction(), Counter(rewards=rewards), 6)
    assert result.mean_reward == pytest.approx(2.5 / 6)
    assert result.last_half_mean == pytest.approx(2.5 / 3)
    assert result.ms_per_step == pytest.approx(
        np.median(result.agent_seconds + result.world_seconds) * 1e3
    )
    empty = becca.run(FirstAction(), Counter(), 0)
    assert empty.steps == 0 and np.isnan(empty.mean_reward) and np.isnan(empty.last_half_mean)


def test_same_seed_same_rewards_different_seed_different():
    a = becca.run(FirstAction(), Counter(), 20, seed=1).rewards
    b = becca.run(FirstAction(), Counter(), 20, seed=1).rewards
    c = becca.run(FirstAction(), Counter(), 20, seed=2).rewards
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("steps", [-1, 2.5, "10"])
def test_bad_step_count(steps):
    with pytest.raises(ValueError, match="steps must be a non-negative integer"):
        becca.run(FirstAction(), Counter(), steps)


def test_progress_bar_writes_to_stderr_on_a_terminal(capsys, monkeypatch):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    result = becca.run(FirstAction(), Counter(), 250, progress=True)
    err = capsys.readouterr().err
    assert result.steps == 250
    assert "counter" in err and "250/250" in err and "mean_reward" in err


def test_progress_to_a_file_is_lines_without_carriage_returns(capsys):
    """Where stderr is not a terminal (here pytest's capture) the progress is whole lines: one
    at the end of a short run, none of a bar's redraws."""
    becca.run(FirstAction(), Counter(), 250, progress=True)
    err = capsys.readouterr().err
    assert "\r" not in err
    assert err.splitlines() == [err.splitlines()[0]] and "counter: step 250 of 250 (100%)" in err
    assert "mean reward" in err


# Bad worlds give clear errors ----------------------------------------------------------------


@pytest.mark.parametrize(
    "fault, at, message",
    [
        (
            "short",
            0,
            r"observation from world 'counter': expected a vector of length 4, got shape \(3,\)",
        ),
        (
            "short",
            3,
            r"observation from world 'counter': expected a vector of length 4, got shape \(3,\)",
        ),
        ("nan", 2, r"observation from world 'counter': element 2 is nan"),
        (
            "high",
            5,
            r"observation from world 'counter': element 1 is 1.5, outside the expected range \[0.0, 1.0\]",
        ),
        (
            "reward_high",
            4,
            r"reward from world 'counter': got 1.5, outside the expected range \[-1.0, 1.0\]",
        ),
        ("reward_nan", 1, r"reward from world 'counter': got nan, expected a finite number"),
        (
            "reward_str",
            2,
            r"reward from world 'counter': expected a number in \[-1.0, 1.0\], got str '0.5'",
        ),
    ],
)
def test_bad_world_output_names_world_and_element(fault, at, message):
    log = Log()
    with pytest.raises(ValueError, match=message):
        becca.run(FirstAction(), Counter(fault, at), 10, callbacks=[log])
    if at > 0:  # the run started: callbacks still get on_end, with the steps before the fault
        assert log.end_calls == 1
        assert log.ended.steps == at - 1 and log.ended.error.startswith("ValueError")


def test_bad_action_names_the_agent():
    class Wrong:
        def step(self, observation, reward):
            return np.array([0.5, 2.0])

    with pytest.raises(
        ValueError, match=r"action from Wrong: element 1 is 2.0, outside the expected range"
    ):
        becca.run(Wrong(), Counter(), 5)


def test_world_exception_reaches_callbacks_and_propagates():
    log = Log()
    with pytest.raises(RuntimeError, match="fell over"):
        becca.run(FirstAction(), Counter("crash", 4), 10, callbacks=[log])
    assert log.ended.steps == 3 and log.ended.error == "RuntimeError: the simulator fell over"


# Ctrl-C ends the run cleanly -----------------------------------------------------------------


@pytest.mark.parametrize("k", [1, 7, 10])
def test_keyboard_interrupt_in_world_keeps_completed_steps(k):
    rewards = np.linspace(0, 1, 10)
    log = Log()
    result = becca.run(FirstAction(), Counter("interrupt", k, rewards=rewards), 10, callbacks=[log])
    assert result.interrupted and result.error is None
    assert result.steps == k - 1 and result.steps_requested == 10
    np.testing.assert_allclose(result.rewards, rewards[: k - 1])
    assert result.actions.shape == (k - 1, 2)
    assert log.end_calls == 1 and log.ended is result


@pytest.mark.parametrize("k", [0, 4])
def test_keyboard_interrupt_in_callback_after_step_k(k):
    class StopAt(Callback):
        def on_step(self, step, agent, world):
            if step.index == k:
                raise KeyboardInterrupt

    log = Log()
    result = becca.run(FirstAction(), Counter(), 10, callbacks=[log, StopAt()])
    # step k completed (and was seen by the callbacks before StopAt) before Ctrl-C
    assert result.interrupted and result.steps == k + 1 == len(log.steps)
    assert log.ended is result


def test_keyboard_interrupt_in_agent():
    class Impatient(FirstAction):
        def step(self, observation, reward):
            if len(self.given) == 5:
                raise KeyboardInterrupt
            return super().step(observation, reward)

    log = Log()
    result = becca.run(Impatient(), Counter(), 10, callbacks=[log])
    assert result.interrupted and result.steps == 5 and log.ended is result


class _SignalsWhileEnding(Callback):
    """Sends itself ``count`` SIGINTs while the run's end is being written, then finishes."""

    def __init__(self, count: int) -> None:
        self.count, self.finished = count, False

    def on_end(self, result, agent, world) -> None:
        import os
        import signal

        for _ in range(self.count):
            os.kill(os.getpid(), signal.SIGINT)
        self.finished = True


def test_a_signal_while_the_run_ends_is_noted_and_the_end_is_written():
    ending = _SignalsWhileEnding(1)
    result = becca.run(FirstAction(), Counter(), 50, callbacks=[ending])
    assert ending.finished and result.steps == 50
    assert result.extra["signals_while_finishing"] == ["SIGINT"]


def test_a_second_signal_while_the_run_ends_stops_it():
    ending = _SignalsWhileEnding(2)
    with pytest.raises(KeyboardInterrupt):
        becca.run(FirstAction(), Counter(), 50, callbacks=[ending])
    assert not ending.finished
