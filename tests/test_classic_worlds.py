"""The classic numpy worlds: interface, determinism, rules, experts and errors."""

from __future__ import annotations

import numpy as np
import pytest

import becca
import worlds
from becca.baselines import ExpertAgent, RandomAgent
from helpers import rollout

# name -> (n_observations, n_actions, approximate best mean reward with the default options)
CLASSIC = {
    "grid_1D": (9, 8, 0.898),
    "grid_1D_ms": (9, 2, 0.78),
    "grid_1D_noise": (13, 2, 0.867),
    "grid_1D_delay": (9, 8, 0.898),
    "grid_2D": (25, 8, 0.89),
    "grid_2D_dc": (10, 8, 0.89),
    "fruit": (4, 2, 1.0),
    "image_1D": (50, 8, 0.925),
}


def one_hot(index: int, n: int) -> np.ndarray:
    action = np.zeros(n)
    action[index] = 1.0
    return action


# Every world ----------------------------------------------------------------------------------


def test_all_classic_worlds_are_registered():
    assert set(CLASSIC) <= set(worlds.available())


@pytest.mark.parametrize("name", CLASSIC)
def test_shapes_and_ranges_under_random_actions(name):
    n_observations, n_actions, _ = CLASSIC[name]
    world = worlds.make(name)
    assert (world.n_observations, world.n_actions, world.name) == (n_observations, n_actions, name)
    assert world.has_expert
    rng = np.random.default_rng(0)
    observation = world.reset(seed=0)
    assert observation.shape == (n_observations,)
    for _ in range(300):
        observation, reward = world.step(rng.random(n_actions))
        assert observation.shape == (n_observations,)
        assert observation.min() >= 0.0 and observation.max() <= 1.0
        assert -1.0 <= reward <= 1.0
        expert = world.expert_action()
        assert expert.shape == (n_actions,) and expert.min() >= 0.0 and expert.max() <= 1.0
    state = world.state()
    assert isinstance(state, dict) and state


@pytest.mark.parametrize("name", CLASSIC)
def test_same_seed_same_actions_give_the_same_run(name):
    actions = np.random.default_rng(5).random((200, CLASSIC[name][1]))

    def trajectory(seed):
        return rollout(worlds.make(name), actions, seed)

    first, second, other = trajectory(11), trajectory(11), trajectory(12)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    assert not (np.array_equal(first[0], other[0]) and np.array_equal(first[1], other[1]))


@pytest.mark.slow
@pytest.mark.parametrize("name", CLASSIC)
def test_expert_beats_random_and_is_near_the_best(name):
    best = CLASSIC[name][2]
    world = worlds.make(name)
    expert = becca.run(ExpertAgent(world), world, 2000, seed=3)
    world = worlds.make(name)
    random = becca.run(RandomAgent(world.n_actions, seed=3), world, 2000, seed=3)
    assert expert.mean_reward > random.mean_reward + 0.5
    assert expert.mean_reward > best - 0.05


@pytest.mark.parametrize("name", CLASSIC)
def test_bad_actions_are_rejected(name):
    world = worlds.make(name)
    world.reset(seed=0)
    n = world.n_actions
    with pytest.raises(ValueError, match=f"length {n}"):
        world.step(np.zeros(n + 1))
    bad = np.zeros(n)
    bad[0] = np.nan
    with pytest.raises(ValueError, match="element 0"):
        world.step(bad)
    bad[0] = 1.5
    with pytest.raises(ValueError, match="outside the expected range"):
        world.step(bad)


