"""The shared encoders: worlds.encoders and worlds.continuous."""

from __future__ import annotations

import numpy as np
import pytest

from worlds.continuous import BoxCode, CommandActions, map_reward
from worlds.encoders import PopulationCode, StepActions, pixelize, with_complements


@pytest.mark.parametrize(
    "low, high, bins", [(0.0, 1.0, 7), (-np.pi, np.pi, 9), (-3.0, 10.0, 2), (0.5, 0.6, 25)]
)
def test_population_code_round_trips_values_in_range(low, high, bins):
    code = PopulationCode(low, high, bins)
    values = np.random.default_rng(0).uniform(low, high, size=500)
    values[:3] = low, high, code.centres[bins // 2]
    encoded = code.encode(values)
    assert encoded.shape == (500, bins)
    assert encoded.min() >= 0.0 and encoded.max() <= 1.0
    np.testing.assert_allclose(
        encoded.sum(axis=1), 1.0
    )  # width 1: the two nearest bins share the value
    assert ((encoded > 0).sum(axis=1) <= 2).all()
    np.testing.assert_allclose(code.decode(encoded), values, atol=1e-12)


def test_population_code_bins_and_saturation():
    code = PopulationCode(0.0, 1.0, 5)
    np.testing.assert_allclose(code.centres, [0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(code.encode(0.25), [0, 1, 0, 0, 0])
    np.testing.assert_allclose(code.encode(0.375), [0, 0.5, 0.5, 0, 0])
    np.testing.assert_allclose(code.encode(-4.0), code.encode(0.0))
    np.testing.assert_allclose(code.encode(7.0), [0, 0, 0, 0, 1])
    wide = PopulationCode(0.0, 1.0, 5, width=2.0)
    assert (wide.encode(0.5) > 0).sum() == 3
    assert wide.decode(wide.encode(0.5)) == pytest.approx(0.5)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"low": 1.0, "high": 1.0}, "low < high"),
        ({"low": 0, "high": 1, "n_bins": 1}, "at least 2 bins"),
        ({"low": 0, "high": 1, "width": 0}, "width"),
    ],
)
def test_population_code_rejects_bad_parameters(kwargs, message):
    with pytest.raises(ValueError, match=message):
        PopulationCode(**kwargs)


def test_step_actions_decode_and_encode():
    actions = StepActions((0.1, 0.5), n_axes=2)
    assert actions.n_actions == 8
    np.testing.assert_allclose(actions.decode(np.eye(8)[1]), [0.5, 0.0])
    np.testing.assert_allclose(actions.decode(np.eye(8)[6]), [0.0, -0.1])
    np.testing.assert_allclose(actions.decode(np.zeros(8)), [0.0, 0.0])
    np.testing.assert_allclose(actions.encode([0.4, -0.05]), np.eye(8)[1])
    np.testing.assert_allclose(actions.encode([0.0, 0.01]), np.zeros(8))  # no step gets closer
    with pytest.raises(ValueError, match=r"shape \(8,\)"):
        actions.decode(np.zeros(4))


def test_pixelize_and_complements():
    image = np.zeros((20, 20, 3), dtype=np.uint8)
    image[:, 10:] = 255
    pixels = pixelize(image, 2)
    np.testing.assert_allclose(pixels, [[0, 1], [0, 1]], atol=1e-6)
    np.testing.assert_allclose(with_complements(pixels), [0, 1, 0, 1, 1, 0, 1, 0], atol=1e-6)


def test_box_code_round_trips_and_learns_ranges():
    code = BoxCode([-1.0, 0.0], [1.0, 10.0], bins=7)
    assert code.n_outputs == 14
    values = np.array([0.3, 7.5])
    np.testing.assert_allclose(code.decode(code.encode(values)), values, atol=1e-12)
    samples = np.random.default_rng(1).normal(size=(200, 3)) * [1.0, 5.0, 0.0] + [0.0, 0.0, 2.0]
    learned = BoxCode.from_samples(samples, bins=5, margin=0.1)
    span = samples.max(axis=0) - samples.min(axis=0)
    np.testing.assert_allclose(learned.low[:2], samples.min(axis=0)[:2] - 0.1 * span[:2])
    np.testing.assert_allclose(
        [learned.low[2], learned.high[2]], [1.0, 3.0]
    )  # constant element: value +- 1
    with pytest.raises(ValueError, match=r"element 1 .*\[2.0, 2.0\]"):
        BoxCode([0.0, 2.0], [1.0, 2.0], bins=5)
    with pytest.raises(ValueError, match="element 0"):
        BoxCode([-np.inf], [1.0], bins=5)


def test_command_actions_levels_and_increment():
    levels = CommandActions([-2.0], [2.0], (0.5, 1.0), "levels")
    assert levels.n_actions == 4
    np.testing.assert_allclose(levels.apply(np.eye(4)[0]), [1.0])
    np.testing.assert_allclose(levels.apply(np.eye(4)[3]), [-2.0])
    np.testing.assert_allclose(levels.apply(np.zeros(4)), [0.0])  # no action: the centre
    held = CommandActions([0.0, -1.0], [4.0, 1.0], (0.5,), "increment")
    np.testing.assert_allclose(held.command, [2.0, 0.0])
    np.testing.assert_allclose(held.apply(np.eye(4)[0]), [3.0, 0.0])
    np.testing.assert_allclose(held.apply(np.zeros(4)), [3.0, 0.0])  # held
    np.testing.assert_allclose(held.apply(np.eye(4)[0]), [4.0, 0.0])
    np.testing.assert_allclose(held.apply(np.eye(4)[0]), [4.0, 0.0])  # clipped
    np.testing.assert_allclose(held.apply(np.eye(4)[3]), [4.0, -0.5])
    held.reset()
    np.testing.assert_allclose(held.command, [2.0, 0.0])
    with pytest.raises(ValueError, match="mode"):
        CommandActions([0.0], [1.0], (1.0,), "torque")


def test_map_reward():
    assert map_reward(0.25, 2.0, 0.5) == -0.5
    assert map_reward(10.0, 1.0, 0.0) == 1.0
    assert map_reward(-3.0, 1.0, 0.0) == -1.0
