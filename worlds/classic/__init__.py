"""The classic fast worlds of the BECCA test suite, in pure numpy.

Importing this package registers ``grid_1D``, ``grid_1D_ms``, ``grid_1D_noise``,
``grid_1D_delay``, ``grid_2D``, ``grid_2D_dc``, ``fruit`` and ``image_1D`` with
:mod:`worlds`. Every one has an expert (:meth:`~becca.World.expert_action`).
"""

from .fruit import FruitWorld
from .grid import GridWorld
from .image_1d import Image1DWorld

__all__ = ["FruitWorld", "GridWorld", "Image1DWorld"]
