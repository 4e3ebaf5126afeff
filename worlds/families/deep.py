"""A family of chains that need deep exploration (``family:deep``), after bsuite's deep_sea.

Only a long committed sequence pays, each of its moves costs a little, and any slip
starts it over, so that a learner that explores by dithering, or that trusts the
small costs it has seen, never finds the reward.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from becca.checks import check_seed, check_vector
from becca.world import World
from worlds.snapshots import Snapshots

from ..closing import Closable
from .base import Range, command, draw_parameters, variant_generator


class DeepChainWorld(Closable, Snapshots, World):
    """A chain of ``length`` states; ``length`` right moves in a row pay +1.

    In state s (0 to ``length - 1``, seen one-hot) one of the two actions is the right
    move and the other the wrong one, by a map drawn per variant (as in deep_sea, where
    no one action is always right). The right move goes on to s + 1 and costs
    ``move_cost``; from the last state it pays +1 instead and starts the chain over. The
    wrong move starts over at 0, for nothing; no action stays, for nothing. Random
    actions reach the end about once in 2^length tries; the expert earns
    ``(1 - (length - 1) * move_cost) / length`` a step.

    Observations (``length``): the state, one-hot. Actions (2).

    Parameters (drawn from ``variant`` when not given):
        length: states in the chain, 5-20.
        move_cost: reward lost on each right move but the last, 0.005-0.02.
    """

    family = "deep"
    ranges: ClassVar[dict[str, Range]] = {
        "length": (5, 20, True),
        "move_cost": (0.005, 0.02, False),
    }
    snapshot_attributes = ("position",)

    def snapshot_ranges(self) -> dict:
        return {"position": (0, self.length - 1)}

    n_actions = 2

    def __init__(self, *, variant: int = 0, **given: Any) -> None:
        p = draw_parameters(self.family, variant, self.ranges, given)
        super().__init__(**p)
        self.name = f"family:{self.family}"
        self.length, self.move_cost = p["length"], p["move_cost"]
        self.n_observations = self.length
        self.right_moves = variant_generator(p, self.family).integers(0, 2, self.length)
        self.position = 0

    def reset(self, seed: int | None = None) -> np.ndarray:
        self.rng = np.random.default_rng(check_seed(seed, what=f"{self.name}.reset seed"))
        self.position = 0
        return self._observe()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        action = check_vector(action, self.n_actions, what=f"action for world {self.name!r}")
        choice, reward = command(action), 0.0
        if choice == self.right_moves[self.position]:
            if self.position == self.length - 1:
                reward, self.position = 1.0, 0
            else:
                reward, self.position = -self.move_cost, self.position + 1
        elif choice is not None:
            self.position = 0
        return self._observe(), reward

    def expert_action(self) -> np.ndarray:
        """The right move, always."""
        return np.eye(2)[self.right_moves[self.position]]

    def state(self) -> dict[str, Any]:
        return {"position": self.position}

    def _observe(self) -> np.ndarray:
        return np.eye(self.length)[self.position]
