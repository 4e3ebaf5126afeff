"""Input validation shared by the agent and the runner.

One implementation of "is this a vector of the right length with every element
finite and inside its range": the agent uses it on what it is given, the runner
on what a world returns. Each failure is a ``ValueError`` naming who sent the
value, which element was wrong and what was expected.
"""

from __future__ import annotations

import numpy as np


def check_vector(
    values, length: int, *, what: str, low: float = 0.0, high: float = 1.0
) -> np.ndarray:
    """Return ``values`` as a float64 vector of ``length`` elements in [low, high].

    ``what`` names the value in the error message (e.g. ``"observation from world 'grid_1D'"``).
    Raises ``ValueError`` for a non-numeric value (text, complex or objects included), a wrong shape, NaN or infinity, or an element out of range.
    """
    if type(values) is np.ndarray and values.dtype.char == "d" and values.shape == (length,):
        vector = values.copy()  # the common case: one test of the range, which NaN fails too
        if length == 0 or (vector.min() >= low and vector.max() <= high):
            return vector
    try:
        raw = np.asarray(values)
        if raw.dtype.kind not in "biuf":  # text, complex, objects: not silently converted
            raise TypeError(f"dtype {raw.dtype}")
        vector = raw.astype(np.float64)
    except (TypeError, ValueError) as error:
        raise ValueError(
            f"{what}: expected {length} numbers in [{low}, {high}], got a non-numeric value ({error})"
        ) from None
    if vector.ndim != 1 or vector.shape[0] != length:
        raise ValueError(f"{what}: expected a vector of length {length}, got shape {vector.shape}")
    bad = ~np.isfinite(vector)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{what}: element {i} is {vector[i]}, expected a finite number in [{low}, {high}]"
        )
    out = (vector < low) | (vector > high)
    if out.any():
        i = int(np.flatnonzero(out)[0])
        raise ValueError(
            f"{what}: element {i} is {vector[i]}, outside the expected range [{low}, {high}]"
        )
    return vector


def check_scalar(value, *, what: str, low: float = -1.0, high: float = 1.0) -> float:
    """Return ``value`` as a float in [low, high]; ``ValueError`` naming ``what`` otherwise."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        if not (isinstance(value, np.ndarray) and value.shape == () and value.dtype.kind in "iuf"):
            raise ValueError(
                f"{what}: expected a number in [{low}, {high}], got {type(value).__name__} {value!r}"
            )
    number = float(value)
    if not np.isfinite(number):
        raise ValueError(f"{what}: got {number}, expected a finite number in [{low}, {high}]")
    if number < low or number > high:
        raise ValueError(f"{what}: got {number!r}, outside the expected range [{low}, {high}]")
    return number


def check_seed(seed, *, what: str) -> int | None:
    """Return ``seed`` (None or a non-negative integer) as an int; ``ValueError`` naming ``what`` otherwise."""
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"{what}: expected None or a non-negative integer, got {seed!r}")
    return int(seed)
