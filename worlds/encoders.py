"""Encoders shared by every world: one implementation each.

- :func:`pixelize`: an image area-averaged to NxN superpixels in [0, 1].
- :func:`with_complements`: pixel values p followed by their complements 1 - p.
- :class:`PopulationCode`: a scalar in a range encoded as overlapping bins in [0, 1].
- :class:`StepActions`: an action vector decoded as signed steps of several sizes per axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def pixelize(image: np.ndarray, n: int) -> np.ndarray:
    """Area-average ``image`` (H, W) or (H, W, 3), uint8 or float in [0, 1], to an (n, n) float array in [0, 1].

    Colour images are converted to grayscale first (ITU-R 601 luma, as OpenCV does).
    Each output pixel is the mean of the input pixels it covers (the paper's superpixels).
    """
    import cv2

    image = np.asarray(image)
    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    if image.ndim != 2:
        raise ValueError(
            f"pixelize: expected an (H, W) or (H, W, 3) image, got shape {image.shape}"
        )
    scale = 255.0 if image.dtype == np.uint8 else 1.0
    small = cv2.resize(image.astype(np.float32), (n, n), interpolation=cv2.INTER_AREA)
    return np.clip(small.astype(np.float64) / scale, 0.0, 1.0)


def with_complements(pixels: np.ndarray) -> np.ndarray:
    """Flatten ``pixels`` (values in [0, 1]) and append their complements: [p, 1 - p]."""
    flat = np.asarray(pixels, dtype=np.float64).ravel()
    return np.concatenate([flat, 1.0 - flat])


@dataclass(frozen=True)
class PopulationCode:
    """Encode a scalar in [low, high] as ``n_bins`` overlapping triangular bins in [0, 1].

    Bin centres are evenly spaced from ``low`` to ``high``; each bin's activity falls
    linearly from 1 at its centre to 0 at ``width`` bin spacings away (``width`` >= 1
    makes neighbouring bins overlap, so a value between two centres activates both in
    proportion to its closeness). Values outside the range saturate at the end bins.
    :meth:`decode` inverts :meth:`encode` to within floating-point error for values
    in range when ``width`` is 1.
    """

    low: float
    high: float
    n_bins: int = 7
    width: float = 1.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.high > self.low):
            raise ValueError(
                f"PopulationCode: need finite low < high, got low={self.low}, high={self.high}"
            )
        if self.n_bins < 2:
            raise ValueError(f"PopulationCode: need at least 2 bins, got {self.n_bins}")
        if self.width <= 0:
            raise ValueError(f"PopulationCode: width must be > 0 bin spacings, got {self.width}")

    @property
    def centres(self) -> np.ndarray:
        return np.linspace(self.low, self.high, self.n_bins)

    def encode(self, value) -> np.ndarray:
        """Activities of the bins, shape (..., n_bins), for a scalar or an array of values."""
        spacing = (self.high - self.low) / (self.n_bins - 1)
        value = np.clip(np.asarray(value, dtype=np.float64), self.low, self.high)
        distance = np.abs(value[..., None] - self.centres) / (spacing * self.width)
        return np.clip(1.0 - distance, 0.0, 1.0)

    def decode(self, code: np.ndarray) -> np.ndarray:
        """The value a code stands for: the activity-weighted mean of the bin centres."""
        code = np.asarray(code, dtype=np.float64)
        total = code.sum(axis=-1)
        return (code @ self.centres) / np.where(total > 0, total, 1.0)


@dataclass(frozen=True)
class StepActions:
    """Discrete multi-magnitude actions: per axis, a step of each size in each direction.

    Elements are ordered axis by axis; within an axis, positive steps of each
    magnitude then negative steps (e.g. magnitudes (1, 2) on one axis give actions
    [+1, +2, -1, -2]). The action vector, in [0, 1], is decoded as the weighted sum
    of its commands, so a one-hot action is one step and all zeros is no movement.
    """

    magnitudes: tuple[float, ...]
    n_axes: int = 1

    @property
    def n_actions(self) -> int:
        return 2 * len(self.magnitudes) * self.n_axes

    @property
    def table(self) -> np.ndarray:
        """(n_actions, n_axes) displacement of each command."""
        per_axis = np.concatenate(
            [np.asarray(self.magnitudes, float), -np.asarray(self.magnitudes, float)]
        )
        table = np.zeros((self.n_actions, self.n_axes))
        for axis in range(self.n_axes):
            table[axis * per_axis.size : (axis + 1) * per_axis.size, axis] = per_axis
        return table

    def decode(self, action: np.ndarray) -> np.ndarray:
        """Displacement per axis, shape (n_axes,), for an action vector of shape (n_actions,)."""
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (self.n_actions,):
            raise ValueError(f"expected an action of shape ({self.n_actions},), got {action.shape}")
        if not np.isfinite(action).all():
            raise ValueError(
                f"action element {int(np.flatnonzero(~np.isfinite(action))[0])} is not finite"
            )
        return action @ self.table

    def encode(self, displacement: np.ndarray) -> np.ndarray:
        """The one-hot action (or zeros) whose step per axis best approaches ``displacement``.

        Used by experts: picks the single command that most reduces the distance to
        the wanted displacement, or no command when none reduces it.
        """
        want = np.atleast_1d(np.asarray(displacement, dtype=np.float64))
        table = self.table
        remaining = np.linalg.norm(want[None, :] - table, axis=1)
        action = np.zeros(self.n_actions)
        best = int(np.argmin(remaining))
        if remaining[best] < np.linalg.norm(want):
            action[best] = 1.0
        return action
