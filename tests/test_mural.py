"""The mural worlds: real MuJoCo physics and offscreen rendering, pixelized to 5x5."""

from __future__ import annotations

import ctypes.util
import json
import multiprocessing
import os
import subprocess
import sys
import textwrap
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import becca
import worlds
from worlds.mural import textures

RIGHT_BY_QUARTER = np.eye(8)[1]  # +1/4 of the half view
LEFT_BY_QUARTER = np.eye(8)[5]


@pytest.fixture
def mural():
    world = worlds.make("mural")
    yield world
    world.close()


def test_paper_shapes_and_registry(mural):
    assert "mural" in worlds.available() and "mural_2d" in worlds.available()
    assert (mural.n_observations, mural.n_actions) == (50, 8)
    assert mural.n_observations + mural.n_actions == 58  # the paper's input vector
    assert mural.timestep == pytest.approx(0.1)
    assert mural.has_expert
    observation = mural.reset(seed=0)
    assert observation.shape == (50,)
    assert mural.render().shape == (64, 64, 3) and mural.render().dtype == np.uint8
    assert mural.pixel_view().shape == (5, 5)
    assert set(mural.state()) == {"pan", "gaze_x"}
    assert mural.reward_band == (0.4375, 0.5625)


def test_pixels_in_range_and_complements_sum_to_one(mural):
    rng = np.random.default_rng(1)
    mural.reset(seed=1)
    for _ in range(30):
        observation, reward = mural.step(np.eye(8)[rng.integers(8)])
        assert np.all((observation >= 0) & (observation <= 1))
        np.testing.assert_allclose(observation[:25] + observation[25:], 1.0)
        np.testing.assert_allclose(observation[:25], mural.pixel_view().ravel())
        assert -1 <= reward <= 1


def test_view_shows_the_bar_where_the_gaze_puts_it(mural):
    mural.reset(seed=0)
    # Drive to the centre with the expert: the bar (20% of the wall, 40% of the view) is then centred.
    for _ in range(30):
        mural.step(mural.expert_action())
    assert abs(mural.state()["gaze_x"] - 0.5) < 0.04
    row = mural.pixel_view().mean(axis=0)
    assert row[2] < 0.2 and row[0] > 0.9 and row[4] > 0.9, (
        f"expected a dark centre column, got {row.round(2)}"
    )


def test_look_at_places_the_head(mural):
    mural.reset(seed=0)
    mural.look_at(0.5)
    assert mural.state()["gaze_x"] == pytest.approx(0.5, abs=1e-9)
    assert float(mural.reward_function(mural.state()["gaze_x"])) == 1.0
    assert mural.pixel_view()[:, 2].max() < 0.05, "the bar should fill the centre column"
    mural.look_at(2.0)
    assert mural.state()["gaze_x"] == pytest.approx(mural.gaze_high[0])
    with pytest.raises(ValueError, match="finite"):
        mural.look_at(float("nan"))


def test_image_changes_when_the_head_pans_and_not_otherwise(mural):
    mural.reset(seed=2)
    before = mural.step(np.zeros(8))[0]
    still = mural.step(np.zeros(8))[0]
    frame = mural.render()
    assert np.array_equal(mural.step(np.zeros(8))[0], still)
    assert np.array_equal(before, still)
    assert np.array_equal(mural.render(), frame)
    gaze = mural.state()["gaze_x"]
    direction = RIGHT_BY_QUARTER if gaze < 0.5 else LEFT_BY_QUARTER
    moved = mural.step(direction)[0]
    assert abs(mural.state()["gaze_x"] - gaze) > 0.05
    assert np.abs(moved - still).max() > 0.05
    assert not np.array_equal(mural.render(), frame)


def test_the_head_moves_physically_and_settles(mural):
    mural.reset(seed=3)
    start = mural.state()["pan"]
    mural.step(RIGHT_BY_QUARTER if mural.state()["gaze_x"] < 0.5 else LEFT_BY_QUARTER)
    target = mural.physics.angles(mural._target)[0]
    assert abs(mural.state()["pan"] - start) > 0.005
    assert abs(mural.state()["pan"] - target) < 1e-6 * abs(target - start) + 1e-9
    assert np.abs(mural.data.qvel).max() < 1e-4


