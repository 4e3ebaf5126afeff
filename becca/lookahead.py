"""The general learner's lookahead: what each action is expected to change of the predicted reward.

The paper's planner rates a pair by the reward of its effect (step 5.1). The lookahead rates
an action by the change of reward its transitions brought: r_hat, the reward predicted to
follow a context (the coarse-coded value's reward regression, :mod:`becca.coarse_value`), is
read before and after each transition, and

- each pair keeps its reward effect, the mean change of r_hat over the transitions counted in
  it (rate 1 / count, at least ``EFFECT_RATE``);
- each action keeps its one-time reward, the mean reward it brings beyond what r_hat
  predicted (an energy cost, say; rate ``ONE_TIME_RATE``);
- a linear model over sparse conjunctions of the context's most active inputs
  (:mod:`becca.conjunctions`) learns each action's change of r_hat from holding it, where the
  pairs' contexts sample a conjunction thinly.

An action's effect is the count-weighted mean reward effect of the pairs that predict for it,
with the mean over the pairs at least ``lookahead_similarity`` similar to the context counted
as ``lookahead_pool_count`` transitions of prior, plus ``conjunction_effect`` x the model's
prediction x the share of the context the model's code holds. The choice adds
``effect_lookahead`` x trust (r_hat's R^2 above ``reward_fit_floor``) x (effect x how long a
change of r_hat lasts + the one-time reward). Like the optimism, it steers the choice and is
left out of what is learned. All of it is zero while r_hat is not trusted.
"""

from __future__ import annotations

import numpy as np

from .coarse_value import CoarseValue
from .conjunctions import ConjunctionEffect
from .model import CauseEffectModel

EFFECT_RATE = 0.05
ONE_TIME_RATE = 0.01


class Lookahead:
    """The reward effects' learning and each action's lookahead.

    Args:
        model: the pairs (their ``reward_effect``, ``count`` and ``cause_action``).
        coarse: the coarse-coded value, whose r_hat the lookahead reads.
        n_primitive: the observation inputs the conjunction model codes.
        n_slots: action slots (the actions and one for idling).
        config: :class:`becca.Config`.
    """

    def __init__(
        self, model: CauseEffectModel, coarse: CoarseValue, n_primitive: int, n_slots: int, config
    ) -> None:
        self.model, self.coarse, self.n_slots = model, coarse, n_slots
        c = config
        self.weight = c.effect_lookahead
        self.similarity = c.lookahead_similarity
        self.pool_count = c.lookahead_pool_count
        self.model_weight = c.conjunction_effect
        self.hold = c.conjunction_hold
        self.one_time_reward = np.zeros(n_slots)
        self.conjunctions = (
            ConjunctionEffect(n_primitive, n_slots, baseline=True)
            if c.conjunction_effect > 0
            else None
        )
        self.code: tuple[np.ndarray, np.ndarray] | None = None  # the present context's code
        self.values = np.zeros(n_slots)

    def learn(
        self, previous_phi: np.ndarray, phi: np.ndarray, slot: int, pair: int | None, reward: float
    ) -> None:
        """Learn from the transition just seen: from ``previous_phi`` (the coarse code of the
        context the action in ``slot`` was taken in) to ``phi``, counted in ``pair`` (or none),
        with ``reward``. The conjunction model learns only while r_hat is trusted."""
        before = self.coarse.predicted_reward(previous_phi)
        change = self.coarse.predicted_reward(phi) - before
        if pair is not None:
            rate = max(1.0 / self.model.count[pair], EFFECT_RATE)
            self.model.reward_effect[pair] += rate * (change - self.model.reward_effect[pair])
        self.one_time_reward[slot] += ONE_TIME_RATE * (reward - before - self.one_time_reward[slot])
        if self.conjunctions is not None:
            code, self.code = self.code, None  # the previous context's
            if self.coarse.fit_figures()[0] > 0.0:
                self.code = self.conjunctions.code(phi)
                if code is None:  # the previous context was not coded, or the state was loaded
                    code = self.conjunctions.code(previous_phi)
                self.conjunctions.learn(code, slot, change, self.code, self.hold)

    def of(
        self,
        phi: np.ndarray,
        slot: np.ndarray,
        weight: np.ndarray,
        predicting: np.ndarray,
        total: np.ndarray,
        to_pairs: np.ndarray | None,
    ) -> np.ndarray:
        """Each action's lookahead, (n_slots,), into ``values``. The ``predicting`` pairs, their
        action ``slot`` and count ``weight`` come from the learner's prediction, with ``total``
        their counts per slot; ``to_pairs`` is the context's similarity to every pair (None when
        there are none)."""
        trust, lasting = self.coarse.fit_figures()
        weight_of_all = self.weight * trust
        if weight_of_all == 0.0:
            self.values.fill(0.0)
            return self.values
        if to_pairs is None:
            effect = self._effect_sum(slot, weight, predicting) / np.maximum(total, 1.0)
        else:  # the predicting pairs' mean, the pooled pairs' mean as its prior
            model = self.model
            near = (to_pairs >= self.similarity).nonzero()[0]
            near_slot, near_weight = model.cause_action[near] + 1, model.count[near]
            near_total = np.bincount(near_slot, weights=near_weight, minlength=total.size)
            pooled = self._effect_sum(near_slot, near_weight, near) / np.maximum(near_total, 1.0)
            effect_sum = self._effect_sum(slot, weight, predicting)
            effect = (effect_sum + self.pool_count * pooled) / (total + self.pool_count)
        if self.conjunctions is not None:
            if self.code is None:  # the first step, before any learning
                self.code = self.conjunctions.code(phi)
            model_weight = self.model_weight * self.conjunctions.coverage(phi)
            effect += model_weight * self.conjunctions.predict(self.code)
        self.values[:] = weight_of_all * (effect * lasting + self.one_time_reward)
        return self.values

    def _effect_sum(self, slot: np.ndarray, weight: np.ndarray, pairs: np.ndarray) -> np.ndarray:
        """Per action slot, the ``weight``-weighted sum of the ``pairs``' reward effects."""
        effect = weight * self.model.reward_effect[pairs]
        return np.bincount(slot, weights=effect, minlength=self.n_slots)
