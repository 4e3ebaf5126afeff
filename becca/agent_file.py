"""The agent file format: what an agent file holds, and the sizes it may declare.

An agent file is a zip of .npy members: ``meta`` (JSON text), the state arrays of
:data:`ARRAYS`, and optionally ``world.*`` (the world's snapshot). Each array is declared with
its kind, its shape in the sizes of :data:`FREE_SIZES` and of the metadata, and the range of its
values, so that :mod:`becca.persistence` can check a file's every member against its metadata
before it allocates anything. :data:`SINCE` says which file version each array first appears
in; :data:`RETIRED_ARRAYS` those older files hold that this version neither writes nor reads.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .coarse_value import CoarseValue
from .config import Config
from .conjunctions import BUCKETS

# --- The file format ------------------------------------------------------------------------------
#
# An agent file is a zip of .npy members: ``meta`` (JSON text), the state arrays below, and
# optionally ``world.*`` (the world's snapshot). Loading reads the zip directory and each
# member's .npy header first and checks them against the metadata, so a file cannot make
# the loader allocate more than the agent it describes needs, and that is capped too.

LIMITS = {
    "n_observations": 100_000,
    "n_actions": 10_000,
    "max_features": 10_000,
    "max_pairs": 1_000_000,
    "max_groups": 10_000,
    "max_group_size": 100_000,
    "nucleation_interval": 100_000,
}
"""The largest sizes an agent file may declare (its metadata and config)."""
MAX_STATE_BYTES = 2**30
"""The most memory (bytes) the arrays of a loaded agent may take at their caps' size."""
MAX_META_BYTES = 2**20
MAX_MEMBERS = 1_000
MAX_WORLD_BYTES = 2**26  # a world's snapshot: physics and generator state, small

# The sizes an agent's arrays are made of. Fixed by the metadata: o observations, a actions,
# s = o + a sensed, q primitive inputs of the learner (o or 0), L = q + max_features the
# learner's width. Read from the file, each from one array's length and bounded by the config:
FREE_SIZES = {
    "f": ("fc.features", lambda z, c: (0, c.max_features)),  # features made
    "p": ("rl.count", lambda z, c: (0, c.max_pairs)),  # model pairs
    "k": ("fc.pending", lambda z, c: (0, c.nucleation_interval)),  # pending correlation rows
    "g": ("fc.group_sizes", lambda z, c: (0, c.max_groups)),  # groups
    "i": ("fc.input", lambda z, c: (z["s"], z["s"] + z["f"])),  # the last input's length
}
# Then n = s + f feature-creator inputs and l = q + f learner features in use.
#
# Every state array: its kind ("f" float, "i" integer), its shape in those sizes, and the
# range of its values (None: any finite value); a list gives one range per element.
# A new state array joins with one line.
ARRAYS: dict[str, tuple[str, tuple, Any]] = {
    "action": ("f", ("a",), lambda z: (0, 1)),
    "fc.steps": ("i", (), lambda z: (z["steps"], z["steps"])),
    "fc.coactivity": ("f", ("n", "n"), None),
    "fc.scale": ("f", (), lambda z: (0, np.inf)),
    "fc.mean": ("f", ("n",), None),
    "fc.birth": ("i", ("n",), lambda z: (0, z["steps"])),
    "fc.pending": ("f", ("k", "n"), None),
    "fc.pending_weight": ("f", ("k",), None),
    "fc.input_group": ("i", ("n",), lambda z: (-1, z["g"] - 1)),
    "fc.group_sizes": ("i", ("g",), lambda z: (1, z["n"])),
    "fc.features": ("f", ("f", "n"), None),
    "fc.feature_group": ("i", ("f",), lambda z: (0, z["g"] - 1)),
    "fc.footprint": ("f", ("f", "s"), None),
    "fc.modified_activity": ("f", ("f",), None),
    "fc.activity": ("f", ("f",), None),
    "fc.input": ("f", ("i",), None),
    "rl.cause_action": ("i", ("p",), lambda z: (-1, z["a"] - 1)),
    "rl.cause_action_weight": ("f", ("p",), None),
    "rl.effect": ("i", ("p",), lambda z: (0, z["l"] - 1)),
    "rl.count": ("f", ("p",), lambda z: (0, np.inf)),
    "rl.value": ("f", ("p",), None),
    "rl.reward_effect": ("f", ("p",), None),  # the lookahead's (file version 11 on)
    "rl.cause_working_memory": ("f", ("p", "L"), None),
    "rl.working_memory": ("f", ("L",), None),
    "rl.reward_map": ("f", ("L",), None),
    "rl.previous_working_memory": ("f", ("L",), None),
    "rl.action_values": ("f", ("a+1",), None),
    "rl.one_time_reward": ("f", ("a+1",), None),  # the lookahead's (file version 11 on)
    # Relevance-weighted contexts (file version 3 on; see SINCE)
    "rl.cause_norm": ("f", ("p",), lambda z: (0, np.inf)),
    "rl.cause_centre": ("f", ("p",), None),
    "rl.context_weights": ("f", ("L",), lambda z: (0, 1)),
    "rl.previous_features": ("f", ("L",), None),
    "rl.context_center": ("f", ("L",), None),
    "rl.relevance.count": ("f", ("a+1",), lambda z: (0, np.inf)),
    "rl.relevance.change_mean": ("f", ("a+1", "L"), None),
    "rl.relevance.change_all": ("f", ("L",), None),
    "rl.relevance.change_square": ("f", ("L",), None),
    "rl.relevance.mean": ("f", ("L",), None),
    "rl.relevance.square": ("f", ("L",), None),
    "rl.relevance.lag": ("f", ("L",), None),
    "rl.relevance.reward_moments": ("f", (4,), None),
    "rl.relevance.input_mean": ("f", ("a+1", "L"), None),
    "rl.relevance.input_square": ("f", ("a+1", "L"), None),
    "rl.relevance.input_reward": ("f", ("a+1", "L"), None),
    "rl.relevance.reward_mean": ("f", ("a+1",), None),
    "rl.relevance.reward_square": ("f", ("a+1",), None),
    "rl.relevance.weights": ("f", ("L",), lambda z: (0, 1)),
    "rl.relevance.controllable": ("f", ("L",), lambda z: (0, np.inf)),
    "rl.relevance.predictive": ("f", ("L",), lambda z: (0, np.inf)),
    "rl.relevance.scalars": ("f", (2,), lambda z: (0, np.inf)),
    # The coarse-coded value (file version 4 on): C = action slots and D = code length, both
    # 0 when it is off.
    "rl.coarse.theta": ("f", ("C", "D"), None),
    "rl.coarse.previous_phi": ("f", ("D",), None),
    "rl.coarse.scalars": ("f", (2,), lambda z: [(-1, 1), (0, 1)]),  # best reward, has phi
    "rl.coarse.trace": ("f", ("C", "D"), None),  # eligibility traces (file version 5 on)
    "rl.coarse.visits": ("f", ("C", "D"), None),  # pseudo-counts' unit codes (version 6 on)
    "rl.coarse.reward_weights": ("f", ("D",), None),  # the reward potential's (version 7 on)
    "rl.coarse.reward_moments": ("f", (3,), None),
    "rl.coarse.persistence_moments": ("f", (3,), None),  # of r_hat (version 12 on)
    # The lookahead's conjunction model (file version 15 on): B = buckets and E = action slots
    # (and one more, the baseline, with Config.conjunction_baseline) when
    # Config.conjunction_effect > 0 (with the coarse value), both 0 otherwise.
    "rl.conjunctions.theta": ("f", ("B", "E"), None),
    # previous action, has previous, attended, last pair, width
    "rl.scalars": (
        "i",
        (5,),
        lambda z: [(-1, z["a"] - 1), (0, 1), (-1, z["l"] - 1), (-1, z["p"] - 1), (0, z["L"])],
    ),
}


