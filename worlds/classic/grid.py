"""Grid worlds of the classic BECCA suite: a point stepping around a ring (1D) or a torus (2D).

One class, :class:`GridWorld`, holds the rules; the six registered variants
(``grid_1D``, ``grid_1D_ms``, ``grid_1D_noise``, ``grid_1D_delay``, ``grid_2D``,
``grid_2D_dc``) are factories that differ only in its arguments and defaults.
"""

from __future__ import annotations

import itertools
from collections import deque
from typing import Any

import numpy as np

from becca.checks import check_seed, check_vector
from becca.world import World
from worlds import register
from worlds.encoders import StepActions
from worlds.options import check_option
from worlds.snapshots import Snapshots

from ..closing import Closable

# Discount of the expert's value iteration: long enough a horizon that a few cheap
# steps towards a distant reward beat standing still.
_PLANNING_DISCOUNT = 0.95


class GridWorld(Closable, Snapshots, World):
    """A point on a grid of cells that wraps around at its edges (a ring in 1D, a torus in 2D).

    Each step the action moves the point by whole cells; then, with probability
    ``jump_fraction``, the point is bumped to a uniformly random cell. The reward is
    the value of the cell it ends on (``cell_values``: +1 rewarded, -1 punished, 0
    elsewhere) minus ``energy_cost`` per cell of movement commanded, clipped to
    [-1, 1], and delivered ``delay`` steps later (0 until then).

    Actions (``n_actions = 2 * len(magnitudes) * n_axes``): per axis, a step of each
    size in ``magnitudes`` in the positive direction, then in the negative direction
    (the :class:`~worlds.encoders.StepActions` order). An element > 0.5 issues its
    command; issued commands add up (so two axes can move in one step); all zeros
    stays put.

    Observations: with ``sensing="cell"`` a one-hot vector of the cell (row-major);
    with ``sensing="axes"`` a one-hot vector of each coordinate, concatenated. They
    are followed by ``n_distractors`` sensors that are independent fair coin flips
    (0 or 1) at every step.

    Args:
        name: registry name, used in logs and error messages.
        shape: cells per axis, e.g. ``(9,)`` or ``(5, 5)``.
        magnitudes: step sizes in cells, e.g. ``(1, 2, 3, 4)``.
        cell_values: maps a cell (tuple of coordinates) to its reward in [-1, 1].
        sensing: ``"cell"`` or ``"axes"``.
        energy_cost: reward subtracted per cell commanded, in [0, 1].
        jump_fraction: probability of a random jump per step, in [0, 1].
        delay: steps by which the reward is delayed, in [0, 100].
        n_distractors: number of random distractor sensors, in [0, 1000].
    """

    snapshot_attributes = ("position", "_pending")

    def snapshot_ranges(self) -> dict:
        return {"position": [(0, n - 1) for n in self.shape], "_pending": (-1, 1)}

    def __init__(
        self,
        name: str,
        *,
        shape: tuple[int, ...],
        magnitudes: tuple[int, ...],
        cell_values: dict[tuple[int, ...], float],
        sensing: str = "cell",
        energy_cost: float,
        jump_fraction: float,
        delay: int = 0,
        n_distractors: int = 0,
    ) -> None:
        energy_cost = check_option(name, "energy_cost", energy_cost, 0.0, 1.0)
        jump_fraction = check_option(name, "jump_fraction", jump_fraction, 0.0, 1.0)
        delay = check_option(name, "delay", delay, 0, 100, integer=True)
        n_distractors = check_option(name, "n_distractors", n_distractors, 0, 1000, integer=True)
        if sensing not in ("cell", "axes"):
            raise ValueError(f"{name} option 'sensing': got {sensing!r}, expected 'cell' or 'axes'")
        super().__init__(
            energy_cost=energy_cost,
            jump_fraction=jump_fraction,
            delay=delay,
            n_distractors=n_distractors,
        )
        self.name = name
        self.energy_cost = energy_cost
        self.jump_fraction = jump_fraction
        self.delay = delay
        self.n_distractors = n_distractors
        self.sensing = sensing
        self.shape = np.asarray(shape, dtype=int)
        self.n_cells = int(np.prod(self.shape))
        self.values = np.zeros(self.n_cells)
        for cell, value in cell_values.items():
            self.values[np.ravel_multi_index(cell, shape)] = value

        self._actions = StepActions(tuple(float(m) for m in magnitudes), n_axes=len(shape))
        self._effort = np.abs(self._actions.table).sum(axis=1)
        self.n_actions = self._actions.n_actions
        n_real = self.n_cells if sensing == "cell" else int(self.shape.sum())
        self.n_observations = n_real + n_distractors
        self._policy, self._policy_actions = self._plan()

        self.position = np.zeros(len(shape), dtype=int)
        self._pending: deque[float] = deque()

    # World interface ----------------------------------------------------------------------------

    def reset(self, seed: int | None = None) -> np.ndarray:
        self.rng = np.random.default_rng(check_seed(seed, what=f"{self.name}.reset seed"))
        self.position = self.rng.integers(self.shape)
        self._pending = deque([0.0] * self.delay)
        return self._observe()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        action = check_vector(action, self.n_actions, what=f"action for world {self.name!r}")
        issued = (action > 0.5).astype(float)
        move = np.rint(self._actions.decode(issued)).astype(int)
        self.position = (self.position + move) % self.shape
        if self.rng.random() < self.jump_fraction:
            self.position = self.rng.integers(self.shape)
        reward = float(
            np.clip(self.values[self.cell] - self.energy_cost * (issued @ self._effort), -1.0, 1.0)
        )
        self._pending.append(reward)
        return self._observe(), self._pending.popleft()

    def expert_action(self) -> np.ndarray:
        """The optimal action for the current cell: the policy of value iteration on the known map.

        Jumps do not depend on the action, so the best policy of the deterministic
        grid is also the best one with jumps; a delay shifts rewards but not which
        action earns them. Among equally good actions the one with the least effort wins.
        """
        return self._policy_actions[self._policy[self.cell]].copy()

    def state(self) -> dict[str, Any]:
        return {"position": self.position.tolist(), "cell_value": float(self.values[self.cell])}

    def render(self) -> np.ndarray:
        """The grid, 16 pixels per cell: rewarded cells green, punished red, others grey, the point white."""
        grid = self.shape if self.shape.size == 2 else np.array([1, self.shape[0]])
        colours = np.where(
            self.values[:, None] > 0,
            [40, 160, 60],
            np.where(self.values[:, None] < 0, [170, 40, 40], [60, 60, 60]),
        )
        colours = colours.astype(np.uint8).reshape(*grid, 3)
        colours[np.unravel_index(self.cell, grid)] = 255
        return np.repeat(np.repeat(colours, 16, axis=0), 16, axis=1)

    # Internals ----------------------------------------------------------------------------------

    @property
    def cell(self) -> int:
        """Index of the current cell, row-major."""
        return int(np.ravel_multi_index(tuple(self.position), tuple(self.shape)))

    def _observe(self) -> np.ndarray:
        if self.sensing == "cell":
            real = np.zeros(self.n_cells)
            real[self.cell] = 1.0
        else:
            real = np.concatenate([np.eye(size)[p] for size, p in zip(self.shape, self.position)])
        noise = self.rng.integers(0, 2, size=self.n_distractors).astype(float)
        return np.concatenate([real, noise])

    def _plan(self) -> tuple[np.ndarray, np.ndarray]:
        """Value iteration over the cells; returns (best move index per cell, (n_moves, n_actions) action per move)."""
        moves = self._candidate_moves()
        displacement = np.array([m[0] for m in moves])  # (n_moves, n_axes)
        effort = np.array([m[1] for m in moves])
        actions = np.array([m[2] for m in moves])
        cells = np.array(
            np.unravel_index(np.arange(self.n_cells), tuple(self.shape))
        ).T  # (n_cells, n_axes)
        landing = (cells[:, None, :] + displacement[None, :, :]) % self.shape
        following = np.ravel_multi_index(
            tuple(np.moveaxis(landing, -1, 0)), tuple(self.shape)
        )  # (n_cells, n_moves)
        gain = self.values[following] - self.energy_cost * effort[None, :]
        value = np.zeros(self.n_cells)
        for _ in range(2000):
            q = gain + _PLANNING_DISCOUNT * value[following]
            new_value = q.max(axis=1)
            if np.max(np.abs(new_value - value)) < 1e-12:
                break
            value = new_value
        # Moves are sorted by effort, so the first near-maximal one is the cheapest.
        policy = np.argmax(q >= q.max(axis=1, keepdims=True) - 1e-9, axis=1)
        return policy, actions

    def _candidate_moves(self) -> list[tuple[np.ndarray, float, np.ndarray]]:
        """Every displacement one step can make, with the least-effort command set for it, sorted by effort."""
        table = self._actions.table
        per_axis_commands = table.shape[0] // self.shape.size
        per_axis = []
        for axis in range(self.shape.size):
            rows = slice(axis * per_axis_commands, (axis + 1) * per_axis_commands)
            signed = table[rows, axis]
            best: dict[int, tuple[float, np.ndarray]] = {}
            for bits in itertools.product((0.0, 1.0), repeat=per_axis_commands):
                bits = np.array(bits)
                shift, cost = int(round(bits @ signed)), float(bits @ np.abs(signed))
                if shift not in best or cost < best[shift][0]:
                    best[shift] = (cost, bits)
            per_axis.append([(shift, cost, bits) for shift, (cost, bits) in best.items()])
        moves = [
            (
                np.array([c[0] for c in combo]),
                sum(c[1] for c in combo),
                np.concatenate([c[2] for c in combo]),
            )
            for combo in itertools.product(*per_axis)
        ]
        moves.sort(key=lambda move: move[1])
        return moves


