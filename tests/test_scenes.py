"""assets/scenes/*.xml: the worlds' scenes as plain MJCF, kept equal to the code that composes them."""

import mujoco
import numpy as np
import pytest

import worlds
from helpers import random_one_hot_actions, rollout
from worlds import parts
from worlds import scenes as export_scenes


@pytest.mark.parametrize("world", sorted(export_scenes.WORLDS))
def test_committed_scene_matches_the_code_and_compiles(world):
    path = export_scenes.SCENES / f"{world}.xml"
    assert path.read_text() == export_scenes.scene_xml(world), (
        f"{path} is stale: run python scripts/export_scenes.py"
    )
    from_file = mujoco.MjModel.from_xml_path(str(path))
    from_code = parts.compile_model(export_scenes.WORLDS[world].scene())
    for count in ("nbody", "njnt", "ngeom", "ncam", "nu", "ntex"):
        assert getattr(from_file, count) == getattr(from_code, count), count


@pytest.mark.slow
def test_mural_runs_the_same_from_its_scene_file():
    path = export_scenes.SCENES / "mural.xml"
    actions = random_one_hot_actions(8, 30, seed=1)
    runs = []
    for options in ({}, {"model": path}):
        world = worlds.make("mural", **options)
        try:
            runs.append(rollout(world, actions, seed=3))
        finally:
            world.close()
    (observations, rewards), (file_observations, file_rewards) = runs
    assert np.ptp(np.asarray(observations), axis=0).max() > 0.1  # the view moved
    np.testing.assert_allclose(file_observations, observations, atol=1e-6)
    np.testing.assert_allclose(file_rewards, rewards, atol=1e-9)