SINCE = {
    name: {
        "rl.coarse.trace": 5,
        "rl.coarse.visits": 6,
        "rl.coarse.reward_weights": 7,
        "rl.coarse.reward_moments": 7,
        "rl.coarse.persistence_moments": 12,
    }.get(name, 4 if name.startswith("rl.coarse.") else 3)
    for name in ARRAYS
    if name.startswith(
        ("rl.relevance.", "rl.cause_n", "rl.cause_c", "rl.context", "rl.previous_f", "rl.coarse.")
    )
} | {"rl.reward_effect": 11, "rl.one_time_reward": 11, "rl.conjunctions.theta": 15}
"""The file version each array first appears in (arrays not named here are in every version)."""
RETIRED_ARRAYS = {
    "rl.relevance.change_moments",
    "rl.relevance.reward_change_moments",
    "rl.relevance.reward_change_mean",
}
"""Arrays of files of versions 9-19 (the reward-predictive test on changes) that this version
neither writes nor reads: allowed in a file, left unread."""
GENERAL_ONLY_ARRAYS = {
    name
    for name in ARRAYS
    if name.startswith(("rl.relevance.", "rl.coarse.", "rl.conjunctions.", "rl.context"))
    or name in ("rl.previous_features", "rl.action_values", "rl.one_time_reward")
}
"""Arrays that the paper's learner, which has none of these parts, has not written since
version 20 (older files hold them, zeros, and they are read and left unused)."""


def parts(n_observations: int, n_actions: int, config: Config) -> dict[str, int]:
    """The sizes of an agent's learner: q primitive inputs (the observation for the general
    learner, none for the paper's), C coarse-value slots and D its code length, E conjunction
    slots and B buckets (each 0 where the part is not made)."""
    general = config.learner == "general"
    q = n_observations if general else 0
    coarse = general and config.coarse_weight > 0 and q > 0
    conjunctions = coarse and config.effect_lookahead > 0 and config.conjunction_effect > 0
    return {
        "q": q,
        "C": n_actions + 1 if coarse else 0,
        "D": CoarseValue.size(q) if coarse else 0,
        "E": n_actions + 2 if conjunctions else 0,  # the slots and the shared baseline
        "B": BUCKETS if conjunctions else 0,
    }


def state_bytes(n_observations: int, n_actions: int, config: Config) -> int:
    """The memory (bytes) an agent's arrays take when made: they are allocated at their caps."""
    sensed = n_observations + n_actions
    inputs = sensed + config.max_features
    z = parts(n_observations, n_actions, config)
    learner = z["q"] + config.max_features
    return (
        4
        * (
            inputs * inputs  # coactivity (float32)
            + config.nucleation_interval * inputs  # pending
            + config.max_features * (inputs + sensed)  # features, footprint
            + learner * 256  # the learner's causes, first allocation
        )
        + 8 * (4 * inputs + 4 * learner + 2 * config.max_features)
        + 8 * (4 * z["C"] + 2) * z["D"]  # the coarse value: weights, traces, visits, codes
        + 8 * z["E"] * z["B"]  # the conjunction model's weights
    )
