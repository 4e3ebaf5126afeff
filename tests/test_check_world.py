"""worlds.check: each class of mistake, on a deliberately broken world, is reported in plain words."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

import worlds
from becca.checks import check_vector
from becca.world import World
from worlds.world_checker import CheckReport, random_actions

STEPS = 40


class Line(World):
    """A correct small world: a point on 11 cells of a line, rewarded at the middle; one-hot position, 2 actions."""

    name = "line"
    n_observations = 11
    n_actions = 2

    def reset(self, seed=None):
        self.rng = np.random.default_rng(seed)
        self.position = int(self.rng.integers(11))
        return self._observe()

    def step(self, action):
        action = check_vector(action, self.n_actions, what="action for world 'line'")
        move = int(action[0] > 0.5) - int(action[1] > 0.5)
        if self.rng.random() < 0.1:
            move = int(self.rng.integers(-1, 2))
        self.position = int(np.clip(self.position + move, 0, 10))
        return self._observe(), float(self.position == 5)

    def _observe(self):
        return np.eye(11)[self.position]

    def expert_action(self):
        return np.array([float(self.position < 5), float(self.position > 5)])

    def state(self):
        return {"position": self.position}


def report_of(world: World, **options) -> CheckReport:
    return worlds.check(world, steps=STEPS, bar_ms=options.pop("bar_ms", 50.0), **options)


def test_a_correct_world_has_no_problems():
    report = report_of(Line())
    assert report.ok, report.format()
    assert report.measured["expert_mean"] > report.measured["random_mean"]
    assert "OK: no problems found" in report.format()
    assert any("render() returns None" in note for note in report.notes)


@pytest.mark.parametrize(
    "broken, check, message",
    [
        (
            "short",
            "observation",
            r"observation after step 0: expected a vector of length 11, got shape \(10,\) \(and 39 more like it\)",
        ),
        (
            "above",
            "observation",
            r"observation after step \d+: element \d+ is 1.5, outside the expected range \[0.0, 1.0\]",
        ),
        (
            "nan",
            "observation",
            r"observation after step \d+: element 0 is nan, expected a finite number",
        ),
        (
            "reward_nan",
            "reward",
            r"reward after step \d+: got nan, expected a finite number in \[-1.0, 1.0\]",
        ),
        (
            "reward_big",
            "reward",
            r"reward after step \d+: got 2.0, outside the expected range \[-1.0, 1.0\]",
        ),
        (
            "global_random",
            "determinism",
            r"two runs with seed 0 and the same actions differ in the observation after step \d+.*outside self.rng",
        ),
        (
            "seeded_once",
            "reset",
            r"reset\(seed=0\) after 40 steps returned a different first observation",
        ),
        ("bad_expert", "expert", r"the expert earned .* no more than random actions"),
        (
            "lax_actions",
            "action",
            r"step\(\) accepted an action of length 3; expected a ValueError saying the length should be 2",
        ),
        (
            "float_render",
            "render",
            r"render\(\) returned a float64 array of shape \(4, 4\); expected uint8 RGB",
        ),
        (
            "changing_state",
            "state",
            r"state\(\) after step \d+ has keys that differ from the first state's \('extra'\)",
        ),
        (
            "object_state",
            "state",
            r"state\(\) after reset: world state 'where': cannot record a object",
        ),
        ("crash", "step", r"step 7 \(random actions\) raised ZeroDivisionError: boom"),
    ],
)
def test_each_mistake_is_caught_and_named(broken, check, message):
    world = BROKEN[broken]()
    report = report_of(world)
    assert not report.ok
    assert check in report.checks_failed(), report.format()
    assert any(re.search(message, p.message) for p in report.problems if p.check == check), (
        report.format()
    )
    assert f"PROBLEM ({check})" in report.format()


@pytest.mark.slow
def test_slow_step_is_flagged_against_the_bar():
    report = worlds.check(Slow(), steps=25)  # the default 1 ms bar; each step sleeps 5 ms
    assert report.checks_failed() == {"speed"}, report.format()
    (problem,) = report.problems
    assert "over the 1 ms bar" in problem.message and report.measured["median_ms"] >= 5.0
    assert (
        report.measured["cpu_ms"] < report.measured["median_ms"]
    )  # sleeping costs no CPU, and the report says so


def test_bad_sizes_stop_the_check_with_a_plain_message():
    world = Line()
    world.n_observations = 0
    world.timestep = -1.0
    report = report_of(world)
    assert [p.check for p in report.problems] == ["interface", "interface"]
    assert "n_observations is 0; expected a positive integer" in report.problems[0].message
    assert "timestep" in report.problems[1].message


def test_check_by_name_makes_and_closes_the_world():
    report = worlds.check("grid_1D", options={"jump_fraction": 0.0}, steps=30, bar_ms=50)
    assert report.ok, report.format() and report.world == "grid_1D"


def test_a_world_made_by_name_must_refuse_step_and_render_after_close(monkeypatch):
    """Line keeps stepping after close(): the checker says so and what it expected; the same
    world with worlds.Closable passes."""
    from worlds import registry
    from worlds.closing import Closable

    class ClosableLine(Closable, Line):
        pass

    registry._load()
    for name, factory in (("line", Line), ("closable_line", ClosableLine)):
        monkeypatch.setitem(
            registry._REGISTRY, name, registry.Entry(name, factory, "test", "tests")
        )
    report = worlds.check("line", steps=STEPS, bar_ms=50)
    assert report.checks_failed() == {"close"}
    assert (
        "step after close() returned, expected ValueError: world 'line': step after close(); "
        "make a new world" in report.format()
    )
    assert worlds.check("closable_line", steps=STEPS, bar_ms=50).ok


def test_random_actions_mix_one_hot_and_graded():
    actions = random_actions(4, 500, seed=0)
    assert actions.shape == (500, 4) and actions.min() >= 0 and actions.max() <= 1
    one_hot = np.isin(actions, (0.0, 1.0)).all(axis=1)
    assert 0.7 < one_hot.mean() < 0.9
    np.testing.assert_array_equal(actions, random_actions(4, 500, seed=0))


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match=r"steps must be an integer >= 20, got 5"):
        worlds.check(Line(), steps=5)
    with pytest.raises(ValueError, match=r"bar_ms"):
        worlds.check(Line(), bar_ms=0)
    with pytest.raises(ValueError, match=r"options are for a world given by name"):
        worlds.check(Line(), options={"a": 1})
    with pytest.raises(ValueError, match=r"unknown world 'nowhere'"):
        worlds.check("nowhere")


# The broken worlds ---------------------------------------------------------------------------------


class Short(Line):
    def _observe(self):
        return super()._observe()[:10]


class Above(Line):
    def _observe(self):
        observation = super()._observe()
        observation[self.position] = 1.5
        return observation


class NaN(Line):
    def _observe(self):
        observation = super()._observe()
        observation[0] = np.nan
        return observation


class RewardNaN(Line):
    def step(self, action):
        observation, reward = super().step(action)
        return observation, float("nan") if self.rng.random() < 0.2 else reward


class RewardBig(Line):
    def step(self, action):
        observation, _ = super().step(action)
        return observation, 2.0


class GlobalRandom(Line):
    """Draws its noise from numpy's global generator, which reset does not seed."""

    def step(self, action):
        observation, reward = super().step(action)
        self.position = int(np.random.randint(11))
        return self._observe(), reward