@pytest.mark.parametrize(
    "name, option, value, allowed",
    [
        ("grid_1D", "jump_fraction", 1.5, "[0.0, 1.0]"),
        ("grid_1D_ms", "energy_cost", -0.1, "[0.0, 1.0]"),
        ("grid_1D_delay", "delay", -1, "[0, 100]"),
        ("grid_1D_delay", "delay", 1.5, "whole number in [0, 100]"),
        ("grid_1D_noise", "n_distractors", 2000, "[0, 1000]"),
        ("grid_2D", "energy_cost", 2.0, "[0.0, 1.0]"),
        ("grid_2D_dc", "jump_fraction", float("nan"), "[0.0, 1.0]"),
        ("fruit", "wrong_penalty", 2.0, "[0.0, 1.0]"),
        ("fruit", "idle_penalty", "high", "[0.0, 1.0]"),
        ("image_1D", "n_pixels", 0, "[1, 50]"),
        ("image_1D", "bar_width", 0.9, "[0.01, 0.5]"),
        ("image_1D", "height", 5, "[10, 2000]"),
        ("image_1D", "step_noise", 0.6, "[0.0, 0.5]"),
        ("image_1D", "reward_width", 0.0, "[0.01, 0.5]"),
    ],
)
def test_bad_options_name_the_option_and_the_allowed_range(name, option, value, allowed):
    with pytest.raises(ValueError) as error:
        worlds.make(name, **{option: value})
    message = str(error.value)
    assert name in message and repr(option) in message and allowed in message


def test_unknown_option_lists_the_options():
    with pytest.raises(
        ValueError, match="its options are: energy_cost, jump_fraction, delay, n_distractors"
    ):
        worlds.make("grid_1D", jump=0.2)


# Grid rules -----------------------------------------------------------------------------------


def still_grid(name, **options):
    """A grid world without jumps, reset, ready for its position to be set by hand."""
    world = worlds.make(name, jump_fraction=0.0, **options)
    world.reset(seed=0)
    return world


def test_grid_1D_cell_values_energy_cost_and_wrap():
    world = still_grid("grid_1D")
    values = []
    for cell in range(9):
        world.position = np.array([cell])
        observation, reward = world.step(np.zeros(8))
        np.testing.assert_array_equal(observation, one_hot(cell, 9))
        values.append(reward)
    assert values == [0, 0, 0, 1, 0, 0, 0, 0, -1]
    world.position = np.array([0])
    _, reward = world.step(one_hot(2, 8))  # +3 cells
    assert world.state()["position"] == [3] and reward == pytest.approx(1 - 0.03)
    world.position = np.array([7])
    _, reward = world.step(one_hot(1, 8))  # +2 cells wraps 7 -> 0
    assert world.state()["position"] == [0] and reward == pytest.approx(-0.02)
    world.position = np.array([3])
    world.step(one_hot(0, 8) + one_hot(4, 8))  # +1 and -1 cancel but both cost
    assert world.state()["position"] == [3]


def test_grid_actions_above_one_half_are_issued():
    world = still_grid("grid_1D")
    world.position = np.array([1])
    _, reward = world.step(0.4 * one_hot(0, 8))
    assert world.state()["position"] == [1] and reward == 0.0
    world.step(0.6 * one_hot(0, 8))
    assert world.state()["position"] == [2]


def test_grid_jumps_move_the_point_only_when_enabled():
    world = still_grid("grid_1D")
    start = world.state()["position"]
    for _ in range(100):
        world.step(np.zeros(8))
    assert world.state()["position"] == start
    world = worlds.make("grid_1D", jump_fraction=1.0)
    world.reset(seed=0)
    positions = {world.step(np.zeros(8))[0].argmax() for _ in range(200)}
    assert positions == set(range(9))


def test_grid_1D_ms_expert_walks_the_short_way_around_the_punished_cell():
    world = still_grid("grid_1D_ms")
    for start in range(9):
        world.position = np.array([start])
        visited = [start]
        for _ in range(4):
            world.step(world.expert_action())
            visited.append(int(world.position[0]))
        assert visited[-1] == 3, (start, visited)
        assert 8 not in visited[1:], (start, visited)


