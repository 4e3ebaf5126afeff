"""Baseline agents to score BECCA against: random, tabular Q-learning and a world's expert.

Each has ``step(observation, reward) -> action`` (a float vector in [0, 1]) and
``summary()`` (counts, at least ``steps``) like :class:`becca.Agent`, so :func:`becca.run`
drives any of them and logs read any of them the same way. :func:`make_agent` builds one
by its kind's name; the kinds are a registry (:func:`register_agent`, :data:`KINDS`), so
that a new kind is one registration. Numpy only; a world is only ever met through its
interface.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .agent import Agent, agent_generator
from .checks import check_scalar, check_vector
from .config import Config
from .world import World

AgentFactory = Callable[[World, "int | None", Any], Any]
"""Builds an agent of one kind for a world: ``factory(world, seed, config)``."""

_FACTORIES: dict[str, AgentFactory] = {}

KINDS = _FACTORIES.keys()
"""The registered agent kinds, in registration order (a live view of the registry)."""


def register_agent(kind: str) -> Callable[[AgentFactory], AgentFactory]:
    """Register ``factory(world, seed, config) -> agent`` as the agent kind ``kind``.

    The agent has ``step(observation, reward) -> action`` and ``summary() -> dict`` of
    counts (at least ``steps``), like the built-in kinds.

    ``config`` is what :func:`make_agent` was given (None unless the caller passed one);
    a kind that does not use it ignores it. Raises ``ValueError`` if ``kind`` is taken.
    """

    def add(factory: AgentFactory) -> AgentFactory:
        if kind in _FACTORIES:
            raise ValueError(f"agent kind {kind!r} is already registered")
        _FACTORIES[kind] = factory
        return factory

    return add


def _check_count(owner: str, option: str, value, low: int, high: int | None = None) -> int:
    """``value`` as an int in [low, high]; ``ValueError`` naming ``owner``'s ``option`` and the range otherwise."""
    allowed = f"[{low}, {high}]" if high is not None else f">= {low}"
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{owner} option {option!r}: expected an integer {allowed}, got {value!r}")
    if value < low or (high is not None and value > high):
        raise ValueError(
            f"{owner} option {option!r}: got {value!r}, outside the allowed range {allowed}"
        )
    return int(value)


def _one_hot(choice: int, n_actions: int) -> np.ndarray:
    """Action vector for choice ``choice`` in [0, n_actions]: one-hot, or all zeros for ``n_actions`` ("no action")."""
    action = np.zeros(n_actions)
    if choice < n_actions:
        action[choice] = 1.0
    return action


class RandomAgent:
    """Issues one action at a time chosen uniformly, or none.

    Each step picks uniformly among the ``n_actions + 1`` choices "action i alone"
    and "no action": each action has probability ``1 / (n_actions + 1)`` and doing
    nothing has the same probability. Deterministic under ``seed``.
    """

    def __init__(self, n_actions: int, seed: int | None = None) -> None:
        self.n_actions = _check_count("RandomAgent", "n_actions", n_actions, 1)
        self.rng = agent_generator(seed)
        self.steps = 0

    def step(self, observation: np.ndarray, reward: float) -> np.ndarray:
        self.steps += 1
        return _one_hot(int(self.rng.integers(self.n_actions + 1)), self.n_actions)

    def summary(self) -> dict[str, int]:
        """``steps`` taken (a random agent builds nothing)."""
        return {"steps": self.steps}


