"""Families of generated worlds: whole classes of problem, each in many variants.

A general learner is judged on classes of problem, not on a list of worlds. Each family
here is a world class whose parameters are drawn from a *variant* seed
(:func:`~worlds.families.base.draw_parameters`), in pure numpy, with a hand-written
expert and a random baseline for normalized scores:

==================  ===================================================================
``family:joint``        reward set by the parity of 2-3 binary cues, + 0-8 coin flips
``family:delayed``      a ring whose reward comes 1-5 steps late, with random jumps
``family:memory``       a cue shown 1-10 steps before the choice it decides
``family:deep``         a chain of 5-20 states where only the whole sequence pays
``family:noise``        a ring seen through sensor noise of sigma 0.05-0.3
``family:continuous``   a point in 1-3 dimensions driven to a target box, raw coordinates
``family:distractors``  a small grid task beside 4-64 coin-flip and drifting sensors
==================  ===================================================================

``worlds.make("family:memory", variant=3)`` builds variant 3; any parameter given as an
option (``delay=5``) replaces the drawn one. ``scripts/bench_families.py`` runs every
class over many variants and reports the distribution of normalized scores.
"""

from __future__ import annotations

from becca.world import World
from worlds import register_prefix

from .continuous import PointWorld
from .cues import JointCuesWorld, MemoryWorld
from .deep import DeepChainWorld
from .grids import DelayedWorld, DistractorsWorld, NoisyWorld

FAMILIES: dict[str, type[World]] = {
    "joint": JointCuesWorld,
    "delayed": DelayedWorld,
    "memory": MemoryWorld,
    "deep": DeepChainWorld,
    "noise": NoisyWorld,
    "continuous": PointWorld,
    "distractors": DistractorsWorld,
}
"""The families by name (``family:<name>``), in the order the benchmark reports them."""

__all__ = [
    "FAMILIES",
    "DeepChainWorld",
    "DelayedWorld",
    "DistractorsWorld",
    "JointCuesWorld",
    "MemoryWorld",
    "NoisyWorld",
    "PointWorld",
]


@register_prefix(
    "family", "generated worlds of one class in many variants, e.g. family:joint (variant=N)"
)
def family(rest: str, **options) -> World:
    """Variant ``options["variant"]`` (default 0) of the family ``rest``, other options its parameters."""
    if rest not in FAMILIES:
        raise ValueError(f"unknown family {rest!r}; families: {', '.join(FAMILIES)}")
    return FAMILIES[rest](**options)