def test_delay_shifts_the_rewards_by_its_steps():
    actions = np.random.default_rng(2).random((100, 8))

    def rewards(**options):
        world = worlds.make("grid_1D", **options)
        world.reset(seed=4)
        return np.array([world.step(action)[1] for action in actions])

    prompt = rewards()
    np.testing.assert_array_equal(rewards(delay=1), np.concatenate([[0.0], prompt[:-1]]))
    np.testing.assert_array_equal(rewards(delay=3), np.concatenate([[0.0] * 3, prompt[:-3]]))
    delayed = worlds.make("grid_1D_delay")
    delayed.reset(seed=4)
    np.testing.assert_array_equal([delayed.step(a)[1] for a in actions], rewards(delay=1))


def test_grid_1D_noise_has_one_hot_real_sensors_and_coin_flip_distractors():
    world = worlds.make("grid_1D_noise")
    observations = np.array(
        [world.reset(seed=1)] + [world.step(np.zeros(2))[0] for _ in range(400)]
    )
    real, noise = observations[:, :3], observations[:, 3:]
    np.testing.assert_array_equal(real.sum(axis=1), 1.0)
    assert set(np.unique(noise)) == {0.0, 1.0}
    assert np.all(np.abs(noise.mean(axis=0) - 0.5) < 0.1)
    world.position = np.array([1])
    world.jump_fraction = 0.0
    assert world.step(np.zeros(2))[1] == 1.0
    assert world.step(one_hot(0, 2))[1] == pytest.approx(-1.0)  # -1 - 0.01 clipped to -1


def test_grid_2D_wraps_on_a_torus_and_moves_both_axes_at_once():
    world = still_grid("grid_2D")
    world.position = np.array([4, 4])
    world.step(one_hot(1, 8))  # +2 on axis 0
    assert world.state()["position"] == [1, 4]
    # StepActions order per axis is [+1, +2, -1, -2]: index 2 is -1 on axis 0, index 6 is -1 on axis 1.
    world.step(one_hot(2, 8) + one_hot(6, 8))
    assert world.state()["position"] == [0, 3]
    world.position = np.array([0, 0])
    _, reward = world.step(one_hot(0, 8) + one_hot(4, 8))  # +1 on both axes: (1, 1) is rewarded
    assert world.state()["position"] == [1, 1] and reward == pytest.approx(1 - 0.1)
    assert [world.values.reshape(5, 5)[cell] for cell in [(1, 1), (3, 3), (1, 3), (3, 1)]] == [
        1,
        1,
        -1,
        -1,
    ]


def test_grid_2D_dc_senses_row_and_column_separately():
    cell_world, axes_world = still_grid("grid_2D"), still_grid("grid_2D_dc")
    for position in [(0, 0), (2, 4), (3, 1)]:
        cell_world.position = axes_world.position = np.array(position)
        cell_observation, cell_reward = cell_world.step(np.zeros(8))
        axes_observation, axes_reward = axes_world.step(np.zeros(8))
        np.testing.assert_array_equal(cell_observation, one_hot(5 * position[0] + position[1], 25))
        np.testing.assert_array_equal(
            axes_observation, np.concatenate([one_hot(position[0], 5), one_hot(position[1], 5)])
        )
        assert cell_reward == axes_reward


def test_grid_render_marks_the_point():
    world = still_grid("grid_2D")
    world.position = np.array([2, 0])
    frame = world.render()
    assert frame.shape == (80, 80, 3) and frame.dtype == np.uint8
    assert (frame[2 * 16 + 8, 8] == 255).all() and not (frame[8, 8] == 255).all()


# Fruit rules ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "large, yellow", [(True, True), (True, False), (False, True), (False, False)]
)
def test_fruit_rewards(large, yellow):
    world = worlds.make("fruit")
    world.reset(seed=0)
    edible = large == yellow
    outcomes = {}
    for label, action in [("eat", [1, 0]), ("discard", [0, 1]), ("idle", [0, 0]), ("both", [1, 1])]:
        world.large, world.yellow = large, yellow
        before = world._observe()
        np.testing.assert_array_equal(before, [large, not large, yellow, not yellow])
        observation, reward = world.step(np.array(action, dtype=float))
        outcomes[label] = reward
        if label == "idle":
            np.testing.assert_array_equal(observation, before)
    assert outcomes["eat"] == (1.0 if edible else -0.9)
    assert outcomes["discard"] == (-0.9 if edible else 1.0)
    assert outcomes["idle"] == -0.1 and outcomes["both"] == -0.9