def test_gaze_matches_mujocos_camera_pose():
    import mujoco

    world = worlds.make("mural_2d")
    try:
        world.reset(seed=4)
        for action in (np.eye(16)[0], np.eye(16)[9], np.eye(16)[10]):
            world.step(action)
            camera = world.physics.camera_id
            position, axis = (
                world.data.cam_xpos[camera],
                -world.data.cam_xmat[camera].reshape(3, 3)[:, 2],
            )
            hit = position + axis * (world.distance - position[0]) / axis[0]
            expected = 0.5 + np.array([-hit[1], hit[2]]) / world.wall_size
            state = world.state()
            np.testing.assert_allclose([state["gaze_x"], state["gaze_y"]], expected, atol=1e-9)
        assert mujoco.mj_name2id(world.model, mujoco.mjtObj.mjOBJ_JOINT, "tilt") >= 0
    finally:
        world.close()


def test_gaze_stays_in_range_and_view_on_the_wall(mural):
    mural.reset(seed=5)
    for _ in range(12):
        mural.step(np.eye(8)[0])  # keep going right
    assert mural.state()["gaze_x"] == pytest.approx(0.75, abs=1e-6)
    corners = mural.physics.corners(mural.state()["pan"], 0.0, mural.physics.tan_half_fov)
    assert corners.min() >= 0 and corners.max() <= 1
    # The wall fills the whole frame: no dark background anywhere in the picture.
    assert mural.render()[:, -4:].min() > 200


@pytest.mark.slow
def test_same_seed_same_observations():
    def trace(seed):
        world = worlds.make("mural", jump_fraction=0.1)
        try:
            rng = np.random.default_rng(0)
            observations = [world.reset(seed=seed)]
            observations += [world.step(np.eye(8)[rng.integers(8)])[0] for _ in range(25)]
            return np.array(observations)
        finally:
            world.close()

    first, again, other = trace(7), trace(7), trace(8)
    assert np.array_equal(first, again)
    assert not np.array_equal(first, other)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["mural", "mural_2d"])
def test_expert_earns_far_more_than_random(name):
    world = worlds.make(name)
    try:
        rng = np.random.default_rng(0)
        scores = {}
        for who in ("expert", "random"):
            world.reset(seed=11)
            total = 0.0
            for _ in range(150):
                action = (
                    world.expert_action()
                    if who == "expert"
                    else np.eye(world.n_actions)[rng.integers(world.n_actions)]
                )
                total += world.step(action)[1]
            scores[who] = total / 150
        assert scores["expert"] > 0.8 and scores["expert"] > scores["random"] + 0.5, scores
    finally:
        world.close()


def test_reward_function_band_and_step_cost():
    world = worlds.make("mural", step_cost=0.1, step_noise=0.0)
    try:
        np.testing.assert_array_equal(
            world.reward_function([0.2, 0.44, 0.5, 0.56, 0.7]), [0, 1, 1, 1, 0]
        )
        world.reset(seed=0)
        _, reward = world.step(np.eye(8)[0])  # the largest step costs the full 0.1
        assert reward == pytest.approx(float(world.reward_function(world.state()["gaze_x"])) - 0.1)
        _, reward = world.step(np.zeros(8))
        assert reward == float(world.reward_function(world.state()["gaze_x"]))
    finally:
        world.close()
    world = worlds.make("mural_2d")
    try:
        np.testing.assert_array_equal(
            world.reward_function([0.5, 0.5, 0.3], [0.5, 0.3, 0.5]), [1, 0, 0]
        )
        with pytest.raises(ValueError, match="gaze_y"):
            world.reward_function(0.5)
    finally:
        world.close()


def test_jumps_move_the_gaze_without_an_action():
    world = worlds.make("mural", jump_fraction=1.0)
    try:
        world.reset(seed=0)
        gazes = set()
        for _ in range(5):
            world.step(np.zeros(8))
            gazes.add(round(world.state()["gaze_x"], 6))
        assert len(gazes) == 5
    finally:
        world.close()


def test_mural_2d_pans_and_tilts():
    world = worlds.make("mural_2d")
    try:
        assert (world.n_observations, world.n_actions) == (50, 16)
        assert world.reward_band == ((0.4375, 0.5625), (0.4375, 0.5625))
        world.reset(seed=1)
        state = world.state()
        up = state["gaze_y"] < 0.5
        world.step(np.eye(16)[9 if up else 13])  # up (down) by 1/4 of the half view
        after = world.state()
        moved = (after["gaze_y"] - state["gaze_y"]) * (1 if up else -1)
        assert moved == pytest.approx(0.25 * world.half_view[1], rel=0.11)
        assert after["gaze_x"] == pytest.approx(state["gaze_x"], abs=1e-6)
    finally:
        world.close()


@pytest.mark.parametrize("texture", sorted(textures()))
def test_named_textures_render(texture):
    world = worlds.make("mural", texture=texture, resolution=40)
    try:
        world.reset(seed=0)
        assert world.render().std() > 10, "the wall texture should be visible"
    finally:
        world.close()


