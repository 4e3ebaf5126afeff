"""dm_control suite tasks as BECCA worlds: real suite environments, real MuJoCo."""

from __future__ import annotations

import numpy as np
import pytest

import becca
import worlds
from helpers import rollout
from worlds.dmc import DmcWorld


def one_hot_actions(n_actions: int, steps: int, seed: int) -> np.ndarray:
    return np.eye(n_actions + 1, n_actions)[
        np.random.default_rng(seed).integers(n_actions + 1, size=steps)
    ]


@pytest.fixture(scope="module")
def reacher():
    world = worlds.make("dmc:reacher-easy", time_limit=1.0, warmup=500)
    yield world
    world.close()


@pytest.mark.slow
def test_reacher_shapes_and_encoding(reacher):
    assert isinstance(reacher, DmcWorld)
    assert reacher.element_names == [
        "position[0]",
        "position[1]",
        "to_target[0]",
        "to_target[1]",
        "velocity[0]",
        "velocity[1]",
    ]
    assert reacher.n_observations == 6 * 7
    assert reacher.observation_names()[:2] == ["position[0].bin[0]", "position[0].bin[1]"]
    assert len(reacher.observation_names()) == 42
    assert reacher.n_actions == 2 * 2 * 2  # two actuators, two magnitudes, both directions
    assert reacher.timestep == pytest.approx(0.02)
    assert not reacher.has_expert
    observation = reacher.reset(seed=0)
    raw = reacher._flatten(reacher._time_step.observation)
    np.testing.assert_allclose(
        reacher.code.decode(observation),
        np.clip(raw, reacher.code.low, reacher.code.high),
        atol=1e-9,
    )
    # Warm-up ranges contain what the warm-up saw and are finite.
    assert np.isfinite(reacher.code.low).all() and (reacher.code.high > reacher.code.low).all()


def test_reacher_short_run_counts_episodes(reacher):
    # time_limit=1 s at 0.02 s per step: an episode every 50 steps.
    result = becca.run(
        becca.Agent(reacher.n_observations, reacher.n_actions, seed=0), reacher, 260, seed=1
    )
    assert result.steps == 260
    assert result.extra["episodes"] == 5 == reacher.episodes
    assert result.rewards.min() >= 0.0 and result.rewards.max() <= 1.0


def test_reacher_same_seed_same_run(reacher):
    actions = one_hot_actions(reacher.n_actions, 80, 0)

    first, second = rollout(reacher, actions, 3), rollout(reacher, actions, 3)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    assert not np.array_equal(first[0], rollout(reacher, actions, 4)[0])


def test_levels_and_increment_commands(reacher):
    reacher.reset(seed=0)
    reacher.step(np.eye(reacher.n_actions)[1])  # actuator 0, +1.0 of the half-range
    assert reacher.state()["command"] == [1.0, 0.0]
    reacher.step(np.zeros(reacher.n_actions))
    assert reacher.state()["command"] == [0.0, 0.0]  # levels: no action is zero torque
    with worlds.make("dmc:reacher-easy", mode="increment", magnitudes=(0.25,), warmup=50) as held:
        held.reset(seed=0)
        for _ in range(3):
            held.step(np.eye(held.n_actions)[2])  # actuator 1, +0.25
        held.step(np.zeros(held.n_actions))
        assert held.state()["command"] == [0.0, 0.75]


def test_reward_mapping_is_affine(reacher):
    actions = one_hot_actions(reacher.n_actions, 60, 1)
    with worlds.make(
        "dmc:reacher-easy", time_limit=1.0, warmup=500, reward_offset=0.5, reward_scale=2.0
    ) as signed:
        reacher.reset(seed=2)
        signed.reset(seed=2)
        native = np.array([reacher.step(a)[1] for a in actions])
        mapped = np.array([signed.step(a)[1] for a in actions])
    np.testing.assert_allclose(mapped, 2 * native - 1)


@pytest.mark.slow
def test_render(reacher):
    reacher.reset(seed=0)
    frame = reacher.render()
    assert frame.shape == (120, 120, 3) and frame.dtype == np.uint8 and frame.std() > 5


def test_cartpole_balance_short_run():
    with worlds.make("dmc:cartpole-balance", time_limit=0.5, warmup=200) as world:
        assert world.n_actions == 4 and world.n_observations == 5 * 7
        result = becca.run(
            becca.Agent(world.n_observations, world.n_actions, seed=0), world, 120, seed=0
        )
        # 0.01 s per step: an episode every 50 steps.
        assert result.extra["episodes"] == 2
        assert 0.0 <= result.rewards.min() and result.rewards.max() <= 1.0
        assert result.rewards.mean() > 0.5  # the pole starts upright; balance pays for it


