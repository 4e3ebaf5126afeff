"""A family of control tasks read from raw continuous state (``family:continuous``).

A point in the unit cube of 1-3 dimensions is driven to a target box; the agent sees
each coordinate as one input in [0, 1], with no one-hot or population code, so that
what it learns in one state must carry over to its neighbours by itself.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from becca.checks import check_seed, check_vector
from becca.world import World
from worlds.snapshots import Snapshots

from ..closing import Closable
from .base import Range, command, draw_parameters, variant_generator


class PointWorld(Closable, Snapshots, World):
    """Drive a point in [0, 1]^``dimension`` into a target box and keep it there.

    Actions (``2 * dimension``): per axis, a step of ``step`` up, then down (the first
    pressed element counts; none stays). The point stops at the walls. Then, with
    probability ``jump_fraction``, it jumps to a uniformly random place. The reward is 1
    while every coordinate is within ``radius`` of the target's (a box, drawn per
    variant inside the cube), else 0, less ``energy_cost`` for a step taken. The expert
    steps towards the box along the axis farthest out of it and rests inside.

    Observations (``dimension``): the coordinates, each in [0, 1].

    Parameters (drawn from ``variant`` when not given):
        dimension: coordinates, 1-3.
        step: length of a move, 0.03-0.1.
        radius: half the side of the target box, 0.1-0.2.
        jump_fraction: probability of a random jump per step, 0.02-0.1.
        energy_cost: reward lost per move, 0.005-0.02.
    """

    family = "continuous"
    ranges: ClassVar[dict[str, Range]] = {
        "dimension": (1, 3, True),
        "step": (0.03, 0.1, False),
        "radius": (0.1, 0.2, False),
        "jump_fraction": (0.02, 0.1, False),
        "energy_cost": (0.005, 0.02, False),
    }
    snapshot_attributes = ("position",)

    def snapshot_ranges(self) -> dict:
        return {"position": (0.0, 1.0)}

    def __init__(self, *, variant: int = 0, **given: Any) -> None:
        p = draw_parameters(self.family, variant, self.ranges, given)
        super().__init__(**p)
        self.name = f"family:{self.family}"
        self.dimension, self.step_size, self.radius = p["dimension"], p["step"], p["radius"]
        self.jump_fraction, self.energy_cost = p["jump_fraction"], p["energy_cost"]
        self.n_observations = self.dimension
        self.n_actions = 2 * self.dimension
        self.target = variant_generator(p, self.family).uniform(
            self.radius, 1.0 - self.radius, self.dimension
        )
        self.position = np.full(self.dimension, 0.5)

    def reset(self, seed: int | None = None) -> np.ndarray:
        self.rng = np.random.default_rng(check_seed(seed, what=f"{self.name}.reset seed"))
        self.position = self.rng.uniform(0.0, 1.0, self.dimension)
        return self.position.copy()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        action = check_vector(action, self.n_actions, what=f"action for world {self.name!r}")
        choice = command(action)
        cost = 0.0
        if choice is not None:
            axis, sign = divmod(choice, 2)
            self.position[axis] = np.clip(
                self.position[axis] + (-self.step_size if sign else self.step_size), 0.0, 1.0
            )
            cost = self.energy_cost
        if self.rng.random() < self.jump_fraction:
            self.position = self.rng.uniform(0.0, 1.0, self.dimension)
        reward = (1.0 if self.inside else 0.0) - cost
        return self.position.copy(), reward

    @property
    def inside(self) -> bool:
        """Whether the point is in the target box."""
        return bool(np.all(np.abs(self.position - self.target) <= self.radius))

    def expert_action(self) -> np.ndarray:
        """Nothing inside the box; outside, a step towards it on the axis farthest out."""
        action = np.zeros(self.n_actions)
        offset = self.target - self.position
        outside = np.abs(offset) - self.radius
        if np.all(outside <= 0):
            return action
        axis = int(np.argmax(outside))
        action[2 * axis + (0 if offset[axis] > 0 else 1)] = 1.0
        return action

    def state(self) -> dict[str, Any]:
        return {"position": self.position.tolist(), "inside": self.inside}