def test_fruit_draws_all_four_fruits():
    world = worlds.make("fruit")
    world.reset(seed=0)
    seen = {tuple(world.step(np.array([1.0, 0.0]))[0]) for _ in range(100)}
    assert seen == {(1, 0, 1, 0), (1, 0, 0, 1), (0, 1, 1, 0), (0, 1, 0, 1)}


# image_1D rules -------------------------------------------------------------------------------


def still_mural(**options):
    world = worlds.make("image_1D", jump_fraction=0.0, step_noise=0.0, **options)
    world.reset(seed=0)
    return world


def pixels(observation):
    return observation[:25].reshape(5, 5)


def test_image_1D_view_shows_the_bar_where_the_gaze_is():
    world = still_mural()
    world.gaze = world.centre
    observation, reward = world.step(np.zeros(8))
    np.testing.assert_allclose(observation[25:], 1 - observation[:25])
    centred = pixels(observation)
    assert reward == 1.0 and world.state()["in_zone"]
    assert np.all(centred[:, 2] == 0.0) and np.all(centred[:, [0, 4]] == 1.0)
    np.testing.assert_allclose(centred, centred[:, ::-1])  # symmetric about the centre
    world.gaze = world.gaze_range[
        0
    ]  # view [0, 100): bar [80, 120) fills its last superpixel column
    observation, reward = world.step(np.zeros(8))
    left = pixels(observation)
    assert reward == 0.0 and np.all(left[:, 4] == 0.0) and np.all(left[:, :4] == 1.0)


def test_image_1D_step_sizes_cost_and_clamping():
    world = still_mural()
    half_width = world.width / 2
    for index, fraction in enumerate(
        [1 / 2, 1 / 4, 1 / 8, 1 / 16, -1 / 2, -1 / 4, -1 / 8, -1 / 16]
    ):
        world.gaze = world.centre
        _, reward = world.step(one_hot(index, 8))
        assert world.gaze == pytest.approx(world.centre + fraction * half_width)
        in_zone = abs(fraction) * half_width <= world.reward_half_width
        assert reward == pytest.approx(float(in_zone) - 0.1 * abs(fraction))
    world.gaze = world.gaze_range[1]
    world.step(one_hot(0, 8))
    assert world.gaze == world.gaze_range[1]
    world.gaze = world.centre
    world.step(
        0.5 * one_hot(0, 8) + one_hot(3, 8)
    )  # weighted sum: 0.5 * 1/2 + 1/16 of the half-width
    assert world.gaze == pytest.approx(world.centre + (0.25 + 1 / 16) * half_width)


def test_image_1D_step_noise_stays_within_ten_percent():
    world = worlds.make("image_1D", jump_fraction=0.0)
    world.reset(seed=0)
    shifts = []
    for _ in range(200):
        world.gaze = world.gaze_range[0]
        world.step(one_hot(1, 8))  # nominal +1/4 of the half-width = 25 px
        shifts.append(world.gaze - world.gaze_range[0])
    shifts = np.array(shifts)
    assert shifts.min() >= 22.5 and shifts.max() <= 27.5 and shifts.std() > 1.0


def test_image_1D_render_outlines_the_view():
    world = still_mural()
    world.gaze = world.gaze_range[0]
    frame = world.render()
    assert frame.shape == (100, 200, 3) and frame.dtype == np.uint8
    assert tuple(frame[50, 0]) == (220, 30, 30) and tuple(frame[50, 150]) == (255, 255, 255)
