"""Two families of cue-and-choice worlds: cues that matter only jointly, and a cue to remember.

- :class:`JointCuesWorld` (``family:joint``): the rewarded choice is the parity of
  ``n_cues`` binary cues, so that no cue alone, and no set of fewer than all of them,
  says anything about it; coin-flip distractors beside them.
- :class:`MemoryWorld` (``family:memory``): a cue shown ``delay`` steps before the
  choice it decides, with blank steps between.

In both a choice is one of the action elements (:func:`~worlds.families.base.command`):
the right one gives +1, a wrong one -1 / (choices - 1), and no choice where one is due
-``IDLE_PENALTY``. So a guess earns 0 on average, whatever the number of choices, and
an agent that cannot tell the right choice does no better than to guess.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from becca.checks import check_seed, check_vector
from becca.world import World
from worlds.snapshots import Snapshots

from ..closing import Closable
from .base import Range, command, draw_parameters

IDLE_PENALTY = 0.1


def _choice_reward(choice: int | None, right: int, n_choices: int) -> float:
    if choice is None:
        return -IDLE_PENALTY
    return 1.0 if choice == right else -1.0 / (n_choices - 1)


class JointCuesWorld(Closable, Snapshots, World):
    """Choose between two actions by the parity of ``n_cues`` binary cues; see the module docstring.

    Each step shows a fresh draw of the cues (fair coins) and of ``n_distractors`` coin
    flips. The action taken on it is judged at once: +1 when it is ``parity XOR flip``,
    -1 for the other, -0.1 for none. Random choices earn -1/30 a step, the expert 1.

    Observations: per cue one sensor (its value) or, with ``complements``, two (its value
    and one minus it); then the distractors. Actions (2): choose 0, choose 1.

    Parameters (drawn from ``variant`` when not given):
        n_cues: cues whose parity decides, 2-3.
        n_distractors: coin-flip sensors, 0-8.
        complements: 1 to show each cue with its complement, 0 for one sensor, 0-1.
        flip: 1 to reward the opposite of the parity, 0-1.
    """

    family = "joint"
    ranges: ClassVar[dict[str, Range]] = {
        "n_cues": (2, 3, True),
        "n_distractors": (0, 8, True),
        "complements": (0, 1, True),
        "flip": (0, 1, True),
    }
    snapshot_attributes = ("cues",)
    n_actions = 2

    def __init__(self, *, variant: int = 0, **given: Any) -> None:
        p = draw_parameters(self.family, variant, self.ranges, given)
        super().__init__(**p)
        self.name = f"family:{self.family}"
        self.n_cues, self.n_distractors = p["n_cues"], p["n_distractors"]
        self.complements, self.flip = bool(p["complements"]), p["flip"]
        self.n_observations = self.n_cues * (2 if self.complements else 1) + self.n_distractors
        self.cues = np.zeros(self.n_cues, dtype=int)

    @property
    def right(self) -> int:
        """The rewarded choice for the cues shown now: their parity, flipped with ``flip``."""
        return int(self.cues.sum() + self.flip) % 2

    def reset(self, seed: int | None = None) -> np.ndarray:
        self.rng = np.random.default_rng(check_seed(seed, what=f"{self.name}.reset seed"))
        return self._draw()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        action = check_vector(action, self.n_actions, what=f"action for world {self.name!r}")
        reward = _choice_reward(command(action), self.right, 2)
        return self._draw(), reward

    def expert_action(self) -> np.ndarray:
        """The rewarded choice: +1 every step."""
        return np.eye(2)[self.right]

    def state(self) -> dict[str, Any]:
        return {"cues": self.cues.tolist(), "right": self.right}

    def _draw(self) -> np.ndarray:
        self.cues = self.rng.integers(0, 2, self.n_cues)
        shown = [self.cues, 1 - self.cues] if self.complements else [self.cues]
        shown = np.stack(shown, axis=1).ravel()
        return np.concatenate([shown, self.rng.integers(0, 2, self.n_distractors)]).astype(float)


class MemoryWorld(Closable, Snapshots, World):
    """Remember which of ``n_options`` cues was shown ``delay`` steps ago and choose it; see the module docstring.

    A trial is ``delay + 1`` steps: the cue step shows one of the ``n_options`` cue
    sensors; ``delay - 1`` blank steps show only the waiting sensor; the choice step shows
    only the choose sensor, and the action taken on it is judged: +1 for the cue's
    action, -1 / (n_options - 1) for another, -0.1 for none. Actions on the other steps do nothing and cost
    nothing. Then the next trial's cue (drawn uniformly) is shown. The expert earns
    ``1 / (delay + 1)`` a step.

    Observations (``n_options + 2``): the cue one-hot, waiting, choose.
    Actions (``n_options``): choose option i.

    Parameters (drawn from ``variant`` when not given):
        delay: steps from the cue to the choice, 1-10 (1: the choice right after the cue).
        n_options: cues and choices, 2-3.
    """

    family = "memory"
    ranges: ClassVar[dict[str, Range]] = {"delay": (1, 10, True), "n_options": (2, 3, True)}
    snapshot_attributes = ("cue", "phase")

    def __init__(self, *, variant: int = 0, **given: Any) -> None:
        p = draw_parameters(self.family, variant, self.ranges, given)
        super().__init__(**p)
        self.name = f"family:{self.family}"
        self.delay, self.n_options = p["delay"], p["n_options"]
        self.n_observations = self.n_options + 2
        self.n_actions = self.n_options
        self.cue = 0
        self.phase = 0  # steps since the cue was shown: 0 cue, 1..delay-1 blank, delay choice

    def reset(self, seed: int | None = None) -> np.ndarray:
        self.rng = np.random.default_rng(check_seed(seed, what=f"{self.name}.reset seed"))
        self.cue = int(self.rng.integers(self.n_options))
        self.phase = 0
        return self._observe()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        action = check_vector(action, self.n_actions, what=f"action for world {self.name!r}")
        reward = 0.0
        if self.phase == self.delay:
            reward = _choice_reward(command(action), self.cue, self.n_options)
            self.cue = int(self.rng.integers(self.n_options))
            self.phase = 0
        else:
            self.phase += 1
        return self._observe(), reward

    def expert_action(self) -> np.ndarray:
        """The cue's action on the choice step, nothing on the others."""
        if self.phase == self.delay:
            return np.eye(self.n_actions)[self.cue]
        return np.zeros(self.n_actions)

    def state(self) -> dict[str, Any]:
        return {"cue": self.cue, "phase": self.phase}

    def _observe(self) -> np.ndarray:
        observation = np.zeros(self.n_observations)
        if self.phase == 0:
            observation[self.cue] = 1.0
        else:
            observation[self.n_options + (1 if self.phase == self.delay else 0)] = 1.0
        return observation
