"""The reach world: real MuJoCo physics, rendering offscreen."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

import worlds
from helpers import random_one_hot_actions, rollout
from worlds.reach import Reach


@pytest.fixture
def reach():
    world = worlds.make("reach")
    yield world
    world.close()


def test_shapes_and_ranges(reach):
    assert isinstance(reach, Reach)
    assert reach.n_observations == 5 * 7 and reach.n_actions == 8
    assert reach.timestep == pytest.approx(0.05)
    observations, rewards = rollout(reach, random_one_hot_actions(reach.n_actions, 200, 0), seed=3)
    assert observations.shape == (201, reach.n_observations)
    assert observations.min() >= 0.0 and observations.max() <= 1.0
    assert rewards.min() >= -1.0 and rewards.max() <= 1.0
    # Several overlapping bins of each quantity are active, but never more than two per quantity.
    per_quantity = (observations.reshape(201, 5, 7) > 0).sum(axis=2)
    assert per_quantity.min() >= 1 and per_quantity.max() <= 2


def test_same_seed_same_run_and_different_seed_different_run(reach):
    actions = random_one_hot_actions(reach.n_actions, 150, 1)
    first = rollout(reach, actions, seed=7)
    second = rollout(reach, actions, seed=7)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    other = rollout(reach, actions, seed=8)
    assert not np.array_equal(first[0], other[0])


def test_expert_beats_random(reach):
    reach.reset(seed=0)
    expert = [reach.step(reach.expert_action())[1] for _ in range(400)]
    _, random = rollout(reach, random_one_hot_actions(reach.n_actions, 400, 2), seed=0)
    assert np.mean(expert) > 0.6
    assert np.mean(expert) > np.mean(random) + 0.4


def test_observation_decodes_to_the_true_state(reach):
    reach.reset(seed=5)
    for _ in range(20):
        observation, _ = reach.step(reach.expert_action())
    codes = observation.reshape(5, reach.bins)
    fractions = reach.code.decode(codes)
    low, high = reach.physics.ranges.T
    np.testing.assert_allclose(
        low + fractions[:2] * (high - low), reach.physics.joint_angles(), atol=1e-9
    )
    offset = reach.physics.finger_to_target()
    distance = np.hypot(*offset)
    np.testing.assert_allclose(fractions[2:4] * 2 - 1, offset / distance, atol=1e-9)
    assert fractions[4] ** 2 * reach.max_distance == pytest.approx(distance)


def test_inverse_kinematics_puts_the_fingertip_on_the_point(reach):
    physics = reach.physics
    rng = np.random.default_rng(0)
    for _ in range(20):
        radius, angle = rng.uniform(0.05, 0.22), rng.uniform(-math.pi, math.pi)
        point = radius * np.array([math.cos(angle), math.sin(angle)])
        for sign in (1.0, -1.0):
            physics.reset(physics.inverse_kinematics(point, sign))
            np.testing.assert_allclose(physics.fingertip(), point, atol=1e-9)


def test_reward_is_one_on_target_and_shaped_outside(reach):
    reach.reset(seed=0)
    no_action = np.zeros(reach.n_actions)
    reach.physics.set_target(reach.physics.fingertip())
    assert reach.step(no_action)[1] == pytest.approx(1.0)
    fingertip = reach.physics.fingertip()
    reach.physics.set_target(fingertip * (1 - 0.15 / np.linalg.norm(fingertip)))
    reward = reach.step(no_action)[1]
    distance = reach.distance()
    assert 0.1 < distance < 0.2
    assert reward == pytest.approx(0.5 * (1 - (distance - 0.04) / 0.24))


def test_effort_costs_the_size_of_the_step():
    with worlds.make("reach", shaping=0.0, effort=0.8, magnitudes=(0.05, 0.2)) as world:
        world.reset(seed=0)
        world.physics.set_target(-world.physics.fingertip())
        small, large = np.eye(world.n_actions)[0], np.eye(world.n_actions)[3]
        assert world.step(np.zeros(world.n_actions))[1] == 0.0
        assert world.step(small)[1] == pytest.approx(-0.8 * 0.05 / 0.2)
        assert world.step(large)[1] == pytest.approx(-0.8)
        assert (
            world.step(small + large + np.eye(world.n_actions)[5])[1] == -1.0
        )  # clipped to [-1, 1]


def test_target_moves_on_schedule():
    with worlds.make("reach", target_period=10) as world:
        world.reset(seed=1)
        targets = [world.physics.target()]
        for _ in range(20):
            world.step(np.zeros(world.n_actions))
            targets.append(world.physics.target())
        changes = [i for i in range(1, 21) if not np.array_equal(targets[i], targets[i - 1])]
        assert changes == [10, 20]
    with worlds.make("reach", target_period=0) as world:
        world.reset(seed=1)
        start = world.physics.target()
        for _ in range(30):
            world.step(np.zeros(world.n_actions))
        np.testing.assert_array_equal(world.physics.target(), start)


@pytest.mark.slow
def test_render_and_state(reach):
    reach.reset(seed=2)
    frame = reach.render()
    assert frame.shape == (200, 200, 3) and frame.dtype == np.uint8 and frame.std() > 5
    for _ in range(10):
        reach.step(np.eye(reach.n_actions)[1])
    assert np.abs(reach.render().astype(int) - frame).sum() > 0
    state = reach.state()
    assert set(state) >= {"joint_angles", "fingertip", "target", "distance"}
    assert state["distance"] == pytest.approx(
        np.hypot(*(np.subtract(state["target"], state["fingertip"]))), abs=1e-4
    )


def test_target_size_option_changes_the_model():
    with worlds.make("reach", target_size=0.02, bins=5, magnitudes=(0.1,)) as world:
        model = world.physics.model
        assert (
            model.geom_size[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "target"), 0] == 0.02
        )
        assert world.n_observations == 25 and world.n_actions == 4


@pytest.mark.parametrize(
    "options, message",
    [
        ({"target_size": 0.5}, "target_size"),
        ({"bins": 2}, r"bins.*\[3, 25\]"),
        ({"target_period": 2.5}, "target_period"),
        ({"magnitudes": ()}, "magnitudes"),
        ({"magnitudes": (0.1, 5.0)}, r"magnitudes\[1\].*\[0.001, 1.0\]"),
        ({"effort": -0.1}, "effort"),
        ({"colour": "red"}, "no option 'colour'"),
    ],
)
def test_bad_options_are_rejected_with_the_allowed_range(options, message):
    with pytest.raises(ValueError, match=message):
        worlds.make("reach", **options)


def test_bad_action_shape_is_rejected(reach):
    reach.reset(seed=0)
    with pytest.raises(
        ValueError, match=r"action for world 'reach': expected a vector of length 8"
    ):
        reach.step(np.zeros(3))
