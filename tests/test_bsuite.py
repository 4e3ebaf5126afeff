"""The bsuite: worlds on bsuite's real environments: encodings, the action rule, rewards against
bsuite's own CSV log, episodes, seeds and bad ids (short runs, not bsuite's episode counts)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import worlds
from worlds import bsuite_adapter
from worlds.bsuite_adapter import BsuiteWorld

# One id of every experiment that runs offline (mnist needs the MNIST files), and longer chains.
IDS = [
    f"{name}/0"
    for name in (
        "bandit", "bandit_noise", "bandit_scale", "cartpole", "cartpole_noise", "cartpole_scale",
        "cartpole_swingup", "catch", "catch_noise", "catch_scale", "deep_sea",
        "deep_sea_stochastic", "discounting_chain", "memory_len", "memory_size", "mountain_car",
        "mountain_car_noise", "mountain_car_scale", "umbrella_distract", "umbrella_length",
    )
] + ["memory_len/2", "umbrella_length/4", "deep_sea/5"]  # fmt: skip


def random_actions(world, steps, seed=0):
    rng = np.random.default_rng(seed)
    choices = np.eye(world.n_actions + 1, world.n_actions)  # the last row presses nothing
    return choices[rng.integers(world.n_actions + 1, size=steps)]


@pytest.mark.parametrize("bsuite_id", IDS)
def test_a_short_run_of_each_experiment_stays_in_range_and_counts_episodes(bsuite_id):
    world = worlds.make(f"bsuite:{bsuite_id}", warmup=200)
    observation = world.reset(seed=3)
    assert observation.shape == (world.n_observations,)
    assert len(world.observation_names()) == world.n_observations
    longest = bsuite_adapter.max_episode_steps(bsuite_id)
    steps = min(3 * longest, 400)
    for action in random_actions(world, steps):
        observation, reward = world.step(action)
        assert observation.shape == (world.n_observations,)
        assert 0.0 <= observation.min() and observation.max() <= 1.0
        assert -1.0 <= reward <= 1.0
    assert world.env_steps == steps
    if longest <= 100:  # fixed-length episodes: every one of them ended
        assert world.episodes >= steps // longest
    assert world.episodes >= 1 or longest > 100


def test_the_same_seed_gives_the_same_run_and_another_seed_another():
    def run(seed):
        world = worlds.make("bsuite:catch/0")
        out = [world.reset(seed=seed)]
        for action in random_actions(world, 90):
            out.append(world.step(action)[0])
        return np.array(out)

    assert np.array_equal(run(1), run(1))
    assert not np.array_equal(run(1), run(2))  # bsuite leaves catch's seed to chance: ours draws it


def test_unit_elements_pass_as_they_are_and_levels_are_one_hot():
    catch = worlds.make("bsuite:catch/0")
    board = np.zeros((10, 5))
    board[0, 2] = board[9, 1] = 1.0
    assert np.array_equal(catch.encode(board), board.ravel())  # the spec's [0, 1] board as it is
    assert catch.n_observations == 50

    memory = worlds.make("bsuite:memory_len/0")  # (time left, query, one context bit)
    kinds = [k[0] for k in memory.kinds]
    assert kinds == ["range", "levels", "levels"]
    code = memory.encode(np.array([1.0, 0.0, -1.0]))
    names = memory.observation_names()
    assert code[names.index("element[2]=-1")] == 1.0
    assert code[names.index("element[2]=1")] == 0.0
    assert code[names.index("element[0].bin[6]")] == 1.0  # time left 1: the top bin of [0, 1]


def test_ranged_elements_saturate_and_warmup_ranges_come_from_random_play():
    world = worlds.make("bsuite:cartpole/0", warmup=500)
    assert [k[0] for k in world.kinds] == ["range", "warmup", "range", "range", "warmup", "range"]
    # The velocities' ranges are the warm-up's, widened; the others are bsuite's known ones.
    assert world.code.low[0] == -1.0 and world.code.high[3] == 1.0
    assert 0 < world.code.high[1] < 10 and world.code.low[4] < 0 < world.code.high[4]
    far = world.encode(np.array([50.0, -50.0, 5.0, -5.0, 1e3, 2.0]))
    bins = far.reshape(6, -1)
    assert np.array_equal(np.flatnonzero(bins[0]), [6]) and np.array_equal(
        np.flatnonzero(bins[1]), [0]
    )
    same = worlds.make("bsuite:cartpole/0", warmup=500)
    assert np.array_equal(same.code.low, world.code.low)  # the warm-up is seeded by warmup_seed


def test_the_largest_element_above_half_is_the_action_and_none_is_the_default():
    catch = worlds.make("bsuite:catch/0")
    assert catch.bsuite_action(np.array([0.2, 0.9, 0.7])) == 1
    assert catch.bsuite_action(np.array([0.6, 0.6, 0.0])) == 0  # a tie: the lowest index
    assert catch.bsuite_action(np.array([0.5, 0.1, 0.0])) == 0  # none above 0.5: action 0
    cartpole = worlds.make("bsuite:cartpole/0", warmup=10)
    assert cartpole.bsuite_action(np.zeros(3)) == 1  # cartpole's "stay"
    assert worlds.make("bsuite:catch/0", default_action=2).bsuite_action(np.zeros(3)) == 2
    with pytest.raises(ValueError, match="default_action"):
        worlds.make("bsuite:catch/0", default_action=3)


def test_the_agent_reward_is_scaled_while_the_csv_keeps_the_true_reward(tmp_path):
    world = worlds.make("bsuite:discounting_chain/0", results_dir=str(tmp_path))
    world.reset(seed=0)
    raw_total, scaled = 0.0, []
    for action in random_actions(world, 1000):  # ten 100-step episodes
        _, reward = world.step(action)
        raw_total += world.raw_reward
        scaled.append((reward, world.raw_reward))
    assert world.episodes == 10
    assert any(raw == 1.1 for _, raw in scaled) or any(raw == 1.0 for _, raw in scaled)
    assert all(abs(reward - raw / 1.1) < 1e-12 for reward, raw in scaled)
    with open(tmp_path / "bsuite_id_-_discounting_chain-0.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert int(rows[-1]["episode"]) == 10
    assert float(rows[-1]["total_return"]) == pytest.approx(raw_total)


def test_cartpole_pays_a_balanced_step_zero_and_the_fall_minus_one_as_gym_cartpole():
    world = worlds.make("bsuite:cartpole/0", warmup=10)
    assert (
        world.agent_reward(1.0, np.zeros(6)) == 0.0 and world.agent_reward(0.0, np.zeros(6)) == -1.0
    )
    scaled = worlds.make("bsuite:cartpole_scale/0", warmup=10)  # reward_scale 0.001
    assert scaled.agent_reward(0.001, np.zeros(6)) == 0.0
    assert scaled.agent_reward(0.0, np.zeros(6)) == pytest.approx(-0.001)


def test_mountain_car_pays_the_goal_and_not_the_cost_in_the_settings_unit():
    world = worlds.make("bsuite:mountain_car/0")
    assert world.agent_reward(-1.0, np.array([0.1, 0.0, 0.5])) == 0.0
    assert world.agent_reward(-1.0, np.array([0.52, 0.01, 0.5])) == 1.0
    scaled = worlds.make("bsuite:mountain_car_scale/0")  # reward_scale 0.001
    assert scaled.agent_reward(-0.001, np.array([0.52, 0.01, 0.5])) == pytest.approx(0.001)
    world.reset(seed=0)
    rewards = [world.step(a)[1] for a in random_actions(world, 300)]
    assert set(rewards) == {0.0}  # random play does not reach the goal: no signal, no cost


@pytest.mark.slow
def test_after_bsuites_episodes_the_world_idles_without_touching_the_task(tmp_path):
    world = worlds.make("bsuite:bandit/0", results_dir=str(tmp_path))
    world.reset(seed=0)
    for action in random_actions(world, world.bsuite_num_episodes + 5):
        world.step(action)
    assert world.finished and world.episodes == world.bsuite_num_episodes == 10_000
    assert world.env_steps == 10_000 and world.idle_steps == 5


@pytest.mark.parametrize(
    "name, message",
    [
        ("bsuite:deep_sea/99", "deep_sea has indices 0..20"),
        ("bsuite:nope/0", "the experiments are bandit,"),
        ("bsuite:catch", "expected 'experiment/index'"),
    ],
)
def test_a_bad_id_is_one_line_naming_the_valid_form(name, message):
    with pytest.raises(ValueError, match="expected 'experiment/index'") as error:
        worlds.make(name)
    assert message in str(error.value) and "\n" not in str(error.value)


def test_bsuite_worlds_are_listed_with_the_other_prefixes():
    assert "bsuite:<name>" in worlds.available()
    assert isinstance(worlds.make("bsuite:umbrella_length/0"), BsuiteWorld)
