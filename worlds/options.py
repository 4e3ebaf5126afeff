"""World options: validation (:func:`check_option`) and one name per idea (:data:`RENAMED`).

:func:`check_option` is built on :func:`becca.checks.check_scalar` and shared by every
world module. The option names the worlds share mean one thing each (``energy_cost``,
``n_pixels``, ``resolution``); the older names of the same options still work, through
:func:`canonical_options` (which ``worlds.make`` applies) and
:func:`accepts_renamed_options` (on the world classes), with a deprecation warning.
"""

from __future__ import annotations

import functools
import inspect
import warnings
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from becca.checks import check_scalar


def check_option(
    world: str, option: str, value, low: float, high: float, *, integer: bool = False
) -> float | int:
    """Return ``value`` if it lies in [low, high] (and is a whole number when ``integer``).

    Raises ``ValueError`` naming the world, the option and the allowed range otherwise,
    e.g. ``grid_1D option 'jump_fraction': got 1.5, outside the expected range [0.0, 1.0]``.
    """
    what = f"{world} option {option!r}"
    plain = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if plain and np.isfinite(value) and not low <= value <= high:  # echoed as it was given
        raise ValueError(f"{what}: got {value}, outside the expected range [{low}, {high}]")
    number = check_scalar(value, what=what, low=low, high=high)
    if integer:
        if number != int(number):
            raise ValueError(f"{what}: expected a whole number in [{low}, {high}], got {value!r}")
        return int(number)
    return number


# Option names ------------------------------------------------------------------------------------
# One name per idea across the worlds. The canonical names:
#   energy_cost  reward charged for moving, for the largest single step (grid, image, mural, arm,
#                tracking worlds);
#   n_pixels     superpixels per side of a pixelized view;
#   resolution   side of the camera image rendered before pixelization, pixels.
RENAMED = {
    "effort": "energy_cost",
    "step_cost": "energy_cost",
    "pixels": "n_pixels",
    "view_size": "resolution",
}
"""Deprecated option names (accepted with a ``DeprecationWarning`` for one version) and the
canonical names they stand for."""


def canonical_options(
    world: str, options: dict[str, Any], accepted: Iterable[str]
) -> tuple[dict[str, Any], dict[str, str]]:
    """``options`` with each deprecated name of :data:`RENAMED` replaced by its canonical name.

    A name is replaced only where the world takes the canonical name (in ``accepted``)
    and not the old one, so a world with an option of its own called ``effort`` keeps it.
    Each replacement warns (``DeprecationWarning``). Returns (the options, {canonical
    name: the deprecated name given}). Raises ``ValueError`` when both names are given.
    """
    accepted = set(accepted)
    options = dict(options)
    given: dict[str, str] = {}
    for old, new in RENAMED.items():
        if old in options and old not in accepted and new in accepted:
            if new in options:
                raise ValueError(
                    f"{world}: options {old!r} and {new!r} are the same option; give only {new!r}"
                )
            warnings.warn(
                f"{world} option {old!r} is deprecated; it is now called {new!r}",
                DeprecationWarning,
                stacklevel=3,
            )
            options[new] = options.pop(old)
            given[new] = old
    return options, given


def accepts_renamed_options(init: Callable) -> Callable:
    """Decorate a world's ``__init__`` so that it also takes the deprecated names of :data:`RENAMED`."""
    accepted = inspect.signature(init).parameters

    @functools.wraps(init)
    def call(self, *args: Any, **options: Any) -> None:
        options, _ = canonical_options(
            getattr(self, "name", type(self).__name__), options, accepted
        )
        init(self, *args, **options)

    return call
