"""Harder versions of any world: ``worlds.make("distracted:mural", n_noise=32, n_drift=8)``.

A learner should be judged on more than the worlds it was tuned on. This wrapper adds
to the observation of any registered world what a real robot's sensors bring and a
task does not need:

- ``n_noise`` coin flips, drawn fresh at every step (0 or 1);
- ``n_drift`` drifting sensors, each a random walk in [0, 1] (steps of standard
  deviation ``drift_rate``, reflected at the ends) that nothing the agent does changes;
- ``offset_drift``: a slowly drifting offset, the same for every element of the
  wrapped world's observation (a random walk of steps ``drift_rate`` in
  [-offset_drift, offset_drift]), added and clipped to [0, 1], like lighting that changes.

The wrapped world's actions, reward and expert are unchanged, so scores compare
directly with the plain world's. Observation: the wrapped world's (with the offset),
then the coin flips, then the drifting sensors. Every other option goes to the
wrapped world.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from becca.world import World
from worlds import make, register_prefix
from worlds.options import check_option

from .closing import Closable


@register_prefix(
    "distracted", "any world with coin-flip and drifting sensors added, e.g. distracted:mural"
)
class DistractedWorld(Closable, World):
    """The world ``rest`` with distractor sensors; see the module docstring.

    Options:
        n_noise: coin-flip sensors, [0, 10000] (default 16).
        n_drift: drifting sensors, [0, 10000] (default 8).
        drift_rate: standard deviation of each drift step, [0, 1] (default 0.01).
        offset_drift: largest offset of the wrapped observation, [0, 0.5] (default 0: none).
        Any other option is the wrapped world's.
    """

    def __init__(
        self,
        rest: str,
        *,
        n_noise: int = 16,
        n_drift: int = 8,
        drift_rate: float = 0.01,
        offset_drift: float = 0.0,
        **options: Any,
    ) -> None:
        name = f"distracted:{rest}"
        own = {
            "n_noise": check_option(name, "n_noise", n_noise, 0, 10_000, integer=True),
            "n_drift": check_option(name, "n_drift", n_drift, 0, 10_000, integer=True),
            "drift_rate": check_option(name, "drift_rate", drift_rate, 0.0, 1.0),
            "offset_drift": check_option(name, "offset_drift", offset_drift, 0.0, 0.5),
        }
        self.inner = make(rest, **options)
        super().__init__(**own, **options)
        self.name = name
        self.n_noise, self.n_drift = own["n_noise"], own["n_drift"]
        self.drift_rate, self.offset_drift = own["drift_rate"], own["offset_drift"]
        self.n_observations = self.inner.n_observations + self.n_noise + self.n_drift
        self.n_actions = self.inner.n_actions
        self.timestep = self.inner.timestep
        self.reward_band = self.inner.reward_band
        self.drift = np.full(self.n_drift, 0.5)
        self.offset = 0.0

    def reset(self, seed: int | None = None) -> np.ndarray:
        inner_seed = None if seed is None else np.random.SeedSequence(seed).generate_state(1)[0]
        observation = self.inner.reset(None if seed is None else int(inner_seed))
        self.rng = np.random.default_rng(
            None if seed is None else np.random.SeedSequence(seed, spawn_key=(7,))
        )
        self.drift = self.rng.uniform(0.0, 1.0, self.n_drift)
        self.offset = 0.0
        return self._observe(observation)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float]:
        observation, reward = self.inner.step(action)
        self.drift = _reflect(
            self.drift + self.rng.normal(0.0, self.drift_rate, self.n_drift), 0.0, 1.0
        )
        if self.offset_drift:
            self.offset = float(
                _reflect(
                    self.offset + self.rng.normal(0.0, self.drift_rate),
                    -self.offset_drift,
                    self.offset_drift,
                )
            )
        return self._observe(observation), reward

    def _observe(self, observation: np.ndarray) -> np.ndarray:
        shifted = np.clip(observation + self.offset, 0.0, 1.0) if self.offset else observation
        noise = self.rng.integers(0, 2, self.n_noise).astype(float)
        return np.concatenate([shifted, noise, self.drift])

    def expert_action(self) -> np.ndarray:
        return self.inner.expert_action()

    @property
    def has_expert(self) -> bool:
        return self.inner.has_expert

    def state(self) -> dict[str, Any]:
        return {**self.inner.state(), "offset": self.offset}

    def render(self) -> np.ndarray | None:
        return self.inner.render()

    def pixel_view(self) -> np.ndarray | None:
        return self.inner.pixel_view()

    def close(self) -> None:
        self.inner.close()


def _reflect(x, low: float, high: float):
    """``x`` folded back into [low, high] at both ends (for steps shorter than the interval)."""
    x = np.where(x < low, 2 * low - x, x)
    return np.where(x > high, 2 * high - x, x)
