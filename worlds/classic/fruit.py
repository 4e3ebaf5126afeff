"""The fruit world of the classic BECCA suite: eat or discard a fruit judged by size and colour together."""

from __future__ import annotations

from typing import Any

import numpy as np

from becca.checks import check_seed, check_vector
from becca.world import World
from worlds import register
from worlds.options import check_option
from worlds.snapshots import Snapshots

from ..closing import Closable


class FruitWorld(Closable, Snapshots, World):
    """A fruit is presented; the agent eats it or discards it.

    Sensors (4, each 0 or 1): [large, small, yellow, purple]. A large yellow fruit
    (ripe peach) and a small purple one (ripe plum) are good to eat; a large purple
    (rotten peach) and a small yellow one (unripe plum) are not. Neither size nor
    colour alone says which: the agent needs their conjunction, an XOR.

    Actions (2): [eat, discard]; an element > 0.5 issues it. Eating a good fruit or
    discarding a bad one gives +1, the opposite -``wrong_penalty``, issuing both
    counts as wrong, and doing nothing gives -``idle_penalty`` and keeps the same
    fruit. After a choice a new fruit is drawn at random and the observation shows it.

    Args:
        wrong_penalty: punishment for a wrong choice, in [0, 1] (0.9 in the original).
        idle_penalty: punishment for doing nothing, in [0, 1] (0.1 in the original).
    """

    snapshot_attributes = ("large", "yellow")

    name = "fruit"
    n_observations = 4
    n_actions = 2

    def __init__(self, *, wrong_penalty: float = 0.9, idle_penalty: float = 0.1) -> None:
        wrong_penalty = check_option(self.name, "wrong_penalty", wrong_penalty, 0.0, 1.0)
        idle_penalty = check_option(self.name, "idle_penalty", idle_penalty, 0.0, 1.0)
        super().__init__(wrong_penalty=wrong_penalty, idle_penalty=idle_penalty)
        self.wrong_penalty = wrong_penalty
        self.idle_penalty = idle_penalty
        self.large = True
        self.yellow = True

    @property
    def edible(self) -> bool:
        return self.large == self.yellow

    def reset(self, seed: int | None = None) -> np.ndarray:
        self.rng = np.random.default_rng(check_seed(seed, what=f"{self.name}.reset seed"))
        self._draw()
        return self._observe()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        action = check_vector(action, self.n_actions, what=f"action for world {self.name!r}")
        eat, discard = bool(action[0] > 0.5), bool(action[1] > 0.5)
        if not (eat or discard):
            return self._observe(), -self.idle_penalty
        right = (eat != discard) and (eat == self.edible)
        self._draw()
        return self._observe(), 1.0 if right else -self.wrong_penalty

    def expert_action(self) -> np.ndarray:
        """Eat a good fruit, discard a bad one: +1 at every step."""
        return np.array([1.0, 0.0]) if self.edible else np.array([0.0, 1.0])

    def state(self) -> dict[str, Any]:
        return {"large": self.large, "yellow": self.yellow, "edible": self.edible}

    def _draw(self) -> None:
        self.large, self.yellow = (bool(b) for b in self.rng.integers(0, 2, size=2))

    def _observe(self) -> np.ndarray:
        return np.array([self.large, not self.large, self.yellow, not self.yellow], dtype=float)


@register("fruit", "eat or discard a fruit by size and colour together (XOR-like)")
def fruit(*, wrong_penalty: float = 0.9, idle_penalty: float = 0.1) -> FruitWorld:
    """Feature creation: only the conjunction of size and colour predicts reward. Best mean reward 1."""
    return FruitWorld(wrong_penalty=wrong_penalty, idle_penalty=idle_penalty)
