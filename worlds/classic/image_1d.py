"""The paper's mural task (image_1D) on a plain image array: pan a gaze until a black bar is centred.

No MuJoCo and no image files: the mural is drawn with numpy, so the task runs anywhere.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from becca.checks import check_seed, check_vector
from becca.world import World
from worlds import register
from worlds.encoders import StepActions, pixelize, with_complements
from worlds.options import accepts_renamed_options, check_option
from worlds.snapshots import Snapshots

from ..closing import Closable

# Step sizes as fractions of the mural's half-width, largest first (the original's four steps).
_STEP_FRACTIONS = (1 / 2, 1 / 4, 1 / 8, 1 / 16)


@register(
    "image_1D",
    "the paper's mural task: centre a black bar in a 5x5-pixel view (50 sensors, 8 actions)",
)
class Image1DWorld(Closable, Snapshots, World):
    """Visual servoing: pan a square field of view along a mural to centre a black bar.

    Building many pixel sensors into a few features: the reward depends on where the
    bar sits in the view. Defaults follow the later BECCA version (10% jumps, energy
    cost 0.1); set ``jump_fraction=0`` and ``energy_cost=0`` for the paper's original task.

    The mural is ``height`` x ``2 * height`` pixels, white with one black vertical
    bar ``bar_width`` of the mural wide at its centre. The field of view is the full
    height and half the width (a square); its centre, the gaze, can range over the
    middle half of the mural so the view never leaves it.

    Actions (8, StepActions order): move the gaze right by 1/2, 1/4, 1/8, 1/16 of
    the mural's half-width, then left by the same. The action vector is decoded as
    the weighted sum of these steps (one-hot = one step, zeros = stay); the step
    taken is that times a factor drawn uniformly from [1 - step_noise,
    1 + step_noise], and the gaze is clamped at the ends of its range. Then, with
    probability ``jump_fraction``, the gaze jumps to a uniformly random position.

    Observation (``2 * n_pixels**2``): the view area-averaged to ``n_pixels`` x
    ``n_pixels`` superpixels (row-major, 1 = white) followed by their complements.

    Reward: 1 while the gaze is within the central ``reward_width`` of the mural
    width, minus ``energy_cost`` x |step taken| / half-width, clipped to [-1, 1].

    Args:
        height: mural height in pixels, in [10, 2000] (width is twice it).
        bar_width: bar width as a fraction of the mural width, in [0.01, 0.5].
        n_pixels: superpixels per side of the view, in [1, min(50, height)].
        jump_fraction: probability of a random jump per step, in [0, 1].
        energy_cost: cost of a step of one half-width, in [0, 1].
        step_noise: relative step-size noise, in [0, 0.5].
        reward_width: width of the rewarded region as a fraction of the mural width, in [0.01, 0.5].
    """

    snapshot_attributes = ("gaze",)

    def snapshot_ranges(self) -> dict:
        return {"gaze": self.gaze_range}

    name = "image_1D"
    n_actions = 8

    @accepts_renamed_options
    def __init__(
        self,
        *,
        height: int = 100,
        bar_width: float = 0.2,
        n_pixels: int = 5,
        jump_fraction: float = 0.1,
        energy_cost: float = 0.1,
        step_noise: float = 0.1,
        reward_width: float = 0.125,
    ) -> None:
        height = check_option(self.name, "height", height, 10, 2000, integer=True)
        bar_width = check_option(self.name, "bar_width", bar_width, 0.01, 0.5)
        n_pixels = check_option(self.name, "n_pixels", n_pixels, 1, min(50, height), integer=True)
        jump_fraction = check_option(self.name, "jump_fraction", jump_fraction, 0.0, 1.0)
        energy_cost = check_option(self.name, "energy_cost", energy_cost, 0.0, 1.0)
        step_noise = check_option(self.name, "step_noise", step_noise, 0.0, 0.5)
        reward_width = check_option(self.name, "reward_width", reward_width, 0.01, 0.5)
        super().__init__(
            height=height,
            bar_width=bar_width,
            n_pixels=n_pixels,
            jump_fraction=jump_fraction,
            energy_cost=energy_cost,
            step_noise=step_noise,
            reward_width=reward_width,
        )
        self.height, self.width = height, 2 * height
        self.n_pixels = n_pixels
        self.jump_fraction = jump_fraction
        self.energy_cost = energy_cost
        self.step_noise = step_noise
        self.n_observations = 2 * n_pixels**2

        self.mural = np.ones((self.height, self.width))
        column_centres = np.arange(self.width) + 0.5
        self.mural[:, np.abs(column_centres - self.width / 2) < bar_width * self.width / 2] = 0.0

        self.half_width = self.width / 2
        self.centre = self.width / 2
        self.reward_half_width = reward_width * self.width / 2
        self.gaze_range = (self.height / 2, self.width - self.height / 2)
        self._actions = StepActions(tuple(f * self.half_width for f in _STEP_FRACTIONS))
        self._expert_moves = self._candidate_moves()
        self.gaze = self.centre

    # World interface ----------------------------------------------------------------------------

    def reset(self, seed: int | None = None) -> np.ndarray:
        self.rng = np.random.default_rng(check_seed(seed, what=f"{self.name}.reset seed"))
        self.gaze = float(self.rng.uniform(*self.gaze_range))
        return self._observe()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        action = check_vector(action, self.n_actions, what=f"action for world {self.name!r}")
        shift = float(self._actions.decode(action)[0]) * (
            1.0 + self.rng.uniform(-self.step_noise, self.step_noise)
        )
        self.gaze = float(np.clip(self.gaze + shift, *self.gaze_range))
        if self.rng.random() < self.jump_fraction:
            self.gaze = float(self.rng.uniform(*self.gaze_range))
        reward = float(self.in_zone) - self.energy_cost * abs(shift) / self.half_width
        return self._observe(), float(np.clip(reward, -1.0, 1.0))

    def expert_action(self) -> np.ndarray:
        """The step (or set of same-direction steps, or none) with the best one-step outlook.

        For each candidate the gaze lands uniformly in an interval set by the step
        noise; the score is the probability of landing in the rewarded region, minus
        the step's expected cost, minus (on a miss) the remaining distance to the
        centre in half-widths, so that far from the region it still closes in.
        """
        shifts, actions = self._expert_moves
        lows = self.gaze + shifts * (1 - self.step_noise * np.sign(shifts))
        highs = self.gaze + shifts * (1 + self.step_noise * np.sign(shifts))
        zone_low, zone_high = (
            self.centre - self.reward_half_width,
            self.centre + self.reward_half_width,
        )
        overlap = np.clip(np.minimum(highs, zone_high) - np.maximum(lows, zone_low), 0.0, None)
        spread = highs - lows
        inside = (lows >= zone_low) & (lows <= zone_high)
        p_hit = np.where(
            spread > 0, overlap / np.where(spread > 0, spread, 1.0), inside.astype(float)
        )
        landing = np.clip(self.gaze + shifts, *self.gaze_range)
        score = (
            p_hit
            - self.energy_cost * np.abs(shifts) / self.half_width
            - (1 - p_hit) * np.abs(landing - self.centre) / self.half_width
        )
        return actions[int(np.argmax(score))].copy()

    @property
    def in_zone(self) -> bool:
        """True while the gaze is within the rewarded region."""
        return abs(self.gaze - self.centre) <= self.reward_half_width

    def state(self) -> dict[str, Any]:
        return {"gaze": self.gaze, "gaze_fraction": self.gaze / self.width, "in_zone": self.in_zone}

    def render(self) -> np.ndarray:
        """The mural in grey with the field of view outlined in red and the rewarded region marked green along the bottom."""
        frame = np.repeat((self.mural * 255).astype(np.uint8)[:, :, None], 3, axis=2)
        zone = slice(
            int(self.centre - self.reward_half_width),
            int(np.ceil(self.centre + self.reward_half_width)),
        )
        frame[-3:, zone] = (40, 180, 60)
        left = self._view_start()
        right = left + self.height - 1
        red = (220, 30, 30)
        frame[:2, left : right + 1] = red
        frame[-2:, left : right + 1] = red
        frame[:, left : left + 2] = red
        frame[:, right - 1 : right + 1] = red
        return frame

    # Internals ----------------------------------------------------------------------------------

    def _view_start(self) -> int:
        return int(np.clip(round(self.gaze - self.height / 2), 0, self.width - self.height))

    def _observe(self) -> np.ndarray:
        left = self._view_start()
        view = self.mural[:, left : left + self.height]
        return with_complements(pixelize(view, self.n_pixels))

    def _candidate_moves(self) -> tuple[np.ndarray, np.ndarray]:
        """No step, and every non-empty set of same-direction steps: (shifts in pixels, action vectors)."""
        table = self._actions.table[:, 0]
        per_direction = len(_STEP_FRACTIONS)
        actions = [np.zeros(self.n_actions)]
        for direction in range(2):
            for bits in itertools.product((0.0, 1.0), repeat=per_direction):
                if any(bits):
                    action = np.zeros(self.n_actions)
                    action[direction * per_direction : (direction + 1) * per_direction] = bits
                    actions.append(action)
        actions = np.array(actions)
        return actions @ table, actions
