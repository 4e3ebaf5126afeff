"""Encoders for worlds made from continuous control environments (dm_control, Gymnasium).

Built on :mod:`worlds.encoders`; shared by :mod:`worlds.dmc` and :mod:`worlds.gym_adapter`:

- :class:`BoxCode`: a vector whose element i lies in [low[i], high[i]] encoded as
  ``bins`` overlapping bins per element (one :class:`~worlds.encoders.PopulationCode`),
  with the ranges given or learned from warm-up samples (:meth:`BoxCode.from_samples`).
- :class:`CommandActions`: a Box of actuator commands driven by discrete actions, each
  dimension getting signed steps of several sizes (:class:`~worlds.encoders.StepActions`),
  either as increments of a held command or as command levels about the centre.
- :func:`map_reward`: a native reward mapped into [-1, 1] by a documented affine scaling.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from worlds.encoders import PopulationCode, StepActions
from worlds.options import check_option

MODES = ("levels", "increment")


class BoxCode:
    """Encode vectors of ``len(low)`` elements as ``bins`` population-code bins per element.

    Element i is scaled from [low[i], high[i]] to [0, 1] and encoded by
    ``PopulationCode(0, 1, bins)``; values outside the range saturate the end bins.
    The output, of length ``len(low) * bins``, lists the bins of element 0, then of
    element 1, and so on.
    """

    def __init__(self, low: Sequence[float], high: Sequence[float], bins: int) -> None:
        self.low = np.asarray(low, dtype=np.float64).ravel()
        self.high = np.asarray(high, dtype=np.float64).ravel()
        if self.low.shape != self.high.shape:
            raise ValueError(
                f"BoxCode: low and high differ in length ({self.low.size} and {self.high.size})"
            )
        bad = ~(np.isfinite(self.low) & np.isfinite(self.high) & (self.high > self.low))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"BoxCode: element {i} needs a finite range with low < high, got [{self.low[i]}, {self.high[i]}]"
            )
        self.code = PopulationCode(0.0, 1.0, int(bins))
        self.n_outputs = self.low.size * self.code.n_bins

    @classmethod
    def from_samples(cls, samples: np.ndarray, bins: int, margin: float = 0.1) -> BoxCode:
        """A code whose ranges span ``samples`` (shape (n, elements)), widened by ``margin`` of each span on both sides.

        An element that never varied gets the range [value - 1, value + 1].
        """
        samples = np.asarray(samples, dtype=np.float64)
        low, high = samples.min(axis=0), samples.max(axis=0)
        span = high - low
        flat = span <= 1e-9 * np.maximum(1.0, np.abs(high))
        pad = np.where(flat, 1.0, margin * span)
        return cls(low - pad, high + pad, bins)

    def fractions(self, values: np.ndarray) -> np.ndarray:
        """``values`` scaled from their ranges to [0, 1] (clipped)."""
        return np.clip(
            (np.asarray(values, dtype=np.float64).ravel() - self.low) / (self.high - self.low),
            0.0,
            1.0,
        )

    def encode(self, values: np.ndarray) -> np.ndarray:
        return self.code.encode(self.fractions(values)).ravel()

    def decode(self, code: np.ndarray) -> np.ndarray:
        """The values a code stands for (within the ranges)."""
        fractions = self.code.decode(
            np.asarray(code, dtype=np.float64).reshape(self.low.size, self.code.n_bins)
        )
        return self.low + fractions * (self.high - self.low)


class CommandActions:
    """Discrete actions driving a Box of commands with bounds [low, high] per dimension.

    Per dimension, the actions are signed steps of each of ``magnitudes`` (fractions of
    the dimension's half-range, (0, 1]), ordered as in :class:`StepActions`:
    ``[+m1, +m2, ..., -m1, -m2, ...]`` for dimension 0, then dimension 1, ...

    ``mode``:
        ``"levels"``: the command is the centre of the range plus the steps issued this
        step; no action commands the centre (zero torque for a symmetric range).
        ``"increment"``: the command is held between steps and the steps issued move
        it; no action keeps it.
    Commands are clipped to [low, high].
    """

    def __init__(
        self, low: Sequence[float], high: Sequence[float], magnitudes: Sequence[float], mode: str
    ) -> None:
        self.low = np.asarray(low, dtype=np.float64).ravel()
        self.high = np.asarray(high, dtype=np.float64).ravel()
        if mode not in MODES:
            raise ValueError(
                f"CommandActions: mode must be one of {', '.join(MODES)}, got {mode!r}"
            )
        self.mode = mode
        self.steps = StepActions(tuple(magnitudes), n_axes=self.low.size)
        self.n_actions = self.steps.n_actions
        self.centre = (self.low + self.high) / 2
        self.half_range = (self.high - self.low) / 2
        self.command = self.centre.copy()

    def reset(self) -> None:
        """Return the held command to the centre of the range."""
        self.command = self.centre.copy()

    def apply(self, action: np.ndarray) -> np.ndarray:
        """The command for ``action`` (shape (n_actions,), in [0, 1]); a new array."""
        delta = self.steps.decode(action) * self.half_range
        base = self.command if self.mode == "increment" else self.centre
        self.command = np.clip(base + delta, self.low, self.high)
        return self.command.copy()


def check_box_bounds(what: str, low: np.ndarray, high: np.ndarray) -> None:
    """``ValueError`` naming ``what`` when a Box action space has an infinite or empty dimension."""
    bad = ~(np.isfinite(low) & np.isfinite(high) & (high > low))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{what}: action dimension {i} has bounds [{low[i]}, {high[i]}]; step actions need finite bounds with low < high"
        )


def check_magnitudes(
    world: str,
    magnitudes: Sequence[float],
    low: float = 0.01,
    high: float = 1.0,
    unit: str = "fractions of the half-range",
) -> tuple[float, ...]:
    """Validate a step-sizes option: 1 to 6 numbers in [low, high] (``unit`` names them in the error)."""
    try:
        values = tuple(magnitudes)
    except TypeError:
        values = None
    if values is None or not 1 <= len(values) <= 6:
        raise ValueError(
            f"{world} option 'magnitudes': expected 1 to 6 step sizes in [{low}, {high}] ({unit}), got {magnitudes!r}"
        )
    return tuple(
        check_option(world, f"magnitudes[{i}]", m, low, high) for i, m in enumerate(values)
    )


def check_mode(world: str, mode: str) -> str:
    if mode not in MODES:
        raise ValueError(
            f"{world} option 'mode': expected one of {', '.join(repr(m) for m in MODES)}, got {mode!r}"
        )
    return mode


def map_reward(reward: float, scale: float, offset: float) -> float:
    """``clip(scale * (reward - offset), -1, 1)``: a native reward mapped into [-1, 1]."""
    return float(np.clip(scale * (float(reward) - offset), -1.0, 1.0))
