"""stable-baselines3's DQN and PPO on bsuite, beside BECCA in the same sweep (:mod:`testbed.bsuite_sweep`).

bsuite's own Gymnasium-style wrapper (``bsuite.utils.gym_wrapper``) targets the old
``gym`` package, so :class:`GymFromBsuite` is a small shim doing what it does, for
Gymnasium: the observation is bsuite's, flattened, as a float32
``Box(-inf, inf)``; the action space is ``Discrete(num_values)``; the reward is bsuite's
own (these learners see the true reward, as bsuite's baselines do); every bsuite episode
ends with discount 0, so it ``terminated`` (never ``truncated``).

The task is the one the ``bsuite:<id>`` world builds (:class:`worlds.bsuite_adapter.BsuiteWorld`:
the same seeding and the same CSV log), and the run stops when bsuite's episodes are done.
The settings (the project's ``scripts/compare_ppo.py`` uses the same):

- ``dqn``: ``DQN("MlpPolicy")`` with stable-baselines3's defaults except
  ``learning_starts=1000``; its exploration schedule (epsilon from 1 to 0.05 over
  ``exploration_fraction=0.1`` of the run) is laid over bsuite's bound on the run's steps
  (episodes x the longest episode);
- ``ppo``: ``PPO("MlpPolicy")`` with its defaults except ``n_steps=1024``;

both on the CPU, torch on one thread, seeded with the run's agent seed. The reward
recorded for the score of a row (``last_half_mean``) is the agent-scale reward the BECCA
agent would get (:meth:`~worlds.bsuite_adapter.BsuiteWorld.agent_reward`), so the column
compares alike. Needs the ``ppo`` extra (stable-baselines3 and torch).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np


def _gym_shim():
    import gymnasium
    from gymnasium import spaces

    class GymFromBsuite(gymnasium.Env):
        """A bsuite (dm_env) task as a Gymnasium env; see the module docstring.

        ``world`` is a reset :class:`~worlds.bsuite_adapter.BsuiteWorld`, whose ``env``
        (CSV-logged when it has a ``results_dir``) is stepped; ``on_step(time_step)`` is
        called after every step.
        """

        metadata = {"render_modes": []}

        def __init__(self, world, on_step) -> None:
            self.world = world
            self.env = world.env
            size = int(np.prod(self.env.observation_spec().shape))
            self.observation_space = spaces.Box(-np.inf, np.inf, (size,), np.float32)
            self.action_space = spaces.Discrete(int(self.env.action_spec().num_values))
            self.on_step = on_step
            self._time_step = None

        def reset(self, *, seed: int | None = None, options: dict | None = None):
            super().reset(seed=seed)
            if self._time_step is None or self._time_step.last():
                self._time_step = self.env.reset()
            return self._flat(self._time_step.observation), {}

        def step(self, action):
            self._time_step = time_step = self.env.step(int(action))
            self.on_step(time_step)
            done = time_step.last()
            return (
                self._flat(time_step.observation),
                float(time_step.reward or 0.0),
                done,
                False,
                {},
            )

        @staticmethod
        def _flat(observation) -> np.ndarray:
            return np.asarray(observation, dtype=np.float32).ravel()

    return GymFromBsuite


def run_sb3(
    world: str,
    algorithm: str,
    seed: int,
    steps: int,
    *,
    options: dict[str, Any] | None = None,
    callbacks: Sequence[Any] = (),
):
    """Train ``algorithm`` (``"dqn"`` or ``"ppo"``) on the bsuite world ``world`` until bsuite's
    episodes are done; a :class:`testbed.cell.CellResult` (``steps`` = bsuite's steps).

    ``steps`` is bsuite's bound on the run's steps (DQN's schedule is laid over it).
    ``callbacks`` (the pool's stop check) see a step every 100 steps; one that raises
    ``KeyboardInterrupt`` ends the run, marked interrupted.
    """
    import torch
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.callbacks import BaseCallback

    import worlds

    from .cell import finished_cell, split_seed

    torch.set_num_threads(1)
    started, cpu_started = time.perf_counter(), time.process_time()
    world_seed, agent_seed = split_seed(seed)
    world_obj = worlds.make(world, **(options or {}))
    world_obj.reset(seed=world_seed)
    rewards: list[float] = []
    seconds: list[float] = []
    clock = [time.perf_counter()]

    def on_step(time_step) -> None:
        now = time.perf_counter()
        seconds.append(now - clock[0])
        clock[0] = now
        raw = np.asarray(time_step.observation, dtype=np.float64).ravel()
        rewards.append(world_obj.agent_reward(float(time_step.reward or 0.0), raw))
        if time_step.last():
            world_obj.episodes += 1
        world_obj.env_steps += 1

    class Stop(BaseCallback):
        """Ends learning when bsuite's episodes are done; lets the pool's callbacks stop it."""

        def _on_step(self) -> bool:
            if world_obj.finished:
                return False
            if world_obj.env_steps % 100 == 0:
                for callback in callbacks:
                    callback.on_step(_Tick(world_obj.env_steps), None, world_obj)
            return True

    env = _gym_shim()(world_obj, on_step)
    if algorithm == "dqn":
        model = DQN(
            "MlpPolicy", env, learning_starts=1000, seed=agent_seed, device="cpu", verbose=0
        )
    elif algorithm == "ppo":
        model = PPO("MlpPolicy", env, n_steps=1024, seed=agent_seed, device="cpu", verbose=0)
    else:
        raise ValueError(f"unknown stable-baselines3 algorithm {algorithm!r}; expected dqn or ppo")
    interrupted = False
    try:
        model.learn(total_timesteps=int(steps), callback=Stop())
    except KeyboardInterrupt:
        interrupted = True
    finally:
        world_obj.close()
    n = len(rewards)
    step_seconds = np.asarray(seconds[:n])  # learning and the task together, as the agent's
    spec = {"world": world, "agent": algorithm, "seed": seed, "steps": steps, "options": options}
    return finished_cell(
        spec,
        np.asarray(rewards),
        step_seconds,
        np.zeros(n),
        started=started,
        cpu_started=cpu_started,
        interrupted=interrupted,
        stats={},
    )


class _Tick:
    """What the pool's stop callback reads of a step: its ``index``."""

    def __init__(self, index: int) -> None:
        self.index = index
