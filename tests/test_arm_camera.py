"""The arm_camera world: real MuJoCo physics and a real offscreen camera every step."""

from __future__ import annotations

import math

import numpy as np
import pytest

import worlds
from helpers import random_one_hot_actions, rollout
from worlds.arm_camera import ArmCamera
from worlds.encoders import pixelize


@pytest.fixture(scope="module")
def arm():
    world = worlds.make("arm_camera")
    yield world
    world.close()


@pytest.mark.slow
def test_shapes_and_ranges(arm):
    assert isinstance(arm, ArmCamera)
    assert arm.n_observations == 2 * 25 + 2 * 7 and arm.n_actions == 8
    observations, rewards = rollout(arm, random_one_hot_actions(arm.n_actions, 100, 0), seed=1)
    assert observations.shape == (101, arm.n_observations)
    assert observations.min() >= 0.0 and observations.max() <= 1.0
    assert rewards.min() >= -1.0 and rewards.max() <= 1.0
    view = arm.pixel_view()
    assert view.shape == (5, 5) and view.min() >= 0.0 and view.max() <= 1.0
    # The observation is the view, its complement, then the joint codes.
    np.testing.assert_allclose(observations[-1, :25], view.ravel())
    np.testing.assert_allclose(observations[-1, 25:50], 1.0 - view.ravel())
    low, high = arm.physics.ranges.T
    decoded = arm.code.decode(observations[-1, 50:].reshape(2, 7))
    np.testing.assert_allclose(low + decoded * (high - low), arm.physics.joint_angles(), atol=1e-9)


@pytest.mark.slow
def test_same_seed_same_run(arm):
    actions = random_one_hot_actions(arm.n_actions, 60, 3)
    first, second = rollout(arm, actions, seed=4), rollout(arm, actions, seed=4)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    assert not np.array_equal(first[0], rollout(arm, actions, seed=5)[0])


@pytest.mark.slow
def test_expert_centres_the_patch_and_beats_random(arm):
    arm.reset(seed=0)
    expert = [arm.step(arm.expert_action())[1] for _ in range(60)]
    # Centred: the black patch fills the middle superpixel, the wall around it is light.
    view = arm.pixel_view()
    assert abs(arm.patch_angle()) < math.radians(3)
    assert view[2, 2] < 0.15 and view[2, 0] > 0.5 and view[2, 4] > 0.5
    assert expert[-1] == pytest.approx(1.0)
    _, random = rollout(arm, random_one_hot_actions(arm.n_actions, 60, 1), seed=0)
    assert np.mean(expert) > np.mean(random) + 0.3


def test_view_follows_the_patch(arm):
    arm.reset(seed=0)
    for _ in range(40):
        arm.step(arm.expert_action())
    # Turn the elbow left: the patch moves to the right of the view, and the angle says so.
    for _ in range(4):
        arm.step(np.eye(arm.n_actions)[5])  # +0.2 rad on the elbow
    view = arm.pixel_view()
    assert arm.patch_angle() < -math.radians(20)
    assert view[2, 4] < view[2, 0]
    assert arm.step(np.zeros(arm.n_actions))[1] < 1.0


def test_pixel_view_is_the_eye_frame_pixelized(arm):
    arm.reset(seed=2)
    np.testing.assert_array_equal(arm.pixel_view(), pixelize(arm._eye.camera.frame(), 5))


def test_render_and_state(arm):
    arm.reset(seed=2)
    frame = arm.render()
    assert frame.shape == (200, 200, 3) and frame.dtype == np.uint8 and frame.std() > 5
    state = arm.state()
    assert set(state) >= {"joint_angles", "fingertip", "target", "patch_angle"}
    assert state["target"][0] == pytest.approx(0.595)


def test_options():
    with worlds.make("arm_camera", pixels=4, view_size=16, bins=5, patch_size=0.1) as world:
        world.reset(seed=0)
        assert world.n_observations == 2 * 16 + 2 * 5
        assert world.pixel_view().shape == (4, 4)


@pytest.mark.parametrize(
    "options, message",
    [
        ({"pixels": 1}, r"pixels.*\[2, 16\]"),
        ({"pixels": 8, "view_size": 6}, r"view_size.*\[8, 128\]"),
        ({"tolerance": 45}, r"tolerance.*\[0.5, 30.0\]"),
        ({"patch_size": 0}, "patch_size"),
        ({"render_size": 4000}, "render_size"),
    ],
)
def test_bad_options_are_rejected_with_the_allowed_range(options, message):
    with pytest.raises(ValueError, match=message):
        worlds.make("arm_camera", **options)
