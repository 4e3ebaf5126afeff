"""Gymnasium both ways: BECCA worlds as real gymnasium.Env, real Gymnasium envs as BECCA worlds."""

from __future__ import annotations

import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import becca
import worlds
from helpers import random_one_hot_actions, rollout
from worlds import gym_adapter
from worlds.gym_adapter import BeccaEnv, GymWorld

BECCA_IDS = gym_adapter.register_envs()


def run_python(code: str, timeout: float = 150) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter (one that has rendered nothing yet)."""
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout
    )


def test_every_registered_world_is_a_gymnasium_env():
    names = [entry.name for entry in worlds.entries() if not entry.name.endswith(":")]
    assert names and sorted(BECCA_IDS) == sorted(f"becca/{name}-v0" for name in names)
    assert {"becca/reach-v0", "becca/arm_camera-v0", "becca/grid_1D-v0"} <= set(gymnasium.registry)


@pytest.mark.slow
@pytest.mark.parametrize("env_id", BECCA_IDS)
def test_check_env_passes(env_id):
    env = gymnasium.make(env_id)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter(
                "error", UserWarning
            )  # check_env reports problems as warnings too
            check_env(env.unwrapped)
        world = env.unwrapped.world
        assert env.observation_space == gymnasium.spaces.Box(
            0.0, 1.0, (world.n_observations,), np.float32
        )
        assert env.action_space == gymnasium.spaces.Discrete(world.n_actions + 1)
        assert env.spec.max_episode_steps == 1000
    finally:
        env.close()


def test_world_options_are_plain_keyword_arguments_of_gymnasium_make():
    env = gymnasium.make("becca/mural-v0", n_pixels=7, action_type="box")
    try:
        assert env.unwrapped.world.options["n_pixels"] == 7
        assert env.observation_space.shape == (98,)  # 7x7 pixels and their complements
        assert env.spec.kwargs == {"world": "mural", "n_pixels": 7, "action_type": "box"}
        observation, _ = env.reset(seed=0)
        assert env.observation_space.contains(observation)
    finally:
        env.close()
    with pytest.raises(
        ValueError, match="world 'mural' has no option 'n_pixel'; its options are: "
    ):
        gymnasium.make("becca/mural-v0", n_pixel=7)


@pytest.mark.slow
def test_multibinary_actions_and_rgb_array_render():
    env = gymnasium.make("becca/reach-v0", render_mode="rgb_array", action_type="multibinary")
    try:
        check_env(env.unwrapped)
        observation, info = env.reset(seed=0)
        assert observation.dtype == np.float32 and set(info) >= {"joint_angles", "target"}
        action = np.zeros(8, dtype=np.int8)
        action[1] = 1
        before = info["command"][0]
        _, reward, terminated, truncated, info = env.step(action)
        assert info["command"][0] == pytest.approx(before + 0.2)
        assert -1.0 <= reward <= 1.0 and not terminated and not truncated
        frame = env.render()
        assert frame.shape == (200, 200, 3) and frame.dtype == np.uint8
        with pytest.raises(ValueError, match="zeros and ones"):
            env.step(np.full(8, 0.5))
    finally:
        env.close()


def test_discrete_action_zero_is_no_action_and_k_is_command_k_minus_1():
    with BeccaEnv("grid_1D") as env:
        env.reset(seed=1)
        world_actions = []
        env.world.step = lambda action: (
            world_actions.append(action),
            (np.zeros(env.world.n_observations), 0.0),
        )[1]
        env.step(0)
        env.step(3)
        np.testing.assert_array_equal(world_actions[0], np.zeros(env.world.n_actions))
        np.testing.assert_array_equal(world_actions[1], np.eye(env.world.n_actions)[2])
        with pytest.raises(ValueError, match=r"integer in \[0, 9\)"):
            env.step(9)


def test_worlds_that_draw_nothing_render_their_observation():
    with BeccaEnv("grid_1D", render_mode="rgb_array") as env:
        observation, _ = env.reset(seed=0)
        env.world.render = lambda: None  # as World.render does by default
        frame = env.render()
        assert frame.shape == (8, 8 * env.world.n_observations, 3)
        np.testing.assert_array_equal(
            frame[0, ::8, 0], np.round(observation * 255).astype(np.uint8)
        )


def test_module_prefixed_id_imports_the_adapter_and_human_mode_is_refused():
    env = gymnasium.make("worlds.gym_adapter:becca/grid_2D-v0")
    env.close()
    with pytest.raises(ValueError, match="offscreen only"):
        BeccaEnv("grid_1D", render_mode="human")
    with pytest.raises(ValueError, match="action_type"):
        BeccaEnv("grid_1D", action_type="continuous")


@pytest.mark.slow
def test_import_worlds_registers_the_becca_namespace():
    # A fresh interpreter: nothing but `import worlds` has run.
    code = (
        "import gymnasium, worlds\n"
        "env = gymnasium.make('becca/grid_1D-v0')\n"
        "print(env.spec.id, env.reset(seed=0)[0].shape)\n"
    )
    done = run_python(code)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["becca/grid_1D-v0", "(9,)"]


def test_box_actions_are_graded_commands():
    env = gymnasium.make("becca/reach-v0", action_type="box")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", UserWarning)
            check_env(env.unwrapped)
        assert env.action_space == gymnasium.spaces.Box(0.0, 1.0, (8,), np.float32)
        _, info = env.reset(seed=0)
        before = info["command"][0]
        action = np.zeros(8, dtype=np.float32)
        action[1] = 0.5  # half of the +0.2 step
        _, _, _, _, info = env.step(action)
        assert info["command"][0] == pytest.approx(before + 0.1)
        for bad in (np.full(8, 1.5), np.full(8, np.nan), np.zeros(7)):
            with pytest.raises(ValueError, match=r"8 numbers in \[0, 1\]"):
                env.step(bad)
    finally:
        env.close()


ASYNC_MURAL = (
    "import gymnasium, numpy, worlds\n"
    "envs = gymnasium.make_vec('becca/mural-v0', 2, vectorization_mode='async',\n"
    "                          vector_kwargs={'context': 'fork'})\n"
    "observations, _ = envs.reset(seed=[0, 1])\n"
    "observations, rewards, *_ = envs.step(numpy.array([1, 2]))\n"
    "print(observations.shape, rewards.shape, round(float(observations.std()), 3))\n"
    "envs.close()\n"
)


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_async_vector_env_with_fork_renders_in_each_worker():
    # The renderer is made by the first frame, in the worker; the parent never renders.
    done = run_python(ASYNC_MURAL)
    assert done.returncode == 0, done.stderr
    shapes, spread = done.stdout.strip().rsplit(" ", 1)
    assert shapes == "(2, 50) (2,)" and float(spread) > 0.01


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_fork_after_rendering_fails_clearly_instead_of_hanging():
    # Once this process has rendered, a forked worker cannot make an OpenGL context.
    done = run_python("import worlds; worlds.make('mural').reset(seed=0)\n" + ASYNC_MURAL)
    assert done.returncode != 0
    assert "forked from process" in done.stderr and "'spawn'" in done.stderr


@pytest.mark.parametrize(
    "env, options, rewards",
    [
        # CartPole's constant +1 becomes 0 per step alive and -1 for falling.
        ("CartPole-v1", {}, {0.0, -1.0}),
        # Options override the default one by one; reward_defaults=False is the native +1.
        ("CartPole-v1", {"terminal_reward": -0.5}, {0.0, -0.5}),
        ("CartPole-v1", {"reward_defaults": False}, {1.0}),
    ],
)
def test_cartpole_reward_defaults_and_overrides(env, options, rewards):
    with worlds.make(f"gym:{env}", **options) as world:
        _, seen = rollout(world, random_one_hot_actions(2, 300, 0), 0)
        assert set(np.unique(seen)) == rewards


def test_pendulum_reward_is_graded_over_minus_one_to_one():
    with worlds.make("gym:Pendulum-v1") as world:
        assert gym_adapter.reward_defaults_for("Pendulum-v1") == {
            "reward_offset": pytest.approx(-8.1368022),
            "reward_scale": pytest.approx(1 / 8.1368022),
        }
        _, seen = rollout(world, random_one_hot_actions(4, 1000, 0), 0)
        # The native reward clipped to [-1, 1] put 90% of random steps at exactly -1.
        assert (seen == -1.0).mean() < 0.05 and seen.std() > 0.2
        assert -1.0 <= seen.min() and seen.max() <= 1.0
        world.reset(seed=0)
        world.env.unwrapped.state = np.array([0.0, 0.0])  # upright and still
        _, reward = world.step(np.zeros(4))
        assert reward == pytest.approx(1.0, abs=1e-3)


def test_cartpole_driven_by_becca():
    world = worlds.make("gym:CartPole-v1")  # default mapping: 0 per step alive, -1 for falling
    assert isinstance(world, GymWorld)
    assert world.n_observations == 4 * 7 and world.n_actions == 2
    # Bounded elements use the space's bounds; the velocities, unbounded, a warm-up range.
    assert world.code.low[0] == pytest.approx(-4.8) and world.code.high[2] == pytest.approx(
        0.41887903
    )
    assert 0.5 < world.code.high[1] < 100 and 0.5 < world.code.high[3] < 100
    result = becca.run(
        becca.Agent(world.n_observations, world.n_actions, seed=0), world, 400, seed=0
    )
    falls = int((result.rewards == -1.0).sum())
    assert falls > 3 and result.extra["episodes"] == falls
    assert set(np.unique(result.rewards)) == {-1.0, 0.0}
    world.close()


def test_gym_world_is_deterministic_and_maps_rewards():
    actions = random_one_hot_actions(2, 100, 0)

    with worlds.make("gym:CartPole-v1", reward_scale=0.5, reward_defaults=False) as world:
        first, second = rollout(world, actions, 5), rollout(world, actions, 5)
        np.testing.assert_array_equal(first[0], second[0])
        assert not np.array_equal(first[0], rollout(world, actions, 6)[0])
        np.testing.assert_array_equal(first[1], 0.5)
        assert world.episodes > 0


def test_discrete_actions_default_when_none_is_issued():
    with worlds.make("gym:CartPole-v1", default_action=1) as world:
        assert world._env_action(np.zeros(2)) == 1
        assert world._env_action(np.array([0.9, 0.6])) == 0
        assert world._env_action(np.array([0.2, 0.4])) == 1


def test_observation_elements_are_named():
    with worlds.make("gym:CartPole-v1") as world:
        names = world.observation_names()
        assert len(names) == world.n_observations == 28
        assert names[:2] == ["observation[0].bin[0]", "observation[0].bin[1]"]
        assert names[-1] == "observation[3].bin[6]"
    with worlds.make("gym:FrozenLake-v1") as world:
        assert world.observation_names()[15] == "state[15]"


def test_discrete_observations_are_one_hot():
    with worlds.make("gym:FrozenLake-v1") as world:
        assert world.n_observations == 16 and world.n_actions == 4
        np.testing.assert_array_equal(world.reset(seed=0), np.eye(16)[0])
        observation, reward = world.step(np.eye(4)[2])
        assert observation.sum() == 1.0 and 0.0 <= reward <= 1.0


def test_box_actions_are_levels_of_the_torque():
    with worlds.make("gym:Pendulum-v1", reward_scale=1 / 16.2736044, reward_offset=0) as world:
        assert world.n_actions == 4 and world.n_observations == 3 * 7
        world.reset(seed=0)
        _, reward = world.step(np.eye(4)[1])  # +1.0 of the half-range: the full 2 N m
        assert world.env.unwrapped.last_u == pytest.approx(2.0)
        assert -1.0 <= reward <= 0.0
        world.step(np.eye(4)[2])
        assert world.env.unwrapped.last_u == pytest.approx(-1.0)
        world.step(np.zeros(4))
        assert world.env.unwrapped.last_u == pytest.approx(0.0)


def test_unsupported_spaces_and_unknown_envs_are_rejected():
    with pytest.raises(
        ValueError, match=r"observation space Tuple.*supported spaces are Box and Discrete"
    ):
        worlds.make("gym:Blackjack-v1")
    with pytest.raises(ValueError, match="cannot make the Gymnasium env 'NoSuchEnv-v0'"):
        worlds.make("gym:NoSuchEnv-v0")


@pytest.mark.parametrize(
    "options, message",
    [
        ({"bins": 0}, r"bins.*\[3, 25\]"),
        ({"terminal_reward": 2.0}, r"terminal_reward.*\[-1.0, 1.0\]"),
        ({"default_action": 5}, r"default_action.*\[0, 1\]"),
        ({"mode": "torque"}, "mode"),
        ({"warmup": 0}, r"warmup.*\[1, 1000000\]"),
        ({"speed": 3}, "no option 'speed'"),
    ],
)
def test_bad_options_are_rejected(options, message):
    with pytest.raises(ValueError, match=message):
        worlds.make("gym:CartPole-v1", **options)


def test_cliff_walking_tells_the_cliff_from_a_step_and_pays_the_goal():
    up, right, down = (np.eye(4)[k] for k in (0, 1, 2))
    with worlds.make("gym:CliffWalking-v1") as world:
        world.reset(seed=0)
        # From the start (bottom left) one step right is the cliff: -100 natively, which the
        # clip made the -1 of every step; mapped it is -1 and a plain step 0.
        assert world.step(right)[1] == -1.0
        assert world.step(up)[1] == 0.0
        rewards = [world.step(right)[1] for _ in range(11)]
        assert rewards == [0.0] * 11
        assert world.step(down)[1] == 1.0 and world.terminated  # the goal
