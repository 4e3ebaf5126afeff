"""BECCA: a brain-emulating cognition and control architecture.

The agent (:class:`Agent`) reads an observation in [0,1]^m and a reward in [-1,1]
at each step and answers with an action in [0,1]^n. It is built from the paper's
two algorithms: the feature creator (:mod:`becca.feature_creator`) and the
model-based reinforcement learner (:mod:`becca.learner`). It depends on numpy
alone and meets every world through :class:`World` and :func:`run`.
"""

from .agent import Agent
from .config import Config
from .runner import Callback, RunResult, Step, run
from .world import World

__all__ = ["Agent", "Config", "World", "run", "Callback", "RunResult", "Step"]
__version__ = "0.1.0"
