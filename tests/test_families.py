"""The families of worlds (worlds.families) and their benchmark (scripts/bench_families.py)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

import worlds
from becca.baselines import RandomAgent
from worlds.families import FAMILIES

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # scripts/ is not installed
from scripts import bench_families

NAMES = list(FAMILIES)


def rollout(world, seed: int, steps: int, expert: bool) -> tuple[np.ndarray, np.ndarray]:
    """(observations, rewards) of ``steps`` steps from ``reset(seed)``, by the expert or by random actions."""
    observation, reward = world.reset(seed), 0.0
    agent = RandomAgent(world.n_actions, seed=seed)
    observations, rewards = [observation], []
    for _ in range(steps):
        action = world.expert_action() if expert else agent.step(observation, reward)
        observation, reward = world.step(action)
        observations.append(observation)
        rewards.append(reward)
    return np.array(observations), np.array(rewards)


@pytest.mark.parametrize("name", NAMES)
def test_a_family_passes_the_world_checker(name):
    report = worlds.check(f"family:{name}", options={"variant": 3}, steps=200)
    assert report.ok, report.format()


@pytest.mark.parametrize("name", NAMES)
def test_a_variant_is_the_same_world_given_its_seed_and_variants_differ(name):
    first, again = (worlds.make(f"family:{name}", variant=7) for _ in range(2))
    assert first.options == again.options and first.options["variant"] == 7
    a, b = rollout(first, 5, 300, expert=False), rollout(again, 5, 300, expert=False)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    other_seed = rollout(first, 6, 300, expert=False)
    assert not np.array_equal(a[0], other_seed[0])
    drawn = [worlds.make(f"family:{name}", variant=v).options for v in range(12)]
    for key in FAMILIES[name].ranges:
        assert len({d[key] for d in drawn}) > 1, f"{key} is the same in 12 variants"


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("variant", range(4))
def test_observations_lie_in_the_unit_interval_with_the_stated_shape(name, variant):
    world = worlds.make(f"family:{name}", variant=variant)
    observations, rewards = rollout(world, variant, 500, expert=False)
    assert observations.shape == (501, world.n_observations)
    assert observations.min() >= 0.0 and observations.max() <= 1.0
    assert np.all(np.abs(rewards) <= 1.0)


@pytest.mark.slow
@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_the_expert_beats_random_actions_by_a_margin_in_every_variant(name):
    for variant in range(8):
        world = worlds.make(f"family:{name}", variant=variant)
        expert = rollout(world, 1, 2000, expert=True)[1].mean()
        chance = rollout(world, 1, 2000, expert=False)[1].mean()
        assert expert - chance > 0.02, (variant, world.options, expert, chance)


def test_the_parameters_are_drawn_in_their_ranges_and_a_given_one_keeps_the_others():
    for name, cls in FAMILIES.items():
        for variant in range(20):
            options = worlds.make(f"family:{name}", variant=variant).options
            for key, (low, high, integer) in cls.ranges.items():
                assert low <= options[key] <= high
                assert isinstance(options[key], int) == integer
    drawn = worlds.make("family:memory", variant=4).options
    fixed = worlds.make("family:memory", variant=4, delay=10).options
    assert fixed["delay"] == 10 and fixed["n_options"] == drawn["n_options"]


def test_what_each_parameter_sets():
    joint = worlds.make("family:joint", variant=0, n_cues=3, n_distractors=5, complements=1)
    assert joint.n_observations == 3 * 2 + 5
    memory = worlds.make("family:memory", variant=0, delay=4, n_options=3)
    observations, rewards = rollout(memory, 0, 40, expert=True)
    assert np.array_equal(
        np.flatnonzero(rewards), np.arange(4, 40, 5)
    )  # a choice every delay + 1 steps
    assert np.all(rewards[rewards != 0] == 1.0)
    # Without memory the best is to guess: always option 0 earns 0 a choice on average.
    memory.reset(1)
    guesses = [memory.step(np.eye(3)[0])[1] for _ in range(6000)][4::5]
    assert set(guesses) == {1.0, -0.5} and abs(np.mean(guesses)) < 0.05
    assert np.all(observations[4::5, 4] == 1.0)  # the choose sensor, on the choice steps only
    assert observations[:, 4].sum() == len(range(4, 41, 5))
    deep = worlds.make("family:deep", variant=0, length=12, move_cost=0.01)
    rewards = rollout(deep, 0, 24, expert=True)[1]
    assert rewards.sum() == pytest.approx(2 * (1 - 11 * 0.01))
    assert worlds.make("family:continuous", variant=0, dimension=3).n_observations == 3
    distracted = worlds.make("family:distractors", variant=0, n_distractors=40, task=1)
    assert distracted.n_observations == 9 + 40
    for noise in (0.05, 0.3):
        noisy = worlds.make("family:noise", variant=0, noise=noise, n_cells=6)
        off_cell = []
        observation = noisy.reset(0)
        for _ in range(2000):
            off_cell.append(np.delete(observation, noisy.cell))
            observation, _ = noisy.step(np.zeros(noisy.n_actions))
        # Off the cell a sensor reads max(0, N(0, noise)), of mean noise / sqrt(2 pi).
        assert np.mean(off_cell) == pytest.approx(noise / np.sqrt(2 * np.pi), rel=0.1)


def test_the_delayed_reward_comes_delay_steps_after_the_move():
    world = worlds.make("family:delayed", variant=2, delay=4, jump_fraction=0.05)
    rewards = rollout(world, 0, 200, expert=True)[1]
    assert np.all(rewards[:4] == 0.0) and rewards[4:].max() == 1.0


@pytest.mark.parametrize(
    "name, options, message",
    [
        ("family:memory", {"delay": 11}, "family:memory option 'delay': got 11"),
        ("family:joint", {"n_cues": 2.5}, "expected a whole number"),
        ("family:deep", {"size": 3}, "has no option 'size'; its options are: variant, length"),
        ("family:deep", {"variant": -1}, "family:deep option 'variant'"),
        ("family:nothing", {}, "unknown family 'nothing'; families: joint, delayed"),
    ],
)
def test_bad_options_are_refused_with_a_clear_message(name, options, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        worlds.make(name, **options)


def test_the_seeds_are_read_as_ranges_and_lists():
    assert bench_families.parse_seeds(["100-103", "7"]) == [100, 101, 102, 103, 7]
    assert bench_families.seed_text([100, 101, 102, 103]) == "100-103"
    for bad in (["a"], ["5-2"], ["1", "1"]):
        with pytest.raises(ValueError, match="--seeds"):
            bench_families.parse_seeds(bad)


@pytest.mark.slow
@pytest.mark.slow
def test_the_benchmark_scores_each_class_and_says_which_seeds_it_used(tmp_path, capsys):
    out, doc = tmp_path / "cells.json", tmp_path / "benchmarks.md"
    argv = ["--seeds", "3", "4", "--steps", "300", "--jobs", "1", "--classes", "joint", "deep"]
    assert bench_families.main([*argv, "--out", str(out), "--doc", str(doc)]) == 0
    saved = json.loads(out.read_text())
    assert saved["meta"]["seeds"] == [3, 4]
    cells = saved["cells"]
    assert len(cells) == 2 * 2 * len(bench_families.AGENTS)
    assert {c["world"] for c in cells} == {"family:joint", "family:deep"}
    text = doc.read_text()
    assert "<!-- BEGIN families -->" in text and "seed **3, 4**" in text
    assert "| joint | becca | 2 |" in text and "| deep | qlearning | 2 |" in text
    scores = bench_families.scores(cells)
    for score, cell in zip(scores, cells):
        if cell["agent"] == "expert":
            assert score == pytest.approx(1.0)
        if cell["agent"] == "random":
            assert score == pytest.approx(0.0)
    rows = {(r["class"], r["agent"]): r for r in bench_families.summary(cells)}
    becca = [
        s for s, c in zip(scores, cells) if c["world"] == "family:joint" and c["agent"] == "becca"
    ]
    assert rows[("joint", "becca")]["median"] == pytest.approx(np.median(becca))
    capsys.readouterr()
    assert bench_families.main(["--from-json", "--out", str(out)]) == 0
    assert "| joint | becca | 2 |" in capsys.readouterr().out
