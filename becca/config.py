"""Every setting of the BECCA agent, with its default.

A config names a composition of the learner (``learner``) and the numbers its parts run
with. ``Config()`` is the general learner; ``Config.paper()`` is the algorithm as the paper
(Rohrer, "An Implemented Architecture for Feature Creation and General Reinforcement
Learning") describes it, with the constants of its original MATLAB implementation (BECCA
v0.3.11, brohrer/becca). The paper's thresholds are fields named for what they do:

==============  ==============================  =========================================
paper           field                           what it does
==============  ==============================  =========================================
threshold1      ``nucleation_threshold``        correlation that nucleates a new group
threshold2      ``growth_threshold``            mean correlation for an input to join
threshold3      ``novelty_threshold``           cosine distance that makes a new feature
threshold4      ``similarity_threshold``        cause similarity below which a pair is new
alpha           ``exploration``                 fraction of steps with a random action
==============  ==============================  =========================================

Each setting has one line here; why it is what it is, and what it was measured against, is
in docs/design.md ("The learner") and the lab notebook (docs/notebook/).
"""

from __future__ import annotations

import dataclasses
import functools
import typing
from dataclasses import dataclass
from typing import Any, Literal

LEARNERS = ("general", "paper")
"""The compositions of the learner (:func:`becca.learner.make_learner`)."""


