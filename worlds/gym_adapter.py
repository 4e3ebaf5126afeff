"""Gymnasium, both ways: BECCA worlds as ``gymnasium.Env`` and Gymnasium envs as BECCA worlds.

**BECCA worlds as Gymnasium envs.** Importing this module registers every world of
the registry as ``becca/<name>-v0`` (``becca/grid_1D-v0``, ``becca/reach-v0``, ...),
made by :class:`BeccaEnv`; ``gymnasium.make("worlds.gym_adapter:becca/reach-v0")``
imports it on the fly. Worlds with a prefix (``dmc:``, ``gym:``) are not registered
but work directly: ``BeccaEnv("dmc:reacher-easy")``.

- observation space: ``Box(0, 1, (n_observations,), float32)``, the world's observation;
- action space, by ``action_type``:

  - ``"discrete"`` (default): ``Discrete(n_actions + 1)``; 0 is no action, ``k`` issues
    the world's command ``k - 1``;
  - ``"multibinary"``: ``MultiBinary(n_actions)``, the world's action vector of zeros
    and ones;
  - ``"box"``: ``Box(0, 1, (n_actions,), float32)``, the world's action vector with
    graded elements (for SAC, TD3 and other continuous-action learners); a world reads
    an element of 0.5 as half its command;
- reward: the world's, in [-1, 1]; BECCA worlds never end on their own, so
  ``terminated`` is always False and episodes are cut by the registered time limit,
  ``max_episode_steps=1000`` (``truncated``);
- ``render_mode``: ``"rgb_array"`` only (offscreen; a ``"human"`` mode would need a
  display): the world's :meth:`~becca.World.render` frame, or for worlds that draw
  nothing the observation vector drawn as a strip of grey cells;
- ``info``: the world's :meth:`~becca.World.state`.

**Gymnasium envs as BECCA worlds.** ``worlds.make("gym:CartPole-v1")`` wraps any
registered env whose spaces are Box or Discrete (:class:`GymWorld`):

- observations: Discrete(n) one-hot (n elements); Box flattened, each element encoded
  by :class:`~worlds.continuous.BoxCode` (``bins`` population-code bins) over the
  space's bounds, or, where a bound is infinite or beyond +-1e6 (CartPole's
  velocities), over the range seen in a warm-up of ``warmup`` random-action steps
  (seeded ``warmup_seed``), widened by 10% of its span;
- actions: Discrete(n): one element per env action, the largest element above 0.5
  wins, ``default_action`` when none is above 0.5; Box: signed steps of each of
  ``magnitudes`` (fractions of the half-range) per dimension, as command levels about
  the centre (``mode="levels"``) or increments of a held command (``"increment"``),
  see :class:`~worlds.continuous.CommandActions`;
- reward: ``clip(reward_scale * (reward - reward_offset), -1, 1)``; with
  ``terminal_reward`` set, a step that terminates the episode (not a time-limit
  truncation) is rewarded ``terminal_reward`` instead. Envs whose native reward
  carries no signal once mapped this way (CartPole pays +1 on every step) have default
  mappings, :data:`REWARD_DEFAULTS` (documented in docs/ecosystem.md); an option given
  overrides its default, and ``reward_defaults=False`` turns them all off;
- episodes: when the env terminates or truncates it is reset (continuing its seeded
  generator) and :attr:`GymWorld.episodes` counts it; ``state()["terminated"]`` says
  whether the last step terminated (rather than truncated) the env's episode.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from becca.checks import check_seed
from becca.world import World
from worlds import registry
from worlds.continuous import (
    BoxCode,
    CommandActions,
    check_box_bounds,
    check_magnitudes,
    check_mode,
    map_reward,
)
from worlds.extras import missing_dependency
from worlds.options import check_option
from worlds.registry import register_prefix

from .closing import Closable

NAMESPACE = "becca"
MAX_EPISODE_STEPS = 1000
ACTION_TYPES = ("discrete", "multibinary", "box")
# Pendulum's native reward, -(angle**2 + 0.1 * speed**2 + 0.001 * torque**2), spans
# [-(pi**2 + 0.1 * 8**2 + 0.001 * 2**2), 0] = [-16.2736044, 0]; its midpoint:
_PENDULUM_HALF = 16.2736044 / 2
#: Default reward mappings of known Gymnasium envs (by the id's name, any version), so
#: that each has a learnable reward in [-1, 1]: ``GymWorld`` options; each option given
#: overrides its default. Documented, with the reason for each, in docs/ecosystem.md.
REWARD_DEFAULTS: dict[str, dict[str, float]] = {
    # +1 on every step alive: 0 per step alive, -1 for falling.
    "CartPole": {"reward_offset": 1.0, "terminal_reward": -1.0},
    # [-16.27, 0] mapped linearly onto [-1, 1]: upright and still is +1, hanging still about -0.21.
    "Pendulum": {"reward_offset": -_PENDULUM_HALF, "reward_scale": 1.0 / _PENDULUM_HALF},
    # -1 on every step until the goal: 0 per step, +1 for reaching the goal.
    "MountainCar": {"reward_offset": -1.0, "terminal_reward": 1.0},
    "Acrobot": {"reward_offset": -1.0, "terminal_reward": 1.0},
    # -0.1 * force**2 per step (in [-0.1, 0]), +100 at the goal: the goal pays +1.
    "MountainCarContinuous": {"terminal_reward": 1.0},
    # -1 a step, -100 for the cliff (back to the start, no termination), which the clip made
    # one -1: 0 a step, -1 for the cliff, +1 for the goal.
    "CliffWalking": {"reward_offset": -1.0, "reward_scale": 1.0 / 99.0, "terminal_reward": 1.0},
}
# Box bounds beyond this are treated as unbounded (Gymnasium writes "no bound" as float32's max).
UNBOUNDED = 1e6


class BeccaEnv(gymnasium.Env):
    """A BECCA world as a Gymnasium env; see the module docstring.

    Args:
        world: a registry name, e.g. ``"grid_1D"`` or ``"dmc:reacher-easy"``.
        render_mode: None or ``"rgb_array"``.
        action_type: ``"discrete"`` (Discrete(n_actions + 1), 0 = no action),
            ``"multibinary"`` (MultiBinary(n_actions)) or ``"box"`` (Box(0, 1, (n_actions,))).
        **options: the world's options, as ``registry.make(world, **options)`` takes them
            (``gymnasium.make("becca/mural-v0", n_pixels=7)``); the world checks them.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        world: str,
        render_mode: str | None = None,
        action_type: str = "discrete",
        **options: Any,
    ) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(
                f"BeccaEnv: render_mode must be None or 'rgb_array' (offscreen only), got {render_mode!r}"
            )
        if action_type not in ACTION_TYPES:
            raise ValueError(
                f"BeccaEnv: action_type must be one of {', '.join(ACTION_TYPES)}, got {action_type!r}"
            )
        self.world = registry.make(world, **options)
        self.render_mode = render_mode
        self.action_type = action_type
        n = self.world.n_actions
        self.observation_space = spaces.Box(0.0, 1.0, (self.world.n_observations,), np.float32)
        self.action_space = {
            "discrete": lambda: spaces.Discrete(n + 1),
            "multibinary": lambda: spaces.MultiBinary(n),
            "box": lambda: spaces.Box(0.0, 1.0, (n,), np.float32),
        }[action_type]()
        if self.world.timestep:
            self.metadata = {
                **self.metadata,
                "render_fps": max(1, round(1.0 / self.world.timestep)),
            }
        self._commands = np.eye(n + 1, n, k=-1)  # row 0: no action; row k: command k - 1
        self._observation = np.zeros(self.world.n_observations)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._observation = self.world.reset(seed=int(self.np_random.integers(2**31)))
        return self._observation.astype(np.float32), self.world.state()

    def step(self, action):
        if self.action_type == "discrete":
            if not self.action_space.contains(action):
                raise ValueError(
                    f"BeccaEnv({self.world.name!r}): action must be an integer in [0, {self.action_space.n}), got {action!r}"
                )
            vector = self._commands[int(action)]
        elif self.action_type == "multibinary":
            vector = np.asarray(action, dtype=np.float64)
            if vector.shape != (self.world.n_actions,) or not np.isin(vector, (0.0, 1.0)).all():
                raise ValueError(
                    f"BeccaEnv({self.world.name!r}): action must be {self.world.n_actions} zeros and ones, got {action!r}"
                )
        else:
            vector = np.asarray(action, dtype=np.float64)
            if vector.shape != (self.world.n_actions,) or not (
                np.isfinite(vector).all() and (vector >= 0).all() and (vector <= 1).all()
            ):
                raise ValueError(
                    f"BeccaEnv({self.world.name!r}): action must be {self.world.n_actions} numbers in [0, 1], got {action!r}"
                )
        self._observation, reward = self.world.step(vector)
        return self._observation.astype(np.float32), float(reward), False, False, self.world.state()

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        frame = self.world.render()
        if frame is None:
            frame = observation_strip(self._observation)
        return frame

    def close(self) -> None:
        self.world.close()