def test_texture_from_a_path(tmp_path):
    import cv2

    path = tmp_path / "grey.png"
    cv2.imwrite(str(path), np.full((32, 64, 3), 128, np.uint8))
    world = worlds.make("mural", texture=str(path))
    try:
        world.reset(seed=0)
        np.testing.assert_allclose(world.pixel_view(), 128 / 255, atol=0.02)
    finally:
        world.close()


# Bad input -----------------------------------------------------------------------------------------


def test_missing_texture_names_the_file():
    with pytest.raises(ValueError, match=r"no such file '/nowhere/wall.png'.*bar, bars"):
        worlds.make("mural", texture="/nowhere/wall.png")


def test_unreadable_texture_names_the_file(tmp_path):
    path = tmp_path / "broken.png"
    path.write_bytes(b"not a png")
    with pytest.raises(ValueError, match=r"broken.png'.*not a readable image"):
        worlds.make("mural", texture=str(path))


def test_malformed_mjcf_names_the_file_and_the_problem(tmp_path):
    path = tmp_path / "bad.xml"
    path.write_text("<mujoco><worldbody><geom type='bx'/></worldbody></mujoco>")
    with pytest.raises(ValueError, match=r"bad.xml' is malformed: .*invalid keyword: 'bx'"):
        worlds.make("mural", model=str(path))
    path.write_text(
        "<mujoco><worldbody><geom name='wall' type='plane' size='1 1 1'/></worldbody></mujoco>"
    )
    with pytest.raises(
        ValueError,
        match=r"bad.xml' lacks what the mural world needs: texture 'mural'.*camera 'eye'",
    ):
        worlds.make("mural", model=str(path))
    with pytest.raises(ValueError, match="no such file"):
        worlds.make("mural", model=str(tmp_path / "missing.xml"))


@pytest.mark.parametrize(
    "option, value, allowed",
    [
        ("resolution", 20, r"\[40, 200\]"),
        ("resolution", 64.5, r"whole number in \[40, 200\]"),
        ("view", 0.95, r"\[0.2, 0.8\]"),
        ("reward_width", 0.0, r"\[0.01, 0.5\]"),
        ("step_noise", -0.1, r"\[0.0, 0.5\]"),
        ("jump_fraction", 2, r"\[0.0, 1.0\]"),
        ("n_pixels", 50, r"\[2, 20\]"),
    ],
)
def test_out_of_range_options_are_refused(option, value, allowed):
    with pytest.raises(ValueError, match=rf"mural option '{option}'.*{allowed}"):
        worlds.make("mural", **{option: value})


def test_unknown_option_is_refused():
    with pytest.raises(ValueError, match="no option 'colour'"):
        worlds.make("mural", colour="red")


@pytest.mark.slow
@pytest.mark.parametrize(
    "action, message",
    [
        (np.zeros(7), "expected a vector of length 8"),
        (np.array([np.nan] + [0.0] * 7), "element 0 is nan"),
        (np.array([2.0] + [0.0] * 7), "outside the expected range"),
    ],
)
def test_bad_actions_are_refused(mural, action, message):
    mural.reset(seed=0)
    state = mural.state()
    with pytest.raises(ValueError, match=f"action for world 'mural'.*{message}"):
        mural.step(action)
    assert mural.state() == state, "a refused action must not move the head"


def test_close_is_idempotent_and_closes_the_renderer(mural):
    mural.reset(seed=0)
    mural.close()
    mural.close()
    assert mural._camera.closed


# Processes and backends ----------------------------------------------------------------------------


def run_mural(seed: int) -> np.ndarray:
    """Observations of 10 fixed steps of mural; module-level so a spawned worker can import it."""
    with worlds.make("mural") as world:
        observations = [world.reset(seed=seed)]
        observations += [world.step(np.eye(8)[i % 8])[0] for i in range(10)]
    return np.array(observations)


@pytest.mark.slow
def test_world_works_in_a_spawned_process_pool():
    with ProcessPoolExecutor(
        max_workers=2, mp_context=multiprocessing.get_context("spawn")
    ) as pool:
        results = list(pool.map(run_mural, [0, 1]))
    np.testing.assert_array_equal(results[0], run_mural(0))
    assert not np.array_equal(results[0], results[1])


BACKEND_SCRIPT = """
import json, numpy as np, worlds
with worlds.make("mural_2d", texture="natural") as world:
    world.reset(seed=3)
    world.step(np.eye(16)[1])
    print(json.dumps({"frame": world.render().tolist(), "observation": world.step(np.eye(16)[9])[0].tolist()}))
"""