@dataclass(frozen=True)
class Config:
    """Configuration of :class:`becca.Agent`. Frozen: make variants with :meth:`replace`."""

    learner: Literal["general", "paper"] = "general"
    """The learner's composition: ``"general"`` (relevance-weighted contexts, learned values, a
    coarse-coded value, the lookahead, optimism) or ``"paper"`` (the paper's Algorithm 2)."""

    # --- Feature creator (Algorithm 1) -----------------------------------------------------------
    correlation_rate: float = 1e-2
    """Rate of the running correlation estimate, in (0, 1]; default 0.01 (MATLAB 1e-3)."""

    correlation_warmup: float = 2.0
    """Groups nucleate only after warmup / correlation_rate steps, >= 0; default 2."""

    nucleation_interval: int = 10
    """Steps between searches for a new group, >= 1; default 10 (the paper: every step)."""

    nucleation_threshold: float = 0.6
    """threshold1: correlation of the best ungrouped pair that nucleates a group, in [0, 1]; 0.6."""

    growth_threshold: float = 0.4
    """threshold2: mean correlation with a group's members for an input to join, in [0, 1]; 0.4."""

    novelty_threshold: float = 0.3
    """threshold3: cosine distance to a group's features that makes a new one, in [0, 2]; 0.3."""

    min_feature_size: float = 0.2
    """Norm below which a group input makes no feature, >= 0; default 0.2 (MATLAB)."""

    max_group_size: int = 100
    """Most inputs in one group, >= 2; default 100 (MATLAB)."""

    max_groups: int = 100
    """Most groups, >= 0; default 100."""

    max_features: int = 700
    """Most created features over all groups, >= 0; default 700 (MATLAB)."""

    # --- Reinforcement learner (Algorithm 2): both compositions ----------------------------------
    working_memory_decay: float = 1.0
    """Fraction of working memory lost each step, in [0, 1]; default 1 (paper preset 0.4)."""

    similarity_threshold: float = 0.9
    """threshold4: cause similarity at which a transition counts in an existing pair, in [0, 1]; 0.9."""

    max_pairs: int = 10_000
    """Most cause-effect pairs; when full the least counted is replaced, >= 1; default 10,000."""

    exploration: float = 0.0
    """alpha: fraction of steps with a random action, in [0, 1]; default 0 (paper preset 0.2)."""

    reward_rate: float = 0.1
    """Rate at which the reward map moves toward the reward, in (0, 1]; default 0.1 (MATLAB)."""

    discount: float = 0.9
    """Discount of future reward per step, in [0, 1); default 0.9."""

    # --- The general learner's parts -------------------------------------------------------------
    value_rate: float = 0.2
    """Rate of the pairs' temporal-difference value updates, in (0, 1]; default 0.2."""

    unknown_value: float = 10.0
    """The optimism bonus of an action never tried near the context; default 10 (= 1 / (1 - 0.9))."""

    relevance_z: float = 3.0
    """z-score at which an input starts to count as relevant (full weight at twice it), > 0; 3."""

    relevance_rate: float = 1e-3
    """Smallest rate of the relevance statistics' running means, in (0, 1]; default 1e-3."""

    relevance_interval: int = 100
    """Steps between recomputations of the relevance weights, >= 1; default 100."""

    context_bias: float = 0.1
    """Weight of the constant element every context carries, in [0, 1]; default 0.1."""

    feature_context_weight: float = 0.0
    """Factor on created features' relevance weight in the contexts, in [0, 1]; default 0."""

    kernel_floor: float = 0.5
    """Similarity below which a pair's experience does not count as near the context, in [0, 1); 0.5."""

    coarse_weight: float = 1.0
    """How many pairs' worth the coarse-coded value counts for in an action's value, >= 0; 1."""

    coarse_rate: float = 0.1
    """Normalized step size of the coarse-coded value's update, in (0, 1]; default 0.1."""

    coarse_trace: float = 0.7
    """Eligibility-trace lambda of the coarse-coded value's TD(lambda), in [0, 1); default 0.7."""

    reward_potential: float = 0.5
    """Share of the coarse value that is the reward potential trust x r_hat / (1 - discount), [0, 1]; 0.5."""

    reward_fit_floor: float = 0.3
    """R^2 of the reward predictor r_hat below which it is not trusted, in [0, 1); default 0.3."""

    effect_lookahead: float = 1.0
    """Weight of the lookahead (each action's learned change of r_hat) in a choice, [0, 1]; 1."""

    lookahead_similarity: float = 0.75
    """Similarity at which a pair's reward effect is pooled into the lookahead, in (0, 1]; 0.75."""

    lookahead_pool_count: float = 3.0
    """Transitions the pooled effect counts for as the prior of an action's effect, > 0; 3."""

    conjunction_effect: float = 1.0
    """Weight of the conjunction model's prediction in the lookahead, in [0, 4]; default 1."""

    conjunction_hold: float = 0.9
    """Discount of the change of holding an action that the conjunction model learns, [0, 1); 0.9."""

    def replace(self, **changes: Any) -> Config:
        """A copy with ``changes`` applied (validated)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def paper(cls) -> Config:
        """The algorithm as the paper describes it, with the MATLAB constants.

        Where the text leaves room, the reading that comes closest to the paper's results on
        mural; each reading and what it was measured against: docs/paper.md, "The audit".
        """
        return cls(
            learner="paper",
            correlation_rate=1e-3,
            correlation_warmup=1.0,
            nucleation_threshold=0.3,
            # threshold2 has no value in the paper or in MATLAB's list; 0.1 makes one group of
            # the view, whose features are bar positions (Fig. 5d), where 0.2 split it into
            # column groups and made twice the paper's 12 features.
            growth_threshold=0.1,
            nucleation_interval=1,
            working_memory_decay=0.4,
            exploration=0.2,
        )

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> Config:
        """Build from a dict such as :meth:`to_dict` gives; unknown keys are an error."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - names)
        if unknown:
            raise ValueError(f"unknown Config field(s) {unknown}; known fields: {sorted(names)}")
        return cls(**values)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def __post_init__(self) -> None:
        for name, low, high, low_open, high_open in _RANGES:
            _check_range(name, getattr(self, name), low, high, low_open, high_open)
        for name, least in (
            ("max_group_size", 2),
            ("max_groups", 0),
            ("max_features", 0),
            ("max_pairs", 1),
            ("nucleation_interval", 1),
            ("relevance_interval", 1),
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise ValueError(f"Config.{name} must be an integer >= {least}, got {value!r}")
        for name, allowed in choices().items():
            if getattr(self, name) not in allowed:
                raise ValueError(
                    f"Config.{name} must be one of {allowed}, got {getattr(self, name)!r}"
                )


# (field, low, high, low open, high open) of every number that is not a count.
_RANGES = [
    *(
        (name, 0.0, 1.0, False, False)
        for name in (
            "nucleation_threshold",
            "growth_threshold",
            "similarity_threshold",
            "exploration",
            "working_memory_decay",
            "context_bias",
            "feature_context_weight",
            "reward_potential",
            "effect_lookahead",
        )
    ),
    *(
        (name, 0.0, 1.0, True, False)
        for name in (
            "correlation_rate",
            "reward_rate",
            "value_rate",
            "relevance_rate",
            "coarse_rate",
            "lookahead_similarity",
        )
    ),
    *(
        (name, 0.0, 1.0, False, True)
        for name in (
            "discount",
            "coarse_trace",
            "kernel_floor",
            "reward_fit_floor",
            "conjunction_hold",
        )
    ),
    ("novelty_threshold", 0.0, 2.0, False, False),
    ("correlation_warmup", 0.0, 1e6, False, False),
    ("min_feature_size", 0.0, 1e6, False, False),
    ("unknown_value", -1e6, 1e6, False, False),
    ("relevance_z", 0.0, 1e6, True, False),
    ("coarse_weight", 0.0, 1e6, False, False),
    ("lookahead_pool_count", 0.0, 1e6, True, False),
    ("conjunction_effect", 0.0, 4.0, False, False),
]


@functools.cache
def _hints() -> dict[str, Any]:
    """The resolved type of each field of :class:`Config`."""
    return typing.get_type_hints(Config)


def choices() -> dict[str, tuple[str, ...]]:
    """The allowed values of each ``Literal``-typed field of :class:`Config`, read from its type."""
    return {
        name: typing.get_args(hint)
        for name, hint in _hints().items()
        if typing.get_origin(hint) is Literal
    }


def _check_range(
    name: str, value: Any, low: float, high: float, low_open: bool, high_open: bool
) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    if ok:
        ok = (value > low if low_open else value >= low) and (
            value < high if high_open else value <= high
        )
    if not ok:
        interval = f"{'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"
        raise ValueError(f"Config.{name} must be a number in {interval}, got {value!r}")