def test_ranges_option_replaces_the_warm_up():
    ranges = {"position": (-4.0, 4.0), "to_target": (-0.5, 0.5), "velocity": (-20.0, 20.0)}
    with worlds.make("dmc:reacher-easy", ranges=ranges, warmup=0) as world:
        np.testing.assert_array_equal(world.code.low, [-4, -4, -0.5, -0.5, -20, -20])
        np.testing.assert_array_equal(world.code.high, [4, 4, 0.5, 0.5, 20, 20])


def test_unknown_suite_task_lists_the_tasks():
    with pytest.raises(ValueError, match="unknown dm_control suite task 'reacher-medium'") as error:
        worlds.make("dmc:reacher-medium")
    assert "reacher-easy" in str(error.value) and "cartpole-balance" in str(error.value)
    with pytest.raises(ValueError, match="the suite's tasks are"):
        worlds.make("dmc:reacher")


@pytest.mark.slow
@pytest.mark.parametrize(
    "options, message",
    [
        ({"bins": 1}, r"bins.*\[3, 25\]"),
        ({"magnitudes": (0.5, 2.0)}, r"magnitudes\[1\].*\[0.01, 1.0\]"),
        ({"mode": "torque"}, "mode.*'levels', 'increment'"),
        ({"ranges": {"speed": (0, 1)}}, "no observation 'speed'.*position, to_target, velocity"),
        ({"ranges": {"position": (1, -1)}}, "low < high"),
        ({"warmup": 0}, "warmup"),
        ({"reward_scale": 0}, "reward_scale"),
        ({"colour": 1}, "no option 'colour'"),
    ],
)
def test_bad_options_are_rejected(options, message):
    with pytest.raises(ValueError, match=message):
        worlds.make("dmc:reacher-easy", **options)


def encode_pole(world, angle: float) -> np.ndarray:
    """The world's code of the cartpole state with the cart centred and the pole at ``angle`` (rad, 0 = upright), still."""
    physics = world.env.physics
    with physics.reset_context():
        physics.named.data.qpos["slider"] = 0.0
        physics.named.data.qpos["hinge_1"] = angle
        physics.named.data.qvel[:] = 0.0
    return world.code.encode(world._flatten(world.env.task.get_observation(physics)))


def test_swingup_encodes_the_upright_pole_apart_from_one_20_degrees_off():
    # Random actions never swing the pole up; the code's ranges must still hold the goal.
    with worlds.make("dmc:cartpole-swingup", warmup=500) as world:
        world.reset(seed=0)
        np.testing.assert_array_equal(world.code.low[:3], [-1.8, -1.0, -1.0])
        np.testing.assert_array_equal(world.code.high[:3], [1.8, 1.0, 1.0])
        upright, tilted = encode_pole(world, 0.0), encode_pole(world, np.radians(20))
        hanging = encode_pole(world, np.pi)
        bins = world.code.code.n_bins
        cos_bins = slice(1 * bins, 2 * bins)  # position[1]: the pole's cos
        assert np.abs(upright[cos_bins] - tilted[cos_bins]).sum() > 0.1
        assert np.abs(upright - tilted).sum() > 0.3
        assert world.code.decode(upright)[1] == pytest.approx(1.0)
        assert world.code.decode(hanging)[1] == pytest.approx(-1.0)


def test_known_bounds_come_from_the_physics_and_ranges_override_them():
    from worlds.dmc import known_bounds

    with worlds.make("dmc:pendulum-swingup", warmup=50) as world:
        bounds = known_bounds("pendulum", world.env)
        assert list(bounds) == ["orientation"]
        np.testing.assert_array_equal(world.code.low[:2], [-1, -1])
        # The velocity has no bound in the suite: it comes from the warm-up.
        assert world.code.low[2] < 0 < world.code.high[2] and world.code.high[2] != 1.0
    with worlds.make("dmc:pendulum-swingup", warmup=50, ranges={"orientation": (-2, 2)}) as world:
        np.testing.assert_array_equal(world.code.low[:2], [-2, -2])


def test_lqr_commands_stay_bounded_and_its_reward_varies():
    # lqr's actuators are unbounded (+-1e10): half of that range sent it unstable (PhysicsError)
    # in a few hundred random steps, its reward clipped to -1 throughout.
    with worlds.make("dmc:lqr-lqr_2_1", warmup=300) as world:
        assert world.actions.high.tolist() == [1.0] and world.actions.low.tolist() == [-1.0]
        _, rewards = rollout(world, one_hot_actions(world.n_actions, 1000, 0), 0)
        assert rewards.std() > 0.1 and rewards.max() > 0.5 and rewards.min() > -1.0
    with worlds.make("dmc:lqr-lqr_2_1", warmup=10, action_limit=3.0) as world:
        assert world.actions.high.tolist() == [3.0]
