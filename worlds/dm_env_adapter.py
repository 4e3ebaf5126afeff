"""BECCA worlds as ``dm_env.Environment``: the other way round from :mod:`worlds.dmc`.

``DmEnv("mural")`` (or ``DmEnv(worlds.make("mural"))``) is an environment with the
interface of dm_control's suite (``reset``/``step`` returning ``dm_env.TimeStep``):

- ``observation_spec()``: ``BoundedArray((n_observations,), float64, 0, 1, "observation")``,
  the world's observation;
- ``action_spec()``: ``BoundedArray((n_actions,), float64, 0, 1, "action")``, the world's
  action vector (graded elements allowed: 0.5 is half a command);
- ``reward_spec()``: ``BoundedArray((), float64, -1, 1, "reward")``; ``discount`` is 1;
- episodes: BECCA worlds never end on their own, so an episode is cut after
  ``episode_steps`` steps (default 1000, as the suite's tasks and the Gymnasium envs of
  :mod:`worlds.gym_adapter`) by a ``truncation`` (discount 1, as dm_env marks a time
  limit); the step after the last one starts the next episode, as dm_control does.

Each episode's world seed is drawn from a generator seeded by ``seed``, so a ``DmEnv``
made with the same seed repeats its episodes.
"""

from __future__ import annotations

from typing import Any

import dm_env
import numpy as np
from dm_env import specs

import worlds
from becca.world import World

EPISODE_STEPS = 1000


class DmEnv(dm_env.Environment):
    """A BECCA world as a ``dm_env.Environment``; see the module docstring.

    Args:
        world: a registry name (``"mural"``, ``"grid_1D"``) or a world already made.
        seed: seeds the generator of each episode's world seed; None draws one.
        episode_steps: steps per episode, at least 1.
        **options: the world's options, as ``worlds.make(world, **options)`` takes them
            (``DmEnv("mural", n_pixels=7)``); for a world name only.
    """

    def __init__(
        self,
        world: str | World,
        *,
        seed: int | None = None,
        episode_steps: int = EPISODE_STEPS,
        **options: Any,
    ) -> None:
        if not isinstance(episode_steps, (int, np.integer)) or episode_steps < 1:
            raise ValueError(f"DmEnv: episode_steps must be an integer >= 1, got {episode_steps!r}")
        if isinstance(world, str):
            world = worlds.make(world, **options)
        elif options:
            raise ValueError(
                f"DmEnv: options ({', '.join(sorted(options))}) apply to a world name, not to a world made"
            )
        self.world = world
        self.episode_steps = int(episode_steps)
        self._rng = np.random.default_rng(seed)
        self._step = 0
        self._needs_reset = True

    def reset(self) -> dm_env.TimeStep:
        observation = self.world.reset(seed=int(self._rng.integers(2**31)))
        self._step = 0
        self._needs_reset = False
        return dm_env.restart(np.asarray(observation, dtype=np.float64))

    def step(self, action) -> dm_env.TimeStep:
        if self._needs_reset:
            return self.reset()
        action = np.asarray(action, dtype=np.float64)
        spec = self.action_spec()
        if action.shape != spec.shape or not (
            np.isfinite(action).all() and (action >= 0).all() and (action <= 1).all()
        ):
            raise ValueError(
                f"DmEnv({self.world.name!r}): action must be {spec.shape[0]} numbers in [0, 1], got {action!r}"
            )
        observation, reward = self.world.step(action)
        observation = np.asarray(observation, dtype=np.float64)
        self._step += 1
        if self._step >= self.episode_steps:
            self._needs_reset = True
            return dm_env.truncation(float(reward), observation)
        return dm_env.transition(float(reward), observation)

    def observation_spec(self) -> specs.BoundedArray:
        return specs.BoundedArray(
            (self.world.n_observations,), np.float64, 0.0, 1.0, name="observation"
        )

    def action_spec(self) -> specs.BoundedArray:
        return specs.BoundedArray((self.world.n_actions,), np.float64, 0.0, 1.0, name="action")

    def reward_spec(self) -> specs.BoundedArray:
        return specs.BoundedArray((), np.float64, -1.0, 1.0, name="reward")

    def close(self) -> None:
        self.world.close()
