"""Agent files of older versions: their configs upgraded to the current version, in one place.

Files of versions 1-19 stored the config of their time, which had a switch per mechanism.
Version 20 names a composition (``Config.learner``) instead. An older file loads when the
switches it was saved with are those of one composition (or did nothing, their part being
off), and is refused, naming the setting, when they are not: its agent ran a mechanism this
version no longer has. :mod:`becca.persistence` calls :func:`config` for every older file.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from .config import Config

LAST_OLD_VERSION = 19

# Config fields added since a file version, with the values that version's agents ran with:
_ADDED_IN = {  # version -> the fields every file before it lacks
    9: {"relevance_predictive": "level"},
    10: {"value_target": "best", "coarse_target": "best"},
    11: {"effect_lookahead": 0.0},
    12: {"reward_persistence": "kept"},
    13: {"reward_fit_floor": 0.0},
    14: {"lookahead_similarity": None},
    15: {"conjunction_effect": 0.0},
    16: {"conjunction_hold": 0.0},
    17: {"lookahead_pool_count": None},
    18: {"conjunction_baseline": False},
    19: {"conjunction_coverage": False},
}
_FIELDS_BEFORE = {  # version -> fields of versions 1-6 whose defaults changed
    1: {
        "cause_action": "summed",
        "attend_grouped_inputs": False,
        "context": "working_memory",
        "coarse_weight": 0.0,
        "coarse_counts": False,
        "reward_potential": 0.0,
    },
    2: {
        "context": "working_memory",
        "coarse_weight": 0.0,
        "coarse_counts": False,
        "reward_potential": 0.0,
    },
    3: {"coarse_weight": 0.0, "coarse_counts": False, "reward_potential": 0.0},
    4: {"coarse_trace": 0.0, "coarse_counts": False, "reward_potential": 0.0},
    5: {"coarse_counts": False, "reward_potential": 0.0},
    6: {"reward_potential": 0.0},
}
_CONFIG_BEFORE = {
    version: {
        **_FIELDS_BEFORE.get(version, {}),
        **{k: v for since, added in _ADDED_IN.items() if version < since for k, v in added.items()},
    }
    for version in range(1, LAST_OLD_VERSION + 1)
}
# The retired switches (and constants) each composition ran with; None: any value (unused there).
_COMPOSITIONS = {
    "general": {
        "learner_inputs": "observation+features",
        "learner_activity": "winner",
        "attend_action_features": False,
        "attend_grouped_inputs": True,
        "working_memory_input": "active",
        "cause_action": "separate",
        "context": "relevant",
        "context_center": True,
        "prediction": "threshold",
        "relevance_predictive": "level",
        "coarse_counts": True,
        "coarse_count_code": "code",
        "reward_persistence": "learned",
        "conjunction_baseline": True,
        "conjunction_coverage": True,
        "value_target": "chosen_known",
        "coarse_target": "best",
        "planner": "value",
        "idle_action": True,
        "feature_activity": "cosine",
        "optimism_power": 1.0,
        "reward_potential_rate": 0.05,
        "working_memory_floor": 0.01,
        "expected_reward": None,
        "prior_count": None,
        "relevance_predictive_z": None,  # must equal relevance_z (checked below)
    },
    "paper": {
        "learner_inputs": "features",
        "learner_activity": "winner",
        "attend_action_features": True,
        "working_memory_input": "attended",
        "cause_action": "summed",
        "context": "working_memory",
        "planner": "pair",
        "expected_reward": "per_action",
        "idle_action": False,
        "feature_activity": "cosine",
        "working_memory_floor": 0.01,
    },
}
_RETIRED_FIELDS = set().union(*_COMPOSITIONS.values()) | {
    "context_center", "prediction", "prior_count", "coarse_counts",
    "relevance_predictive", "relevance_predictive_z", "coarse_count_code", "optimism_power",
    "reward_potential_rate", "reward_persistence", "conjunction_baseline", "conjunction_coverage",
    "value_target", "coarse_target",
}  # fmt: skip
_GENERAL_ONLY_FIELDS = {f.name for f in dataclasses.fields(Config)} - {
    "learner", "correlation_rate", "correlation_warmup", "nucleation_interval",
    "nucleation_threshold", "growth_threshold", "novelty_threshold", "min_feature_size",
    "max_group_size", "max_groups", "max_features", "working_memory_decay",
    "similarity_threshold", "max_pairs", "exploration", "reward_rate", "discount",
}  # fmt: skip


def _off(*fields: str):
    """A test that every one of ``fields`` is 0 in an old config's values (its part was off)."""
    return lambda values: all(not values.get(field) for field in fields)


# Retired settings that did nothing while a part was off, so any value of theirs upgrades.
_UNUSED_WHEN = {
    "conjunction_baseline": _off("conjunction_effect"),
    "conjunction_coverage": _off("conjunction_effect"),
    "lookahead_similarity": _off("effect_lookahead"),
    "lookahead_pool_count": _off("effect_lookahead"),
    "reward_persistence": _off("reward_potential", "effect_lookahead"),
    "reward_potential_rate": _off("reward_potential", "effect_lookahead"),
    "coarse_counts": _off("coarse_weight"),
    "coarse_count_code": _off("coarse_weight"),
    "optimism_power": _off("coarse_weight"),
    "coarse_target": _off("coarse_weight"),
}


def config(version: int, stored: dict[str, Any], bad) -> dict[str, Any]:
    """The current config (as a dict) of a file of ``version`` (1-19) whose metadata stored
    ``stored``; ``bad(field, problem)`` makes the ``ValueError`` for a setting that has no
    equivalent."""
    values = {**_CONFIG_BEFORE[version], **stored}
    if version < 8:  # one bar served both relevance tests
        values["relevance_predictive_z"] = values.get("relevance_z", Config().relevance_z)
    kind = "paper" if values.get("planner") == "pair" else "general"
    for field, expected in _COMPOSITIONS[kind].items():
        value = values.get(field, expected)
        unused = kind == "general" and _UNUSED_WHEN.get(field, lambda v: False)(values)
        if expected is not None and value != expected and not unused:
            raise bad(
                f"config.{field}",
                f"is {value!r}: this file's agent ran a mechanism this version no longer has "
                f"(file version {version}; the {kind} learner runs with {expected!r})",
            )
    if kind == "general" and values.get("relevance_predictive_z", values.get("relevance_z")) != (
        values.get("relevance_z")
    ):
        raise bad(
            "config.relevance_predictive_z",
            f"is {values['relevance_predictive_z']!r}: this version no longer has a bar of its "
            f"own for the reward-predictive test (one bar for both, relevance_z, here "
            f"{values.get('relevance_z')!r})",
        )
    if kind == "general":
        for field in ("lookahead_similarity", "lookahead_pool_count"):
            if values.get(field, 0.0) is None and _UNUSED_WHEN[field](values):
                values[field] = getattr(Config(), field)
            elif values.get(field, 0.0) is None:
                raise bad(
                    f"config.{field}",
                    f"is None: this file's agent ran a lookahead this version no longer has "
                    f"(file version {version}; the general learner pools the pairs' effects)",
                )
    upgraded = {k: v for k, v in values.items() if k not in _RETIRED_FIELDS}
    if kind == "paper":  # the general learner's settings meant nothing to it
        upgraded = {k: v for k, v in upgraded.items() if k not in _GENERAL_ONLY_FIELDS}
    upgraded["learner"] = kind
    return upgraded