class SeededOnce(Line):
    """Seeds its generator once, at construction: reset(seed) does not restart it."""

    def __init__(self):
        super().__init__()
        self.rng = np.random.default_rng(0)

    def reset(self, seed=None):
        self.position = int(self.rng.integers(11))
        return self._observe()


class BadExpert(Line):
    def expert_action(self):
        return np.array(
            [float(self.position > 5), float(self.position < 5)]
        )  # away from the reward


class LaxActions(Line):
    def step(self, action):
        return super().step(np.asarray(action)[:2])


class FloatRender(Line):
    def render(self):
        return np.zeros((4, 4))


class ChangingState(Line):
    def state(self):
        return {"position": self.position, **({"extra": 1} if self.position > 7 else {})}


class ObjectState(Line):
    def state(self):
        return {"where": object()}


class Crash(Line):
    def step(self, action):
        self.count = getattr(self, "count", 0) + 1
        if self.count == 8:
            raise ZeroDivisionError("boom")
        return super().step(action)


class Slow(Line):
    def step(self, action):
        time.sleep(0.005)
        return super().step(action)


BROKEN = {
    "short": Short,
    "above": Above,
    "nan": NaN,
    "reward_nan": RewardNaN,
    "reward_big": RewardBig,
    "global_random": GlobalRandom,
    "seeded_once": SeededOnce,
    "bad_expert": BadExpert,
    "lax_actions": LaxActions,
    "float_render": FloatRender,
    "changing_state": ChangingState,
    "object_state": ObjectState,
    "crash": Crash,
}
