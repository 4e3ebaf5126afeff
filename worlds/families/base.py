"""What every family of worlds shares: parameters drawn from a variant seed, and the command rule.

A family is one class of problem (joint cues, delayed reward, memory, ...) with its
parameters (number of cues, delay, memory length, ...) drawn at random from a *variant*
seed, so that a benchmark judges a learner on many worlds of a class rather than on one.
:func:`draw_parameters` draws them; a parameter given explicitly replaces the drawn
value and leaves the others as they were. :func:`command` reads an action vector.
"""

from __future__ import annotations

import zlib
from typing import Any, ClassVar

import numpy as np

from becca.checks import check_seed
from worlds.options import check_option

# A parameter's range: (low, high, integer). Integers are drawn uniformly from low..high
# inclusive, floats uniformly from [low, high).
Range = tuple[float, float, bool]


def draw_parameters(
    family: str, variant: int, ranges: ClassVar[dict[str, Range]], given: dict[str, Any]
) -> dict[str, Any]:
    """The parameters of variant ``variant`` of ``family``: ``given`` where not None, else drawn.

    Every parameter of ``ranges`` is drawn in order from a generator seeded by the variant
    and the family's name, whether or not it is given, so that fixing one parameter leaves
    the others as the variant drew them. A given value must lie in its range (a
    ``ValueError`` naming the world, the option and the range otherwise). Returns
    ``{"variant": variant, name: value, ...}``.
    """
    name = f"family:{family}"
    variant = check_seed(variant, what=f"{name} option 'variant'")
    if variant is None:
        raise ValueError(f"{name} option 'variant': expected a non-negative integer, got None")
    unknown = [key for key in given if key not in ranges]
    if unknown:
        raise ValueError(
            f"world {name!r} has no option {unknown[0]!r}; its options are: "
            f"variant, {', '.join(ranges)}"
        )
    rng = np.random.default_rng(
        np.random.SeedSequence(variant, spawn_key=(zlib.crc32(family.encode()),))
    )
    parameters: dict[str, Any] = {"variant": variant}
    for key, (low, high, integer) in ranges.items():
        drawn = int(rng.integers(low, high + 1)) if integer else float(rng.uniform(low, high))
        value = given.get(key)
        parameters[key] = (
            drawn if value is None else check_option(name, key, value, low, high, integer=integer)
        )
    return parameters


def variant_generator(parameters: dict[str, Any], family: str) -> np.random.Generator:
    """A generator for what a variant fixes beyond its parameters (a map, a target), from its parameters.

    Seeded by the variant and every parameter's value, so a world rebuilt with the same
    options is the same world.
    """
    values = [int(parameters["variant"]), zlib.crc32(family.encode())]
    values += [zlib.crc32(repr(parameters[k]).encode()) for k in sorted(parameters)]
    return np.random.default_rng(np.random.SeedSequence(values))


def command(action: np.ndarray) -> int | None:
    """The command an action vector issues: the index of its first element > 0.5, or None.

    The agents issue one element at a time; when several are above 0.5 the first counts.
    """
    pressed = np.flatnonzero(np.asarray(action) > 0.5)
    return int(pressed[0]) if pressed.size else None
