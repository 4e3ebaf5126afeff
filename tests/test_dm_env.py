"""BECCA worlds as dm_env.Environment: dm_env's own conformance checks on real worlds."""

from __future__ import annotations

import dm_env
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

import worlds
from worlds.dm_env_adapter import DmEnv


class MuralConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    """dm_env's checks (spec conformance of every step, reset behaviour) on the rendered mural."""

    def make_object_under_test(self):
        return DmEnv("mural", seed=0, episode_steps=30)


class Grid1DConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    def make_object_under_test(self):
        return DmEnv("grid_1D", seed=0, episode_steps=5)


def test_specs_follow_the_world_and_episodes_are_cut_by_truncation():
    env = DmEnv("mural", seed=3, episode_steps=4)
    try:
        assert env.observation_spec().shape == (50,) and env.action_spec().shape == (8,)
        first = env.reset()
        assert first.first() and first.reward is None
        assert first.observation.std() > 0.01  # a real rendered view, not zeros
        kinds = [env.step(np.eye(8)[1]) for _ in range(5)]
        assert [t.step_type for t in kinds] == [
            dm_env.StepType.MID,
            dm_env.StepType.MID,
            dm_env.StepType.MID,
            dm_env.StepType.LAST,
            dm_env.StepType.FIRST,
        ]
        assert kinds[3].discount == 1.0  # a time limit, not a terminal state
        assert all(-1.0 <= t.reward <= 1.0 for t in kinds[:4])
        with pytest.raises(ValueError, match=r"8 numbers in \[0, 1\]"):
            env.step(np.full(8, 2.0))
    finally:
        env.close()


def test_same_seed_same_episodes_and_a_made_world_is_accepted():
    def observations(env):
        steps = [env.reset()] + [env.step(np.eye(8)[k % 8]) for k in range(10)]
        return np.array([t.observation for t in steps])

    with worlds.make("grid_1D") as world:
        first, second = DmEnv(world, seed=1), DmEnv(worlds.make("grid_1D"), seed=1)
        np.testing.assert_array_equal(observations(first), observations(second))
    with pytest.raises(ValueError, match="episode_steps"):
        DmEnv("grid_1D", episode_steps=0)


def test_world_options_are_plain_keyword_arguments():
    env = DmEnv("mural", seed=0, n_pixels=3)
    try:
        assert env.observation_spec().shape == (18,)
        assert env.reset().observation.shape == (18,)
    finally:
        env.close()
    with worlds.make("grid_1D") as world, pytest.raises(ValueError, match="apply to a world name"):
        DmEnv(world, n_positions=5)