def observation_strip(observation: np.ndarray, cell: int = 8) -> np.ndarray:
    """An observation vector (values in [0, 1]) drawn as a row of grey cells, uint8 (cell, cell * n, 3)."""
    grey = np.round(np.clip(np.asarray(observation, dtype=np.float64), 0.0, 1.0) * 255).astype(
        np.uint8
    )
    return np.repeat(np.repeat(grey[None, :, None], cell, axis=0), cell, axis=1).repeat(3, axis=2)


def env_id(world: str) -> str:
    """The Gymnasium id of a registered world: ``"grid_1D"`` -> ``"becca/grid_1D-v0"``."""
    return f"{NAMESPACE}/{world}-v0"


def register_envs() -> list[str]:
    """Register every world registered so far (not the prefixes) with Gymnasium; return the ids.

    Runs on ``import worlds`` (for the built-in worlds) and again when the registry loads
    plugins and world files; safe to call again.
    """
    # The built-in modules (some may not be loaded yet when worlds imports this one), and
    # whatever else is registered by now; plugins are not loaded from here.
    for module in registry._MODULES:
        importlib.import_module(module)
    ids = []
    for entry in list(registry._REGISTRY.values()):
        ids.append(env_id(entry.name))
        if ids[-1] not in gymnasium.registry:
            gymnasium.register(
                id=ids[-1],
                entry_point="worlds.gym_adapter:BeccaEnv",
                kwargs={"world": entry.name},
                max_episode_steps=MAX_EPISODE_STEPS,
            )
    return ids


