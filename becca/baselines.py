"""Baseline agents to score BECCA against: random, tabular Q-learning and a world's expert.

Each has ``step(observation, reward) -> action`` (a float vector in [0, 1]) like
:class:`becca.Agent`, so :func:`becca.run` drives any of them. :func:`make_agent`
builds one by name. Numpy only; a world is only ever met through its interface.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .agent import Agent, agent_generator
from .config import Config
from .checks import check_scalar, check_vector
from .world import World

KINDS = ("becca", "becca-paper", "random", "qlearning", "expert")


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

    def step(self, observation: np.ndarray, reward: float) -> np.ndarray:
        return _one_hot(int(self.rng.integers(self.n_actions + 1)), self.n_actions)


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
        return _one_hot(choice, self.n_actions)


class ExpertAgent:
    """Acts as the world's hand-written controller (:meth:`becca.World.expert_action`), which sees privileged state.

    The observation and reward are ignored; the action is the expert's for the
    world's current state, so the agent must be run in the world it was made with.
    """

    def __init__(self, world: World) -> None:
        if not getattr(world, "has_expert", False):
            raise ValueError(
                f"world {getattr(world, 'name', world)!r} has no expert (it does not implement expert_action)"
            )
        self.world = world

    def step(self, observation: np.ndarray, reward: float) -> np.ndarray:
        return np.asarray(self.world.expert_action(), dtype=np.float64)


def make_agent(kind: str, world: World, *, seed: int | None = None, config: Any = None):
    """Build an agent of ``kind`` sized for ``world``.

    ``kind`` is one of ``"becca"`` (:class:`becca.Agent` with ``config`` and ``seed``),
    ``"becca-paper"`` (:class:`becca.Agent` with ``Config.paper()``, the paper's version),
    ``"random"`` (:class:`RandomAgent`), ``"qlearning"`` (:class:`QLearningAgent` with
    its defaults) or ``"expert"`` (:class:`ExpertAgent`). ``config`` is used by
    ``"becca"`` only. Raises ``ValueError`` listing the kinds that exist for an
    unknown kind, and the kinds available for this world when it has no expert.
    """
    if kind not in KINDS:
        raise ValueError(f"unknown agent kind {kind!r}; known kinds: {', '.join(KINDS)}")
    if kind == "becca":
        return Agent(world.n_observations, world.n_actions, config=config, seed=seed)
    if kind == "becca-paper":
        return Agent(world.n_observations, world.n_actions, config=Config.paper(), seed=seed)
    if kind == "random":
        return RandomAgent(world.n_actions, seed=seed)
    if kind == "qlearning":
        return QLearningAgent(world.n_observations, world.n_actions, seed=seed)
    if not world.has_expert:
        usable = [k for k in KINDS if k != "expert"]
        raise ValueError(
            f"world {world.name!r} has no expert; agent kinds available for it: {', '.join(usable)}"
        )
    return ExpertAgent(world)