# Registered variants ------------------------------------------------------------------------------

_LINE = {"shape": (9,), "cell_values": {(3,): 1.0, (8,): -1.0}}
_TORUS = {
    "shape": (5, 5),
    "magnitudes": (1, 2),
    "cell_values": {(1, 1): 1.0, (3, 3): 1.0, (1, 3): -1.0, (3, 1): -1.0},
}


@register("grid_1D", "9-cell ring, steps of 1-4 cells, one rewarded and one punished cell")
def grid_1d(
    *, energy_cost: float = 0.01, jump_fraction: float = 0.1, delay: int = 0, n_distractors: int = 0
) -> GridWorld:
    """Choosing the right action from a one-hot state: the rewarded cell is always one step away.

    9 cells on a ring; 8 actions (+1..+4, -1..-4 cells); cell 3 gives +1, cell 8
    gives -1; 0.01 per cell commanded; 10% random jumps. Best mean reward ~0.9.
    """
    return GridWorld(
        "grid_1D",
        magnitudes=(1, 2, 3, 4),
        **_LINE,
        energy_cost=energy_cost,
        jump_fraction=jump_fraction,
        delay=delay,
        n_distractors=n_distractors,
    )


@register("grid_1D_ms", "grid_1D with only +-1 steps (multi-step planning)")
def grid_1d_ms(
    *, energy_cost: float = 0.01, jump_fraction: float = 0.1, delay: int = 0, n_distractors: int = 0
) -> GridWorld:
    """Multi-step planning: as grid_1D but only +-1 steps, so reaching the reward takes up to 4 steps."""
    return GridWorld(
        "grid_1D_ms",
        magnitudes=(1,),
        **_LINE,
        energy_cost=energy_cost,
        jump_fraction=jump_fraction,
        delay=delay,
        n_distractors=n_distractors,
    )