def reward_defaults_for(env: str) -> dict[str, float]:
    """The :data:`REWARD_DEFAULTS` of the Gymnasium id ``env`` (``"CartPole-v1"``), or ``{}``."""
    name = env.split(":")[-1].split("/")[-1]
    return dict(REWARD_DEFAULTS.get(name.rsplit("-v", 1)[0], {}))


@register_prefix(
    "gym", "a Gymnasium env with Box or Discrete spaces, e.g. gym:CartPole-v1, gym:Pendulum-v1"
)
class GymWorld(Closable, World):
    """A Gymnasium env as a BECCA world; see the module docstring.

    Options (validated; the error names the allowed range):
        bins: population-code bins per Box observation element, [3, 25].
        warmup: warm-up steps for unbounded Box elements, [1, 1e6].
        warmup_seed: seed of the warm-up, [0, 2**31 - 1].
        magnitudes: Box action step sizes, 1 to 6 fractions of the half-range in [0.01, 1].
        mode: Box actions as ``"levels"`` or ``"increment"``.
        default_action: the Discrete action taken when no element is above 0.5, [0, n - 1].
        reward_scale, reward_offset: the reward mapping, scale in [0.001, 1000], offset in [-1e6, 1e6];
            None (default): the env's :data:`REWARD_DEFAULTS`, else 1 and 0.
        terminal_reward: the reward in [-1, 1] of a step that terminates an episode; None
            (default): the env's :data:`REWARD_DEFAULTS`, else the mapped native reward.
        reward_defaults: False to ignore :data:`REWARD_DEFAULTS` (the native reward, mapped
            only by the options given).
        render: True to make the env with ``render_mode="rgb_array"`` so :meth:`render` returns its frames.
        env_options: keyword arguments for ``gymnasium.make``.
    """

    def __init__(
        self,
        env: str,
        *,
        bins: int = 7,
        warmup: int = 2000,
        warmup_seed: int = 0,
        magnitudes: Sequence[float] = (0.5, 1.0),
        mode: str = "levels",
        default_action: int = 0,
        reward_scale: float | None = None,
        reward_offset: float | None = None,
        terminal_reward: float | None = None,
        reward_defaults: bool = True,
        render: bool = False,
        env_options: Mapping[str, Any] | None = None,
    ) -> None:
        name = self.name = f"gym:{env}"
        given = dict(
            reward_scale=reward_scale, reward_offset=reward_offset, terminal_reward=terminal_reward
        )
        defaults = reward_defaults_for(env) if reward_defaults else {}
        reward_scale, reward_offset, terminal_reward = (
            value if value is not None else defaults.get(key) for key, value in given.items()
        )
        options = dict(
            bins=check_option(name, "bins", bins, 3, 25, integer=True),
            warmup=check_option(name, "warmup", warmup, 1, 1_000_000, integer=True),
            warmup_seed=check_option(name, "warmup_seed", warmup_seed, 0, 2**31 - 1, integer=True),
            magnitudes=check_magnitudes(name, magnitudes),
            mode=check_mode(name, mode),
            default_action=default_action,
            reward_scale=check_option(
                name, "reward_scale", 1.0 if reward_scale is None else reward_scale, 0.001, 1000.0
            ),
            reward_offset=check_option(
                name, "reward_offset", 0.0 if reward_offset is None else reward_offset, -1e6, 1e6
            ),
            terminal_reward=None
            if terminal_reward is None
            else check_option(name, "terminal_reward", terminal_reward, -1.0, 1.0),
            reward_defaults=bool(reward_defaults),
            render=bool(render),
            env_options=dict(env_options or {}),
        )
        super().__init__(**options)
        self.env = self._make_env(env, options)
        self.timestep = getattr(self.env.unwrapped, "dt", None)
        self._check_spaces()
        act = self.env.action_space
        if isinstance(act, spaces.Discrete):
            self.default_action = check_option(
                name, "default_action", default_action, 0, act.n - 1, integer=True
            )
            self.n_actions = int(act.n)
            self.commands = None
        else:
            self.commands = CommandActions(
                act.low, act.high, options["magnitudes"], options["mode"]
            )
            self.n_actions = self.commands.n_actions
        obs = self.env.observation_space
        if isinstance(obs, spaces.Discrete):
            self.code = None
            self.n_observations = int(obs.n)
        else:
            self.code = self._box_code(
                obs, options["bins"], options["warmup"], options["warmup_seed"]
            )
            self.n_observations = self.code.n_outputs
        self.reward_scale, self.reward_offset = options["reward_scale"], options["reward_offset"]
        self.terminal_reward = options["terminal_reward"]
        self.episodes = 0
        self.episode_steps = 0
        #: True when the env terminated (not truncated) at the last step.
        self.terminated = False
        self._raw = None

    def _make_env(self, env: str, options: dict[str, Any]) -> gymnasium.Env:
        if options["render"]:
            options["env_options"].setdefault("render_mode", "rgb_array")
        try:
            return gymnasium.make(env, **options["env_options"])
        except ModuleNotFoundError as error:  # the env's own dependency (imageio for MuJoCo's)
            line = missing_dependency(error, self.name)
            if line is None:
                raise
            raise ValueError(line) from None
        except gymnasium.error.Error as error:  # unknown or deprecated id, missing module
            raise ValueError(
                f"{self.name}: cannot make the Gymnasium env {env!r}: {error}"
            ) from None

    def _check_spaces(self) -> None:
        for role, space in (
            ("observation", self.env.observation_space),
            ("action", self.env.action_space),
        ):
            if not isinstance(space, (spaces.Box, spaces.Discrete)):
                raise ValueError(
                    f"{self.name}: {role} space {space} is not supported; supported spaces are Box and Discrete"
                )
        act = self.env.action_space
        if isinstance(act, spaces.Box):
            check_box_bounds(
                self.name,
                np.asarray(act.low, np.float64).ravel(),
                np.asarray(act.high, np.float64).ravel(),
            )

    def _box_code(self, space: spaces.Box, bins: int, warmup: int, seed: int) -> BoxCode:
        low = np.asarray(space.low, dtype=np.float64).ravel()
        high = np.asarray(space.high, dtype=np.float64).ravel()
        unbounded = ~(
            np.isfinite(low)
            & np.isfinite(high)
            & (np.abs(low) < UNBOUNDED)
            & (np.abs(high) < UNBOUNDED)
            & (high > low)
        )
        if unbounded.any():
            learned = BoxCode.from_samples(self._warmup_samples(warmup, seed), bins)
            low[unbounded], high[unbounded] = learned.low[unbounded], learned.high[unbounded]
        return BoxCode(low, high, bins)

    def _warmup_samples(self, steps: int, seed: int) -> np.ndarray:
        """Raw observations of ``steps`` steps of the env's own random actions."""
        self.env.action_space.seed(seed)
        observation, _ = self.env.reset(seed=seed)
        samples = [np.asarray(observation, dtype=np.float64).ravel()]
        for _ in range(steps - 1):
            observation, _, terminated, truncated, _ = self.env.step(self.env.action_space.sample())
            if terminated or truncated:
                observation, _ = self.env.reset()
            samples.append(np.asarray(observation, dtype=np.float64).ravel())
        return np.array(samples)

    def _encode(self, observation) -> np.ndarray:
        self._raw = observation
        if self.code is None:
            return np.eye(self.n_observations)[
                int(observation) - int(self.env.observation_space.start)
            ]
        return self.code.encode(observation)

    def _env_action(self, action: np.ndarray):
        if self.commands is not None:
            return (
                self.commands.apply(action)
                .astype(self.env.action_space.dtype)
                .reshape(self.env.action_space.shape)
            )
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (self.n_actions,):
            raise ValueError(
                f"{self.name}: expected an action of shape ({self.n_actions},), got {action.shape}"
            )
        best = int(np.argmax(action))
        choice = best if action[best] > 0.5 else self.default_action
        return int(self.env.action_space.start) + choice

    def reset(self, seed: int | None = None) -> np.ndarray:
        self.rng = np.random.default_rng(check_seed(seed, what=f"{self.name}.reset seed"))
        observation, _ = self.env.reset(seed=int(self.rng.integers(2**31)))
        self.env.action_space.seed(int(self.rng.integers(2**31)))
        if self.commands is not None:
            self.commands.reset()
        self.episodes = 0
        self.episode_steps = 0
        self.terminated = False
        return self._encode(observation)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        observation, reward, terminated, truncated, _ = self.env.step(self._env_action(action))
        reward = (
            self.terminal_reward
            if terminated and self.terminal_reward is not None
            else map_reward(reward, self.reward_scale, self.reward_offset)
        )
        self.episode_steps += 1
        self.terminated = bool(terminated)
        if terminated or truncated:
            self.episodes += 1
            self.episode_steps = 0
            if self.commands is not None:
                self.commands.reset()
            observation, _ = self.env.reset()
        return self._encode(observation), float(reward)

    def observation_names(self) -> list[str]:
        """``state[i]`` for a Discrete env's one-hot; ``observation[i].bin[k]`` for a Box env's bins."""
        if self.code is None:
            return [f"state[{i}]" for i in range(self.n_observations)]
        bins = self.code.code.n_bins
        return [
            f"observation[{i}].bin[{k}]" for i in range(self.code.low.size) for k in range(bins)
        ]

    def render(self) -> np.ndarray | None:
        """The env's rgb_array frame when made with ``render=True``, else None."""
        if not self.options["render"]:
            return None
        return self.env.render()

    def state(self) -> dict[str, Any]:
        raw = np.asarray(self._raw if self._raw is not None else [], dtype=np.float64).ravel()
        return {
            "episodes": self.episodes,
            "episode_step": self.episode_steps,
            "terminated": self.terminated,
            "observation": np.round(raw[:16], 5).tolist(),
        }

    def close(self) -> None:
        self.env.close()
