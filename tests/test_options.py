"""World options: one name per idea; the deprecated names still work, with a warning."""

from __future__ import annotations

import importlib
import sys

import numpy as np
import pytest

import worlds
from worlds.classic.image_1d import Image1DWorld
from worlds.options import RENAMED


def run(world, steps=30):
    observation = world.reset(seed=0)
    rewards = []
    for i in range(steps):
        observation, reward = world.step(np.eye(world.n_actions)[i % world.n_actions])
        rewards.append(reward)
    return observation, rewards


def test_an_old_name_warns_and_makes_the_same_world():
    with pytest.warns(
        DeprecationWarning, match="'step_cost' is deprecated; it is now called 'energy_cost'"
    ):
        old = worlds.make("image_1D", step_cost=0.3)
    new = worlds.make("image_1D", energy_cost=0.3)
    assert old.options == new.options and old.options["energy_cost"] == 0.3
    first, second = run(old), run(new)
    np.testing.assert_array_equal(first[0], second[0])
    assert first[1] == second[1] and min(first[1]) < 0  # the cost is charged under the old name


def test_the_class_takes_old_names_too():
    with pytest.warns(DeprecationWarning, match="'step_cost'"):
        world = Image1DWorld(step_cost=0.0)
    assert world.energy_cost == 0.0


def test_both_names_at_once_and_bad_values_say_which_name_was_given():
    with pytest.raises(ValueError, match="'step_cost' and 'energy_cost' are the same option"):
        worlds.make("image_1D", step_cost=0.1, energy_cost=0.1)
    with (
        pytest.warns(DeprecationWarning),
        pytest.raises(
            ValueError,
            match=r"option 'step_cost' \(now 'energy_cost'\): got 2.0, outside .*\[0.0, 1.0\]",
        ),
    ):
        worlds.make("image_1D", step_cost=2.0)


def test_every_old_name_maps_to_a_name_some_world_takes():
    import inspect

    taken = set()
    for entry in worlds.entries():
        if not entry.name.endswith(":"):
            taken |= set(inspect.signature(entry.factory).parameters)
    assert set(RENAMED.values()) <= taken
    assert not set(RENAMED) & taken, "no built-in world still takes a deprecated name"


def test_the_old_module_of_check_option_warns():
    sys.modules.pop("worlds.classic.options", None)
    with pytest.warns(DeprecationWarning, match="import check_option from worlds.options"):
        module = importlib.import_module("worlds.classic.options")
    from worlds.options import check_option

    assert module.check_option is check_option
