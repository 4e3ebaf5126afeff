"""The general learner's contexts: working memory weighted by what matters.

A context (the cause of a pair, and what predictions are matched against) is the working
memory with each input weighted by its relevance (:mod:`becca.relevance`), compared about
each input's mean and with a constant element of weight ``Config.context_bias``: the cosine

    sim(x, c) = (sum_i w_i^2 (x_i - m_i)(c_i - m_i) + bias^2) / (|x|_w |c|_w)

so inputs that never matter drop out of every similarity, and views that are all alike in
raw values (images with their complements) are told apart by their deviations. Pairs keep
their raw working memory and are measured again whenever the weights change, so what was
learned follows as relevance is found. A step reads only the rows of the weighted inputs.
"""

from __future__ import annotations

import numpy as np

from .model import CauseEffectModel
from .relevance import Relevance


class RelevantContexts:
    """Relevance weights, the context centre, and similarities of a context to the pairs.

    Args:
        model: the pairs whose causes are compared.
        n_slots: action slots (the actions and one for idling), for the relevance tests.
        config: :class:`becca.Config` (``relevance_*``, ``context_bias``,
            ``feature_context_weight``).
    """

    def __init__(self, model: CauseEffectModel, n_slots: int, config) -> None:
        c = config
        n = model.n_features
        self.model = model
        self.relevance = Relevance(
            n, n_slots, c.relevance_z, c.relevance_rate, c.relevance_interval
        )
        self.bias2 = c.context_bias**2
        self.feature_weight = c.feature_context_weight
        self.n_primitive = 0  # the first inputs are observation elements (set by the learner)
        self.weights = np.zeros(n)
        self.centre = np.zeros(n)
        self._centre_spread = 0.0
        self._capacity = -1
        self.copy_weighted_rows()

    def update(self, previous: np.ndarray, current: np.ndarray, slot: int, reward: float) -> bool:
        """Test each input's relevance on the transition just seen (features ``previous``, the
        action ``slot`` taken, features ``current`` and the reward); when the weights are
        recomputed, every pair's cause is measured again under them, and this returns True."""
        relevance = self.relevance
        relevance.update(previous, current, slot, reward)
        if relevance.steps % relevance.interval:
            return False
        self.weights[:] = relevance.weights
        self.weights[self.n_primitive :] *= self.feature_weight
        self.centre[:] = relevance.mean
        self.refresh()
        return True

    def similarity(self, context: np.ndarray, pairs: np.ndarray | None = None) -> np.ndarray:
        """Cosine of the weighted ``context`` (a raw working memory) with each pair's weighted
        cause (all pairs, or those in ``pairs``), both about the centre and with the bias
        element. The sum splits into a part over the weighted inputs and per-pair terms cached
        by :meth:`measure`."""
        x = context[self.weighted_rows]
        weighted = self._weights2 * x
        across = float(weighted @ self._centre_rows)  # sum w^2 x m
        spread = self._centre_spread  # sum w^2 m^2
        norm = np.sqrt(max(float(weighted @ x) - 2.0 * across + spread, 0.0) + self.bias2)
        columns = slice(0, self.model.n_pairs) if pairs is None else pairs
        causes = self.weighted_causes[:, columns]
        dot = (weighted.astype(np.float32) @ causes).astype(np.float64)
        dot += spread - across - self.model.cause_centre[columns] + self.bias2
        return dot / (norm * self.model.cause_norm[columns])

    def copy_weighted_rows(self) -> None:
        """Copy the causes' rows of the weighted inputs into ``weighted_causes``, one contiguous
        row each, with those inputs' squared weights and centre."""
        model = self.model
        rows = np.flatnonzero(self.weights)
        self.weighted_rows = rows
        self._weights2 = self.weights[rows] ** 2
        self._centre_rows = self.centre[rows]
        self.weighted_causes = np.zeros((rows.size, model.capacity), dtype=np.float32)
        self.weighted_causes[:, : model.n_pairs] = model.cause_working_memory[rows, : model.n_pairs]
        self._capacity = model.capacity

    def added(self, pair: int) -> None:
        """Take in the pair just made (or replaced) at index ``pair``, and measure it."""
        if self._capacity != self.model.capacity:  # the model grew
            self.copy_weighted_rows()
        self.weighted_causes[:, pair] = self.model.cause_working_memory[self.weighted_rows, pair]
        self.measure(np.array([pair]))

    def measure(self, pairs: slice | np.ndarray) -> None:
        """Cache, for ``pairs``, sum w^2 m c (``cause_centre``) and the norm of the weighted,
        centred cause with the bias element (``cause_norm``)."""
        model = self.model
        weights2 = self._weights2.astype(np.float32)
        causes = self.weighted_causes[:, pairs]
        centre = weights2 * self._centre_rows.astype(np.float32)
        model.cause_centre[pairs] = centre @ causes
        square = weights2 @ (causes * causes)
        norm2 = square - 2.0 * model.cause_centre[pairs] + self._centre_spread
        model.cause_norm[pairs] = np.sqrt(np.maximum(norm2, 0.0) + self.bias2)

    def refresh(self) -> None:
        """Measure every pair's cause again under the current weights and centre."""
        self.copy_weighted_rows()
        self._centre_spread = self._spread()
        if self.model.n_pairs:
            self.measure(slice(0, self.model.n_pairs))

    def _spread(self) -> float:
        """sum_i w_i^2 m_i^2 over the weighted inputs (the same sum however it is reached)."""
        return float(self._weights2 @ self._centre_rows**2)

    def state_arrays(self) -> dict[str, np.ndarray]:
        arrays = {"context_weights": self.weights, "context_center": self.centre}
        arrays.update({f"relevance.{k}": v for k, v in self.relevance.state_arrays().items()})
        return arrays

    def load_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        self.weights = np.array(arrays["context_weights"], dtype=np.float64)
        self.centre = np.array(arrays["context_center"], dtype=np.float64)
        self.relevance.load_arrays(
            {k[10:]: v for k, v in arrays.items() if k.startswith("relevance.")}
        )
        self.copy_weighted_rows()
        self._centre_spread = self._spread()