class QLearningAgent:
    """Tabular Q-learning with epsilon-greedy exploration: the textbook agent one tries first.

    The state is the tuple of per-element bin indices of the observation (each
    element in [0, 1] cut into ``bins`` equal bins); the table grows as states are
    met, with every value starting at 0. The choices are the ``n_actions`` one-hot
    actions and "no action" (all zeros). At each step the reward is credited to the
    previous state and choice with the one-step update
    ``Q[s, a] += learning_rate * (reward + discount * max Q[s'] - Q[s, a])``; then,
    with probability ``epsilon`` a uniformly random choice is made, otherwise the
    best-valued one (ties broken at random). Deterministic under ``seed``.

    Args:
        n_observations: length of the observation vector (>= 1).
        n_actions: length of the action vector (>= 1).
        seed: seed of the exploration and tie-breaking generator.
        learning_rate: step size of the update, in (0, 1]; default 0.1.
        discount: weight of the next state's value, in [0, 1); default 0.9.
        epsilon: fraction of random choices, in [0, 1]; default 0.1.
        bins: bins per observation element, in [2, 256]; default 4.
    """

    def __init__(
        self,
        n_observations: int,
        n_actions: int,
        *,
        seed: int | None = None,
        learning_rate: float = 0.1,
        discount: float = 0.9,
        epsilon: float = 0.1,
        bins: int = 4,
    ) -> None:
        self.n_observations = _check_count("QLearningAgent", "n_observations", n_observations, 1)
        self.n_actions = _check_count("QLearningAgent", "n_actions", n_actions, 1)
        self.bins = _check_count("QLearningAgent", "bins", bins, 2, 256)
        self.learning_rate = check_scalar(
            learning_rate, what="QLearningAgent option 'learning_rate'", low=0.0, high=1.0
        )
        if self.learning_rate == 0.0:
            raise ValueError(
                "QLearningAgent option 'learning_rate': got 0.0, expected a number in (0, 1]"
            )
        self.discount = check_scalar(
            discount, what="QLearningAgent option 'discount'", low=0.0, high=1.0
        )
        if self.discount == 1.0:
            raise ValueError(
                "QLearningAgent option 'discount': got 1.0, expected a number in [0, 1)"
            )
        self.epsilon = check_scalar(
            epsilon, what="QLearningAgent option 'epsilon'", low=0.0, high=1.0
        )
        self.rng = agent_generator(seed)
        self.q: dict[tuple[int, ...], np.ndarray] = {}
        self._previous: tuple[tuple[int, ...], int] | None = None
        self.steps = 0

    def summary(self) -> dict[str, int]:
        """``steps`` taken."""
        return {"steps": self.steps}

    def state_key(self, observation: np.ndarray) -> tuple[int, ...]:
        """The table key of ``observation``: per-element bin indices in [0, bins - 1]."""
        return tuple(np.minimum((observation * self.bins).astype(int), self.bins - 1).tolist())

    def step(self, observation: np.ndarray, reward: float) -> np.ndarray:
        observation = check_vector(
            observation, self.n_observations, what="observation given to QLearningAgent"
        )
        reward = check_scalar(reward, what="reward given to QLearningAgent")
        state = self.state_key(observation)
        values = self.q.setdefault(state, np.zeros(self.n_actions + 1))
        if self._previous is not None:
            previous_state, previous_choice = self._previous
            target = reward + self.discount * values.max()
            row = self.q[previous_state]
            row[previous_choice] += self.learning_rate * (target - row[previous_choice])
        if self.rng.random() < self.epsilon:
            choice = int(self.rng.integers(self.n_actions + 1))
        else:
            best = np.flatnonzero(values == values.max())
            choice = int(best[self.rng.integers(best.size)])
        self._previous = (state, choice)
        self.steps += 1
        return _one_hot(choice, self.n_actions)


class ExpertAgent:
    """Acts as the world's hand-written controller (:meth:`becca.World.expert_action`), which sees privileged state.

    The observation and reward are ignored; the action is the expert's for the
    world's current state, so the agent must be run in the world it was made with.
    """

    def __init__(self, world: World) -> None:
        if not world.has_expert:
            raise ValueError(
                f"world {world.name!r} has no expert (it does not implement expert_action)"
            )
        self.world = world
        self.steps = 0

    def step(self, observation: np.ndarray, reward: float) -> np.ndarray:
        self.steps += 1
        return np.asarray(self.world.expert_action(), dtype=np.float64)

    def summary(self) -> dict[str, int]:
        """``steps`` taken."""
        return {"steps": self.steps}


@register_agent("becca")
def _becca(world: World, seed: int | None, config: Any) -> Agent:
    """:class:`becca.Agent` with ``config`` (default ``Config()``) and ``seed``."""
    return Agent(world.n_observations, world.n_actions, config=config, seed=seed)


@register_agent("becca-paper")
def _becca_paper(world: World, seed: int | None, config: Any) -> Agent:
    """:class:`becca.Agent` with ``Config.paper()``, the paper's version."""
    return Agent(world.n_observations, world.n_actions, config=Config.paper(), seed=seed)


@register_agent("random")
def _random(world: World, seed: int | None, config: Any) -> RandomAgent:
    return RandomAgent(world.n_actions, seed=seed)


@register_agent("qlearning")
def _qlearning(world: World, seed: int | None, config: Any) -> QLearningAgent:
    """:class:`QLearningAgent` with its defaults."""
    return QLearningAgent(world.n_observations, world.n_actions, seed=seed)


@register_agent("expert")
def _expert(world: World, seed: int | None, config: Any) -> ExpertAgent:
    if not world.has_expert:
        usable = [k for k in KINDS if k != "expert"]
        raise ValueError(
            f"world {world.name!r} has no expert; agent kinds available for it: {', '.join(usable)}"
        )
    return ExpertAgent(world)


def make_agent(kind: str, world: World, *, seed: int | None = None, config: Any = None):
    """Build an agent of ``kind`` (one of :data:`KINDS`) sized for ``world``.

    The built-in kinds: ``"becca"`` (:class:`becca.Agent` with ``config`` and ``seed``),
    ``"becca-paper"`` (:class:`becca.Agent` with ``Config.paper()``, the paper's version),
    ``"random"`` (:class:`RandomAgent`), ``"qlearning"`` (:class:`QLearningAgent` with
    its defaults) and ``"expert"`` (:class:`ExpertAgent`). ``config`` is used by
    ``"becca"`` only. Raises ``ValueError`` listing the kinds that exist for an
    unknown kind, and the kinds available for this world when it has no expert.
    """
    if kind not in _FACTORIES:
        raise ValueError(f"unknown agent kind {kind!r}; known kinds: {', '.join(KINDS)}")
    return _FACTORIES[kind](world, seed, config)
