"""The tracking world (the guide's worked example): real MuJoCo physics and offscreen rendering."""

from __future__ import annotations

import math

import numpy as np
import pytest

import worlds
from worlds.tracking import AREA, Tracking


@pytest.fixture(scope="module")
def tracking():
    world = worlds.make("tracking")
    yield world
    world.close()


def look_at_disc(world: Tracking) -> np.ndarray:
    """Point the head at the disc, still, and return the observation (through the physics, not an action)."""
    import mujoco

    world.data.qpos[:2] = world.aim()
    world.data.ctrl[:2] = world.aim()
    world.data.qvel[:] = 0
    mujoco.mj_forward(world.model, world.data)
    return world._observe()


@pytest.mark.slow
def test_registered_and_keeps_the_rules(tracking):
    assert isinstance(tracking, Tracking) and "tracking" in worlds.available()
    assert (tracking.n_observations, tracking.n_actions) == (
        50,
        8,
    ) and tracking.timestep == pytest.approx(0.05)
    report = worlds.check(
        "tracking", steps=60, bar_ms=1000.0
    )  # the bar is the checker's business, not a test's
    assert report.ok, report.format()


def test_the_disc_is_seen_in_the_middle_when_the_head_points_at_it(tracking):
    tracking.reset(seed=3)
    observation = look_at_disc(tracking)
    view = tracking.pixel_view()
    assert tracking.target_angle() < 1e-3
    assert view[2, 2] < 0.8 and view[0].min() > 0.99 and view[:, 0].min() > 0.99, view.round(2)
    np.testing.assert_allclose(observation, np.concatenate([view.ravel(), 1 - view.ravel()]))
    assert tracking.step(np.zeros(8))[1] == 1.0  # the disc moved 1 cm, well inside the 4 degrees


def test_the_wall_fills_the_view_at_every_reachable_angle(tracking):
    import mujoco

    tracking.reset(seed=0)
    tracking.data.mocap_pos[tracking.physics.target_id] = (
        10.0,
        0.0,
        0.0,
    )  # the disc hidden behind the wall
    for pan in tracking.ranges[0]:
        for tilt in tracking.ranges[1]:
            tracking.data.qpos[:2] = (pan, tilt)
            mujoco.mj_forward(tracking.model, tracking.data)
            tracking._observe()
            assert tracking.render().min() == 255, f"background in view at pan {pan}, tilt {tilt}"


@pytest.mark.slow
def test_the_disc_wanders_at_its_speed_inside_its_area():
    with worlds.make("tracking", speed=0.05, turn=0.5, effort=0.0) as world:
        world.reset(seed=0)
        places = [world.state()]
        for _ in range(200):
            world.step(np.zeros(8))
            places.append(world.state())
        path = np.array([[p["target_y"], p["target_z"]] for p in places])
        assert (
            np.abs(path[:, 0]).max() <= AREA[0] + 1e-12
            and np.abs(path[:, 1]).max() <= AREA[1] + 1e-12
        )
        steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
        assert (
            np.median(steps) == pytest.approx(0.05) and steps.max() <= 0.05 + 1e-12
        )  # a bounce only shortens a step
        assert np.ptp(path[:, 0]) > 0.5, "the disc should roam"


@pytest.mark.slow
def test_the_expert_tracks_and_random_does_not(tracking):
    rng = np.random.default_rng(0)
    scores = {}
    for who in ("expert", "random"):
        tracking.reset(seed=5)
        rewards = [
            tracking.step(
                tracking.expert_action() if who == "expert" else np.eye(8)[rng.integers(8)]
            )[1]
            for _ in range(150)
        ]
        scores[who] = float(np.mean(rewards[30:]))
    assert scores["expert"] > 0.8 and scores["expert"] > scores["random"] + 0.5, scores


def test_pan_turns_the_view_right(tracking):
    tracking.reset(seed=1)
    tracking.step(np.zeros(8))
    pan = tracking.state()["pan"]
    right = pan < 0  # away from the joint limit
    tracking.step(np.eye(8)[1 if right else 3])  # +-0.08 rad on pan
    assert tracking.state()["pan"] - pan == pytest.approx(0.08 if right else -0.08, abs=1e-3)
    assert tracking.aim(np.array([-0.5, 0.0]))[0] > 0 and tracking.aim(np.array([0.0, 0.3]))[1] > 0


def test_options_change_the_world():
    with worlds.make(
        "tracking", target_size=0.05, n_pixels=4, resolution=32, magnitudes=(0.05,)
    ) as world:
        world.reset(seed=0)
        assert (world.n_observations, world.n_actions) == (32, 4) and world.pixel_view().shape == (
            4,
            4,
        )
        assert world.render().shape == (32, 32, 3)
        import mujoco

        assert (
            world.model.geom_size[
                mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_GEOM, "target"), 0
            ]
            == 0.05
        )


@pytest.mark.parametrize(
    "options, message",
    [
        ({"speed": 0.5}, r"tracking option 'speed'.*\[0.0, 0.1\]"),
        ({"tolerance": 0}, r"tolerance.*\[0.5, 20.0\]"),
        ({"n_pixels": 8, "resolution": 4}, r"resolution.*\[16, 128\]"),
        ({"magnitudes": (0.5,)}, r"magnitudes\[0\].*\[0.001, 0.3\]"),
        ({"colour": "red"}, "no option 'colour'"),
    ],
)
def test_bad_options_are_refused_with_the_allowed_range(options, message):
    with pytest.raises(ValueError, match=message):
        worlds.make("tracking", **options)


def test_bad_action_is_refused_and_changes_nothing(tracking):
    tracking.reset(seed=0)
    state = tracking.state()
    with pytest.raises(
        ValueError, match=r"action for world 'tracking': expected a vector of length 8"
    ):
        tracking.step(np.zeros(3))
    assert tracking.state() == state
    assert math.isfinite(tracking.target_angle())
