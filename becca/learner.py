"""The model-based reinforcement learner (the paper's Algorithm 2): what both compositions share.

Each step the learner attends to the most active feature (step 1), decays working memory and
adds to it (step 2), counts the transition just seen in its model of cause-effect pairs
(steps 3.1-3.7, :mod:`becca.model`), chooses an action from what the model predicts (steps
4-5.2), explores (5.3) and updates the reward map (6). Two compositions fill in steps 3-5:

- :class:`becca.paper_learner.PaperLearner` (``Config(learner="paper")``, ``Config.paper()``):
  the paper's steps as written: a cause is normalize(action + working memory), the choice is
  the action whose pairs' expected effect has the highest reward-map value, alpha of the
  steps are random.
- :class:`becca.general_learner.GeneralLearner` (``Config()``): relevance-weighted contexts,
  learned values, a coarse-coded value, the lookahead and an optimism bonus.

The agent builds the one a config names, once (:func:`becca.agent.make_learner`).

Actions are discrete: index ``a`` in 0..n_actions-1 is the one-hot action vector ``e_a``;
``IDLE`` (-1) is the all-zeros vector (no action).
"""

from __future__ import annotations

import numpy as np

from .config import Config
from .model import CauseEffectModel

IDLE = -1
WORKING_MEMORY_FLOOR = 0.01
"""Working-memory entries that decay below this are set to zero (not in the paper; chosen)."""


class Learner:
    """The state and steps both compositions share.

    Args:
        n_features: the most features it will be given (the length of the largest feature
            vector passed to ``step``); vectors may grow up to it.
        n_actions: number of discrete actions.
        config: see :class:`becca.Config`.
        rng: the generator for exploration and tie-breaking.
    """

    idle_action = False
    """Whether "no action" (IDLE) is one of the choices, beside the one-hot actions."""

    def __init__(
        self, n_features: int, n_actions: int, config: Config, rng: np.random.Generator
    ) -> None:
        self.config = config
        self.rng = rng
        self.n_features = int(n_features)
        self.n_actions = int(n_actions)
        self.model = CauseEffectModel(self.n_features, config.max_pairs)
        self.working_memory = np.zeros(self.n_features)
        self.reward_map = np.zeros(self.n_features)
        self.attended: int | None = None
        self.width = 0  # length of the feature vectors seen so far; arrays beyond it stay zero
        self.n_primitive = 0  # the first inputs are observation elements (set by the agent)
        # What the previous step left for this one.
        self.previous_action = IDLE
        self.previous_working_memory = np.zeros(self.n_features)
        self.has_previous = False
        self.last_pair: int | None = None

    @property
    def n_pairs(self) -> int:
        return self.model.n_pairs

    def set_primitive(self, n_primitive: int) -> None:
        """Tell the learner that its first ``n_primitive`` inputs are observation elements."""
        self.n_primitive = int(n_primitive)

    def _features(self, features: np.ndarray, attendable: np.ndarray | None):
        """The step's feature vector at the learner's width, and its salient (attendable) part."""
        self.width = max(self.width, features.size)
        f = np.zeros(self.width)
        f[: features.size] = features
        salient = f
        if attendable is not None:
            salient = f.copy()
            salient[: attendable.size][~attendable] = 0.0
        return f, salient

    def _remember(self, action: int) -> None:
        """Keep what the next step needs of this one."""
        self.previous_action = action
        self.previous_working_memory[: self.width] = self.working_memory[: self.width]
        self.has_previous = True

    # --- Algorithm 2, the shared steps ------------------------------------------------------------

    def attend(self, f: np.ndarray) -> int | None:
        """Step 1: the attended feature is the one with max activity; None when nothing is active.

        Ties go to the highest index, which is the most recently made (highest-level)
        feature: the paper leaves ties open.
        """
        if f.size == 0:
            return None
        k = f.size - 1 - int(f[::-1].argmax())
        return k if f[k] > 0 else None

    def decay_working_memory(self, width: int) -> np.ndarray:
        """Step 2, first half: multiply working memory by (1 - ``working_memory_decay``); entries
        below 0.01 are set to 0, which keeps it sparse. Returns the part in use."""
        self.width = max(self.width, width)
        w = self.working_memory[: self.width]
        w *= 1.0 - self.config.working_memory_decay
        if self.config.working_memory_decay < 1.0:  # at 1 nothing is left to fall below the floor
            w[w < WORKING_MEMORY_FLOOR] = 0.0
        return w

    def explore(self, action: int) -> int:
        """Step 5.3: on a fraction alpha (``exploration``) of steps, replace the action with a
        random one."""
        if self.rng.random() < self.config.exploration:
            return self.random_action()
        return action

    def random_action(self) -> int:
        """A uniformly random choice among the actions (and IDLE when ``idle_action``)."""
        low = IDLE if self.idle_action else 0
        return int(self.rng.integers(low, self.n_actions))

    def update_reward_map(self, f: np.ndarray, reward: float) -> None:
        """Step 6: move each feature's entry of the reward map toward the reward, in proportion
        to its activity."""
        r = self.reward_map[: f.size]
        r += self.config.reward_rate * f * (reward - r)

    # --- Saving -----------------------------------------------------------------------------------

    def state_arrays(self) -> dict[str, np.ndarray]:
        arrays = self.model.state_arrays()
        arrays.update(
            working_memory=self.working_memory,
            reward_map=self.reward_map,
            previous_working_memory=self.previous_working_memory,
            scalars=np.array(
                [
                    self.previous_action,
                    int(self.has_previous),
                    -1 if self.attended is None else self.attended,
                    -1 if self.last_pair is None else self.last_pair,
                    self.width,
                ]
            ),
        )
        return arrays

    def load_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        if arrays["working_memory"].shape != (self.n_features,):
            raise ValueError(
                f"learner state does not fit: working memory {arrays['working_memory'].shape}, "
                f"expected ({self.n_features},)"
            )
        self.model.load_arrays(arrays)
        self.working_memory = np.array(arrays["working_memory"], dtype=np.float64)
        self.reward_map = np.array(arrays["reward_map"], dtype=np.float64)
        self.previous_working_memory = np.array(arrays["previous_working_memory"], dtype=np.float64)
        previous_action, has_previous, attended, last_pair, self.width = (
            int(v) for v in arrays["scalars"]
        )
        self.previous_action, self.has_previous = previous_action, bool(has_previous)
        self.attended = None if attended < 0 else attended
        self.last_pair = None if last_pair < 0 else last_pair
