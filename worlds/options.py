"""Validation of world options, shared by every world module: built on :func:`becca.checks.check_scalar`."""

from __future__ import annotations

from becca.checks import check_scalar


def check_option(
    world: str, option: str, value, low: float, high: float, *, integer: bool = False
) -> float | int:
    """Return ``value`` if it lies in [low, high] (and is a whole number when ``integer``).

    Raises ``ValueError`` naming the world, the option and the allowed range otherwise,
    e.g. ``grid_1D option 'jump_fraction': got 1.5, outside the expected range [0.0, 1.0]``.
    """
    what = f"{world} option {option!r}"
    number = check_scalar(value, what=what, low=low, high=high)
    if integer:
        if number != int(number):
            raise ValueError(f"{what}: expected a whole number in [{low}, {high}], got {value!r}")
        return int(number)
    return number