def _run_backend(backend: str) -> dict:
    if ctypes.util.find_library({"egl": "EGL", "osmesa": "OSMesa"}[backend]) is None:
        pytest.skip(f"the {backend} library is not installed (scripts/setup.sh installs it)")
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}
    env["MUJOCO_GL"] = backend
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(BACKEND_SCRIPT)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr == "", f"{backend} left output on stderr at exit: {done.stderr}"
    return json.loads(done.stdout)


@pytest.mark.slow
def test_egl_and_osmesa_render_the_same_picture_and_exit_cleanly():
    egl, osmesa = _run_backend("egl"), _run_backend("osmesa")
    frames = np.array(egl["frame"], int), np.array(osmesa["frame"], int)
    assert frames[0].std() > 10
    assert np.abs(frames[0] - frames[1]).max() <= 2
    np.testing.assert_allclose(egl["observation"], osmesa["observation"], atol=0.01)


# Scripts -------------------------------------------------------------------------------------------

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


@pytest.mark.slow
def test_reproduce_paper_runs_end_to_end(tmp_path):
    done = subprocess.run(
        [
            sys.executable,
            str(SCRIPTS / "reproduce_paper.py"),
            "--steps",
            "150",
            "--seeds",
            "1",
            "--no-doc",
            "--figures",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    for name in (
        "fig4_mural.png",
        "fig5_features.png",
        "fig4_mural_paper.png",
        "fig5_features_paper.png",
        "fig_stages.png",
    ):
        assert (tmp_path / name).stat().st_size > 10_000
    for config in ("default", "paper"):
        numbers = json.loads((tmp_path / f"paper_runs_{config}.json").read_text())
        assert numbers["steps"] == 150 and numbers["config"] == config
        assert [run["seed"] for run in numbers["becca"]] == [0]
        assert (
            len(numbers["becca"][0]["stages"]["feature_steps"]) == numbers["becca"][0]["n_features"]
        )
    assert "| Config.paper() (1 seeds)" in done.stdout and "BECCA against random" in done.stdout


def _reproduce_paper():
    sys.path.insert(0, str(SCRIPTS))
    try:
        import reproduce_paper
    finally:
        sys.path.remove(str(SCRIPTS))
    return reproduce_paper


def test_the_model_predicts_well_from_when_its_accuracy_nears_its_final_level():
    rp = _reproduce_paper()
    hits = np.full(6000, np.nan)  # no prediction until step 1000
    hits[1000:3000] = np.arange(2000) % 5 == 0  # 20% right
    hits[3000:] = np.arange(3000) % 5 != 0  # 80% right from step 3000
    step, final = rp.predicts_well_step(hits)
    assert final == pytest.approx(0.8)
    assert 3000 <= step <= 3000 + rp.ACCURACY_WINDOW
    assert rp.predicts_well_step(np.zeros(6000)) == (None, 0.0)
    assert rp.predicts_well_step(np.full(6000, np.nan))[0] is None


def test_the_models_prediction_is_the_heaviest_effect_of_pairs_with_the_chosen_action():
    rp = _reproduce_paper()
    agent = becca.Agent(3, 2, seed=0)  # default config: the 3 observations are primitive features
    learner = agent.learner
    learner.width = 3
    here, elsewhere = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
    for _ in range(3):
        learner.update_model(0, here, effect=1)
    learner.update_model(0, here, effect=2)
    learner.update_model(1, here, effect=0)
    learner.working_memory[:3] = here
    learner.previous_action = 0
    assert rp.predicted_effect(agent) == 1
    learner.previous_action = 1
    assert rp.predicted_effect(agent) == 0
    learner.working_memory[:3] = elsewhere  # no cause like it
    assert rp.predicted_effect(agent) is None


def test_feature_images_expand_lower_features():
    reproduce_paper = _reproduce_paper()
    low = np.zeros(58 + 2)
    low[0] = 1.0  # pixel 0 bright
    high = np.zeros(58 + 2)
    high[58] = 1.0  # made of feature 0 only
    weights = reproduce_paper.pixel_weights([low, high], n_actions=8)
    np.testing.assert_allclose(weights[1], weights[0])
    image = reproduce_paper.feature_image(weights[1])
    assert image[0, 0] == 1.0 and image[2, 2] == 0.5


@pytest.mark.slow
def test_bench_worlds_times_the_named_worlds():
    done = subprocess.run(
        [sys.executable, str(SCRIPTS / "bench_worlds.py"), "mural_2d", "--steps", "10", "--no-doc"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert "mural_2d" in done.stdout and "ms median" in done.stdout