@register("grid_1D_noise", "3-cell ring with +-1 steps plus 10 random distractor sensors")
def grid_1d_noise(
    *,
    energy_cost: float = 0.01,
    jump_fraction: float = 0.1,
    delay: int = 0,
    n_distractors: int = 10,
) -> GridWorld:
    """Telling informative sensors from noise: 3 real one-hot sensors and ``n_distractors`` coin flips.

    3 cells on a ring; 2 actions (+1, -1); the middle cell gives +1, the other two -1;
    0.01 per cell commanded; 10% random jumps.
    """
    return GridWorld(
        "grid_1D_noise",
        shape=(3,),
        magnitudes=(1,),
        cell_values={(0,): -1.0, (1,): 1.0, (2,): -1.0},
        energy_cost=energy_cost,
        jump_fraction=jump_fraction,
        delay=delay,
        n_distractors=n_distractors,
    )


@register("grid_1D_delay", "grid_1D with the reward arriving one step late (credit assignment)")
def grid_1d_delay(
    *, energy_cost: float = 0.01, jump_fraction: float = 0.1, delay: int = 1, n_distractors: int = 0
) -> GridWorld:
    """Credit assignment: as grid_1D but each reward arrives ``delay`` steps after the step that earned it."""
    return GridWorld(
        "grid_1D_delay",
        magnitudes=(1, 2, 3, 4),
        **_LINE,
        energy_cost=energy_cost,
        jump_fraction=jump_fraction,
        delay=delay,
        n_distractors=n_distractors,
    )


@register("grid_2D", "5x5 torus, +-1/+-2 steps per axis, two rewarded and two punished cells")
def grid_2d(
    *, energy_cost: float = 0.05, jump_fraction: float = 0.1, delay: int = 0, n_distractors: int = 0
) -> GridWorld:
    """A larger state space: 25 one-hot cells on a 5x5 torus.

    8 actions (+1, +2, -1, -2 on each axis; both axes may move in one step); cells
    (1, 1) and (3, 3) give +1, (1, 3) and (3, 1) give -1; 0.05 per cell commanded;
    10% random jumps.
    """
    return GridWorld(
        "grid_2D",
        **_TORUS,
        energy_cost=energy_cost,
        jump_fraction=jump_fraction,
        delay=delay,
        n_distractors=n_distractors,
    )


@register("grid_2D_dc", "grid_2D with row and column sensed separately (10 sensors)")
def grid_2d_dc(
    *, energy_cost: float = 0.05, jump_fraction: float = 0.1, delay: int = 0, n_distractors: int = 0
) -> GridWorld:
    """Combining sensors: as grid_2D but the row and the column are each one-hot (5 + 5 sensors).

    No single sensor tells a rewarded cell from a punished one; the agent needs
    conjunctions of a row and a column.
    """
    return GridWorld(
        "grid_2D_dc",
        **_TORUS,
        sensing="axes",
        energy_cost=energy_cost,
        jump_fraction=jump_fraction,
        delay=delay,
        n_distractors=n_distractors,
    )
