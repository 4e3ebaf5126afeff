"""Three families built on the classic worlds: delayed reward, noisy sensors, distractors.

- :class:`DelayedWorld` (``family:delayed``): a ring of cells whose reward arrives
  ``delay`` steps after the move that earned it, with random jumps;
- :class:`NoisyWorld` (``family:noise``): a ring of cells seen through Gaussian sensor
  noise;
- :class:`DistractorsWorld` (``family:distractors``): a small classic grid task with
  coin-flip and drifting sensors beside it.

The rules, and the expert (value iteration on the known map), are those of
:class:`worlds.classic.grid.GridWorld`; the distractors are those of
:class:`worlds.distracted.DistractedWorld`.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from worlds.classic.grid import GridWorld
from worlds.distracted import DistractedWorld

from .base import Range, draw_parameters, variant_generator

# The parameters every ring family draws, after its own (in this order).
RING_RANGES: dict[str, Range] = {
    "n_cells": (5, 9, True),
    "long_steps": (0, 1, True),
    "jump_fraction": (0.05, 0.2, False),
    "energy_cost": (0.01, 0.05, False),
}


class _RingFamily(GridWorld):
    """A ring of ``n_cells`` cells with one rewarded (+1) and one punished (-1) cell drawn per variant.

    As :class:`~worlds.classic.grid.GridWorld`: one-hot cell, steps of 1 (or, with
    ``long_steps``, of 1 and 2) cells each way, ``energy_cost`` per cell commanded, random
    jumps. A family adds its own parameters before :data:`RING_RANGES` and its own rules
    (:meth:`_rules`).
    """

    family = ""
    ranges: ClassVar[dict[str, Range]] = RING_RANGES

    def __init__(self, *, variant: int = 0, **given: Any) -> None:
        p = draw_parameters(self.family, variant, self.ranges, given)
        good, bad = variant_generator(p, self.family).choice(p["n_cells"], size=2, replace=False)
        super().__init__(
            f"family:{self.family}",
            shape=(p["n_cells"],),
            magnitudes=(1, 2) if p["long_steps"] else (1,),
            cell_values={(int(good),): 1.0, (int(bad),): -1.0},
            energy_cost=p["energy_cost"],
            jump_fraction=p["jump_fraction"],
            **self._rules(p),
        )
        self.options = p

    def _rules(self, p: dict[str, Any]) -> dict[str, Any]:
        """GridWorld arguments the family sets from its parameters ``p``."""
        return {}


class DelayedWorld(_RingFamily):
    """A ring whose reward comes ``delay`` steps after the step that earned it, with random jumps.

    Parameters (drawn from ``variant`` when not given):
        delay: steps from a move to its reward, 1-5.
        n_cells: cells in the ring, 5-9.
        long_steps: 1 for steps of 1 and 2 cells, 0 for 1 only, 0-1.
        jump_fraction: probability of a random jump per step, 0.05-0.2.
        energy_cost: reward lost per cell commanded, 0.01-0.05.
    """

    family = "delayed"
    ranges: ClassVar[dict[str, Range]] = {"delay": (1, 5, True), **RING_RANGES}

    def _rules(self, p: dict[str, Any]) -> dict[str, Any]:
        return {"delay": p["delay"]}


class NoisyWorld(_RingFamily):
    """A ring seen through noisy sensors: each sensor of the one-hot cell reads its value plus
    Gaussian noise of standard deviation ``noise``, clipped to [0, 1], drawn afresh every step.

    Parameters (drawn from ``variant`` when not given):
        noise: standard deviation of the sensor noise, 0.05-0.3.
        n_cells, long_steps, jump_fraction, energy_cost: as :class:`DelayedWorld`'s.
    """

    family = "noise"
    ranges: ClassVar[dict[str, Range]] = {"noise": (0.05, 0.3, False), **RING_RANGES}

    def __init__(self, *, variant: int = 0, **given: Any) -> None:
        super().__init__(variant=variant, **given)
        self.noise = self.options["noise"]

    def _observe(self) -> np.ndarray:
        clean = np.zeros(self.n_cells)
        clean[self.cell] = 1.0
        return np.clip(clean + self.rng.normal(0.0, self.noise, self.n_cells), 0.0, 1.0)


# The small tasks the distractors stand beside (classic worlds, by registry name).
TASKS = ("grid_1D_noise", "grid_1D", "grid_1D_ms")


class DistractorsWorld(DistractedWorld):
    """A small classic task with ``n_distractors`` coin-flip and drifting sensors beside it.

    The task is one of :data:`TASKS` (``grid_1D_noise`` without its own distractors: 3
    cells; ``grid_1D``: 9 cells, steps of 1-4; ``grid_1D_ms``: 9 cells, steps of 1), with
    its reward and expert. A share ``drifting`` of the distractors are random walks of
    steps ``drift_rate`` in [0, 1], the rest fair coin flips (as ``distracted:``).

    Parameters (drawn from ``variant`` when not given):
        n_distractors: distractor sensors, 4-64.
        drifting: share of them that drift, 0-1.
        drift_rate: standard deviation of a drift step, 0.005-0.05.
        task: index of the task in :data:`TASKS`, 0-2.
        jump_fraction: the task's probability of a random jump per step, 0.05-0.2.
    """

    family = "distractors"
    ranges: ClassVar[dict[str, Range]] = {
        "n_distractors": (4, 64, True),
        "drifting": (0.0, 1.0, False),
        "drift_rate": (0.005, 0.05, False),
        "task": (0, len(TASKS) - 1, True),
        "jump_fraction": (0.05, 0.2, False),
    }

    def __init__(self, *, variant: int = 0, **given: Any) -> None:
        p = draw_parameters(self.family, variant, self.ranges, given)
        n_drift = round(p["drifting"] * p["n_distractors"])
        super().__init__(
            TASKS[p["task"]],
            n_noise=p["n_distractors"] - n_drift,
            n_drift=n_drift,
            drift_rate=p["drift_rate"],
            n_distractors=0,
            jump_fraction=p["jump_fraction"],
        )
        self.name = f"family:{self.family}"
        self.options = p
