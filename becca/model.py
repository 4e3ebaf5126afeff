"""The learner's model: cause-effect transition pairs with their counts (the paper's Algorithm 2,
steps 3.1-3.7).

A pair holds a cause (the action taken and the working memory it was taken in) and an effect
(the feature attended next), with the number of transitions counted in it. The general learner
also keeps, per pair, the value of what follows it and the change of predicted reward its
transitions brought; those arrays stay zero in the paper's learner.
"""

from __future__ import annotations

import numpy as np

INITIAL_CAPACITY = 256

# Per-pair fields (one entry per pair) and their dtypes; saved under these names.
PAIR_FIELDS = {
    "cause_action": np.int64,  # the cause's action index, IDLE (-1) for no action
    "cause_action_weight": np.float64,  # the action's weight in a summed cause (paper)
    "effect": np.int64,  # the effect: index of the attended feature
    "count": np.float64,  # transitions counted in the pair, >= 1
    "value": np.float64,  # the discounted value of what follows (general learner)
    "reward_effect": np.float64,  # the change of r_hat over its transitions (the lookahead)
    "cause_norm": np.float64,  # norm of the weighted, centred cause (general learner's contexts)
    "cause_centre": np.float64,  # sum_i w_i^2 m_i c_i of the cause (general learner's contexts)
}


class CauseEffectModel:
    """The pairs, stored one entry per pair in growing arrays.

    Args:
        n_features: length of a cause's working memory.
        max_pairs: the most pairs; beyond it the least counted pair is replaced.

    ``cause_working_memory`` is (n_features, capacity), one column per pair, so that a
    similarity reads only the rows of the active features.
    """

    def __init__(self, n_features: int, max_pairs: int) -> None:
        self.n_features = int(n_features)
        self.max_pairs = int(max_pairs)
        self.n_pairs = 0
        self.capacity = 0
        self.allocate(INITIAL_CAPACITY)

    def allocate(self, capacity: int) -> None:
        """Grow (or make) the arrays to ``capacity`` pairs, keeping the pairs there are."""
        n = self.n_pairs
        for name, dtype in PAIR_FIELDS.items():
            array = np.zeros(capacity, dtype=dtype)
            if self.capacity:
                array[:n] = getattr(self, name)[:n]
            setattr(self, name, array)
        causes = np.zeros((self.n_features, capacity), dtype=np.float32)
        if self.capacity:
            causes[:, :n] = self.cause_working_memory[:, :n]
        self.cause_working_memory = causes
        self.capacity = capacity

    def add(self, action: int, action_weight: float, cause_wm: np.ndarray, effect: int) -> int:
        """Step 3.7: a new pair for the transition (count 1); returns its index. When the model is
        full the least counted pair makes room."""
        if self.n_pairs < self.max_pairs:
            if self.n_pairs == self.capacity:
                self.allocate(min(2 * self.capacity, self.max_pairs))
            pair = self.n_pairs
            self.n_pairs += 1
        else:
            pair = int(np.argmin(self.count[: self.n_pairs]))
        self.cause_action[pair] = action
        self.cause_action_weight[pair] = action_weight
        self.cause_working_memory[:, pair] = 0.0
        self.cause_working_memory[: cause_wm.size, pair] = cause_wm
        self.effect[pair] = effect
        self.count[pair] = 1.0
        self.value[pair] = 0.0
        self.reward_effect[pair] = 0.0
        return pair

    def candidates(self, action: int, effect: int) -> np.ndarray:
        """Step 3.2-3.3: the pairs a transition may count in, those with its effect and action."""
        n = self.n_pairs
        return ((self.effect[:n] == effect) & (self.cause_action[:n] == action)).nonzero()[0]

    def state_arrays(self) -> dict[str, np.ndarray]:
        n = self.n_pairs
        arrays = {name: getattr(self, name)[:n] for name in PAIR_FIELDS}
        arrays["cause_working_memory"] = self.cause_working_memory[:, :n].T  # a row per pair
        return arrays

    def load_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        n = int(arrays["count"].shape[0])
        if n > self.max_pairs:
            raise ValueError(f"model does not fit: {n} pairs, at most {self.max_pairs}")
        self.n_pairs = 0
        self.capacity = 0
        self.allocate(max(INITIAL_CAPACITY, n))
        for name in PAIR_FIELDS:
            if name in arrays:  # older files lack some (becca.persistence._SINCE says which)
                getattr(self, name)[:n] = arrays[name]
        self.cause_working_memory[:, :n] = np.asarray(arrays["cause_working_memory"]).T
        self.n_pairs = n
