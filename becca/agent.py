"""The BECCA agent: the feature creator and the reinforcement learner, joined.

At each step the agent senses the observation concatenated with its own previous
action (for the mural task 50 + 8 = 58 elements), the feature creator turns that
into feature activity, and the reinforcement learner turns feature activity and
reward into the next action. The general learner also sees each observation element as a
primitive feature, beside the created ones, so it can act before any group has formed; the
paper's learner sees created features only.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from . import persistence
from .checks import check_scalar, check_vector
from .config import Config
from .feature_creator import FeatureCreator
from .general_learner import GeneralLearner
from .learner import IDLE, Learner
from .paper_learner import PaperLearner


def make_learner(
    n_features: int, n_actions: int, config: Config, rng: np.random.Generator
) -> Learner:
    """The learner ``config.learner`` names: ``"general"`` (:class:`GeneralLearner`) or
    ``"paper"`` (:class:`PaperLearner`), made once."""
    kind = {"general": GeneralLearner, "paper": PaperLearner}[config.learner]
    return kind(n_features, n_actions, config, rng)


def agent_generator(seed: int | None) -> np.random.Generator:
    """The random generator of an agent (BECCA or a baseline) seeded with ``seed``.

    Derived through a spawn key so that an agent and a world given the same seed
    draw unrelated streams: ``default_rng(s)`` on both sides would correlate the
    agent's choices with the world's draws.
    """
    return np.random.default_rng(
        None if seed is None else np.random.SeedSequence(seed, spawn_key=(1,))
    )


class Agent:
    """A BECCA agent for a world with ``n_observations`` inputs and ``n_actions`` actions.

    Args:
        n_observations: length of the observation vector, every element in [0, 1].
        n_actions: length of the action vector the agent answers with.
        config: thresholds, rates and caps (:class:`becca.Config`; default ``Config()``,
            the paper's version is ``Config.paper()``).
        seed: seed of the agent's random generator (exploration, tie-breaking). The
            same seed and the same inputs give the same actions, bit for bit.
    """

    def __init__(
        self,
        n_observations: int,
        n_actions: int,
        *,
        config: Config | None = None,
        seed: int | None = None,
    ) -> None:
        for name, value in (("n_observations", n_observations), ("n_actions", n_actions)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"Agent: {name} must be a positive integer, got {value!r}")
        if config is not None and not isinstance(config, Config):
            raise ValueError(f"Agent: config must be a becca.Config, got {type(config).__name__}")
        self.n_observations = int(n_observations)
        self.n_actions = int(n_actions)
        self.config = config or Config()
        self.seed = seed
        self.rng = agent_generator(seed)
        self.feature_creator = FeatureCreator(self.n_observations + self.n_actions, self.config)
        general = self.config.learner == "general"
        primitive = self.n_observations if general else 0
        self._primitive = primitive
        self._attends_to_action_features = not general
        self.learner = make_learner(
            primitive + self.config.max_features, self.n_actions, self.config, self.rng
        )
        self.learner.set_primitive(primitive)
        self.action = np.zeros(self.n_actions)
        self.steps = 0
        self.trained_in: dict[str, Any] | None = None
        """The world the agent last ran in (name, n_observations, n_actions; set by
        :func:`becca.run`), recorded in its saved file."""
        self.world_state: dict[str, np.ndarray] | None = None
        """The world snapshot saved beside the agent (set by :meth:`load`), or None."""

    def step(self, observation, reward) -> np.ndarray:
        """Sense ``observation`` (n_observations,) in [0, 1] and ``reward`` in [-1, 1]; return the action.

        The action is a float array of shape (n_actions,) in [0, 1]: one element at 1
        (one action) or all zeros (no action). Bad input raises ``ValueError`` naming
        the element and what was expected, and leaves the agent unchanged.
        """
        observation = check_vector(observation, self.n_observations, what="Agent.step observation")
        reward = check_scalar(reward, what="Agent.step reward")
        sensed = np.concatenate([observation, self.action])
        activity = self.feature_creator.step(sensed)
        features = np.concatenate([observation, activity]) if self._primitive else activity
        choice = self.learner.step(features, reward, self._attendable())
        self.action = np.zeros(self.n_actions)
        if choice != IDLE:
            self.action[choice] = 1.0
        self.steps += 1
        return self.action.copy()

    def _attendable(self) -> np.ndarray | None:
        """Which of the learner's features attention may pick (None: all of them, the paper).

        The general learner leaves out a created feature whose group takes in the agent's
        previous action, directly or through a lower feature: within such a group
        winner-take-all makes every feature's activity depend on that action, so attending to
        it would split each world state by the action that led there.
        """
        if self._attends_to_action_features:
            return None
        fc = self.feature_creator
        key = (fc.n_groups, fc.n_features)
        if getattr(self, "_attendable_key", None) != key:
            action_inputs = np.zeros(fc.n_inputs, dtype=bool)
            action_inputs[self.n_observations : fc.n_sensed] = True
            for g, members in enumerate(fc.groups):  # a group's members are in earlier groups
                own = np.flatnonzero(fc.feature_group[: fc.n_features] == g)
                action_inputs[fc.n_sensed + own] = action_inputs[members].any()
            keep = ~action_inputs
            primitive = keep[: self.n_observations] if self._primitive else np.zeros(0, dtype=bool)
            self._attendable_mask = np.concatenate([primitive, keep[fc.n_sensed :]])
            self._attendable_key = key
        return self._attendable_mask

    # --- Introspection ----------------------------------------------------------------------------

    @property
    def n_groups(self) -> int:
        return self.feature_creator.n_groups

    @property
    def n_features(self) -> int:
        return self.feature_creator.n_features

    @property
    def n_pairs(self) -> int:
        return self.learner.n_pairs

    @property
    def groups(self) -> list[np.ndarray]:
        """Each group as the indices of its inputs (observation, then previous action, then features)."""
        return [g.copy() for g in self.feature_creator.groups]

    def feature_vectors(self) -> list[np.ndarray]:
        """Each created feature as a vector over the agent's inputs: observation ++ previous action ++ lower features."""
        return list(self.feature_creator.feature_vectors())

    @property
    def feature_activity(self) -> np.ndarray:
        """The modified (winner-take-all) activity of each created feature at the last step."""
        return self.feature_creator.modified_activity.copy()

    @property
    def attended_feature(self) -> int | None:
        """The created feature attended at the last step, or None (nothing, or a primitive input)."""
        k = self.learner.attended
        if k is None or k < self._primitive:
            return None
        return k - self._primitive

    @property
    def attended_input(self) -> int | None:
        """What the learner attended at the last step, as an index into its features
        (observation elements first when the config gives it primitives)."""
        return self.learner.attended

    @property
    def working_memory(self) -> np.ndarray:
        return self.learner.working_memory[: self._primitive + self.n_features].copy()

    def expected_reward_per_feature(self) -> np.ndarray:
        """The reward map's entry for each created feature: the reward the agent expects when it is active."""
        return self.learner.reward_map[self._primitive : self._primitive + self.n_features].copy()

    def model_pairs(self) -> dict[str, np.ndarray]:
        """The model: per pair its cause's action (-1 for none), the cause's working-memory part,
        its effect (index into the learner's features), its count and (value planner) value."""
        model = self.learner.model
        n, width = model.n_pairs, self._primitive + self.n_features
        return {
            "action": model.cause_action[:n].copy(),
            "cause": model.cause_working_memory[:width, :n].T.astype(np.float64),
            "effect": model.effect[:n].copy(),
            "count": model.count[:n].copy(),
            "value": model.value[:n].copy(),
        }

    def relevance(self) -> dict[str, np.ndarray]:
        """How much each input counts in the learner's contexts, and why.

        Returns a dict of arrays: ``observation`` (n_observations,) and ``features``
        (n_features,), each weight in [0, 1]; and ``controllable`` and ``predictive``, the
        z-scores of the two tests behind the weights (:mod:`becca.relevance`), for observations
        then features. The paper's learner counts every feature alike (weight 1) and sees no
        observation element (weight 0), and runs no tests (z-scores 0).
        """
        rl, p, nf = self.learner, self._primitive, self.n_features
        if not isinstance(rl, GeneralLearner):
            zeros = np.zeros(nf)
            return {
                "observation": np.zeros(self.n_observations),
                "features": np.ones(nf),
                "controllable": zeros,
                "predictive": zeros.copy(),
            }
        weights = rl.context_weights[: p + nf]
        observation = np.zeros(self.n_observations)
        observation[:p] = weights[:p]
        return {
            "observation": observation,
            "features": weights[p:].copy(),
            "controllable": rl.relevance.controllable[: p + nf].copy(),
            "predictive": rl.relevance.predictive[: p + nf].copy(),
        }

    def summary(self) -> dict[str, int]:
        """What the agent has built, as counts: ``steps`` taken, ``groups``, ``features`` and
        model ``pairs``. Every agent kind of :mod:`becca.baselines` has this method (with the
        counts it has); logs, tables and the command line read an agent through it."""
        return {
            "steps": self.steps,
            "groups": self.n_groups,
            "features": self.n_features,
            "pairs": self.n_pairs,
        }

    # --- Saving and loading (the file format: becca/persistence.py) -----------------------------

    def save(
        self, path: str | os.PathLike, *, world_state: dict[str, np.ndarray] | None = None
    ) -> None:
        """Write the agent to ``path`` (a .npz archive of arrays and JSON; no pickle), atomically:
        the file is written beside the target and renamed over it, so a crash mid-save
        leaves any previous file intact (see :func:`becca.files.atomic_write`).

        ``world_state`` (a world's :meth:`~becca.World.snapshot`, arrays by name) is stored
        beside the agent, so that a resumed run can continue the world where it was. The
        file also records :attr:`trained_in`, the world the agent last ran in.
        """
        persistence.save(self, path, world_state)

    @classmethod
    def load(cls, path: str | os.PathLike) -> Agent:
        """Read an agent written by :meth:`save`. It continues exactly as the saved agent would have.

        The file is checked before anything is allocated: the sizes its metadata declares
        against the format's limits (:data:`becca.persistence.LIMITS`), each array's declared
        size in the archive's directory and header against the shape the config gives it, then
        every value (finite, indices in range). Anything else raises ``ValueError`` naming the
        file and the field. A saved world snapshot is in :attr:`world_state`.
        """
        return persistence.load(cls, path)
