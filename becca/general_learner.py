"""The general learner: the default composition of Algorithm 2 (``Config()``).

=========  ======================================================  ==========================
paper      step                                                    here
=========  ======================================================  ==========================
(3.0)      which inputs matter: relevance weights of the contexts  :class:`becca.contexts.
                                                                   RelevantContexts`
1          attended feature = max(relevance-weighted activity)     :meth:`attend`
2          decay working memory, add every attendable feature      :meth:`update_working_memory`
3.1-3.7    count the transition in the nearest pair with its        :meth:`update_model`
           action and effect, or add a new pair
(4.0)      code the context for the coarse-coded value and learn   :meth:`learn_coarse`
           r_hat and the lookahead
4-5.1      each action's value: its predicting pairs' values, the  :meth:`predict_values`
           coarse value, the optimism bonus and the lookahead
5.2        the action with the highest value                       :meth:`greedy`
5.3        random exploration on a fraction alpha of steps         :meth:`explore`
(5.2+)     learn the values by temporal differences                :meth:`update_values`
6          update the reward map                                   :meth:`update_reward_map`
=========  ======================================================  ==========================

What each part does and why, with what it was measured against: docs/design.md, "The
learner". The parts are made once, here; ``coarse_weight=0`` leaves out the coarse-coded
value (and with it the lookahead and the optimism's pseudo-counts), ``effect_lookahead=0``
the lookahead, ``conjunction_effect=0`` its conjunction model.
"""

from __future__ import annotations

import numpy as np

from .coarse_value import CoarseValue
from .contexts import RelevantContexts
from .learner import Learner
from .lookahead import Lookahead

REWARD_POTENTIAL_RATE = 0.05
"""Normalized step size of the reward regression r_hat (:mod:`becca.coarse_value`)."""


class GeneralLearner(Learner):
    """Relevance-weighted contexts, learned values, a coarse-coded value, a lookahead, optimism."""

    idle_action = True  # "no action" is a choice, which costs nothing where moving costs energy

    def __init__(self, n_features, n_actions, config, rng) -> None:
        super().__init__(n_features, n_actions, config, rng)
        slots = self.n_actions + 1  # by action index + 1, IDLE first
        self.contexts = RelevantContexts(self.model, slots, config)
        self.previous_features = np.zeros(self.n_features)
        self.action_values = np.zeros(slots)
        self.coarse: CoarseValue | None = None  # made by set_primitive
        self.lookahead: Lookahead | None = None
        self._phi = self._previous_phi = None
        self._unit: np.ndarray | None = None  # this step's unit coarse code (pseudo-counts)
        self._near = np.zeros(slots)  # per slot, the counts of its pairs near the context
        self._bonus = np.zeros(slots)  # the part of action_values that is optimism
        self._lookahead = np.zeros(slots)  # the part that is the lookahead
        self._pair_weight = np.zeros(slots)  # per slot, the counts of its predicting pairs
        # The context's similarity to every pair (predict_values), which the next step's model
        # update needs again: its cause is this context. None once used, or when stale.
        self._context_to_pairs: np.ndarray | None = None
        self._tested = 0

    @property
    def context_weights(self) -> np.ndarray:
        return self.contexts.weights

    @property
    def relevance(self):
        return self.contexts.relevance

    @property
    def conjunctions(self):
        return None if self.lookahead is None else self.lookahead.conjunctions

    def set_primitive(self, n_primitive: int) -> None:
        """Tell the learner that its first ``n_primitive`` inputs are observation elements: the
        coarse-coded value and the lookahead's conjunction model code them."""
        super().set_primitive(n_primitive)
        self.contexts.n_primitive = self.n_primitive
        # The inputs the relevance tests read: all, or the observation's where created features
        # weigh nothing in the contexts (their tests would change no weight).
        self._tested = self.n_primitive if self.config.feature_context_weight == 0 else 0
        c = self.config
        if c.coarse_weight > 0 and self.n_primitive > 0:
            self.coarse = CoarseValue(
                self.n_primitive,
                self.n_actions + 1,
                c.coarse_rate,
                c.discount,
                trace=c.coarse_trace,
                potential=c.reward_potential,
                potential_rate=REWARD_POTENTIAL_RATE,
                fit_reward=c.effect_lookahead > 0,
                persistence="learned",
                fit_floor=c.reward_fit_floor,
            )
            if c.effect_lookahead > 0:
                self.lookahead = Lookahead(
                    self.model, self.coarse, self.n_primitive, self.n_actions + 1, c
                )

    def step(
        self, features: np.ndarray, reward: float, attendable: np.ndarray | None = None
    ) -> int:
        """Take the feature activity (length <= n_features, in [0, 1]) and reward; return an action
        index. ``attendable`` (bool, same length as ``features``) excludes features from attention."""
        f, salient = self._features(features, attendable)
        if self.has_previous:
            self.update_relevance(f, reward)
        self.attended = self.attend(salient * (self.contexts.weights[: self.width] + 1e-3))
        self.update_working_memory(self.attended, salient)
        self.last_pair = None
        if self.has_previous and self.attended is not None:
            self.last_pair = self.update_model(
                self.previous_action, self.previous_working_memory, self.attended
            )
        if self.coarse is not None:
            self.learn_coarse(reward)
        self.action_values = self.predict_values()
        action = self.explore(self.greedy(self.action_values))
        self.update_values(reward, action)
        self.update_reward_map(f, reward)
        self.previous_features[: self.width] = f
        self._remember(action)
        return action

    def update_relevance(self, f: np.ndarray, reward: float) -> None:
        """Step 3.0: test each input's relevance on the transition just seen: the observation
        elements', and the created features' where they count in the contexts
        (``feature_context_weight`` > 0)."""
        tested = f[: self._tested] if self._tested else f
        previous = self.previous_features[: tested.size]
        if self.contexts.update(previous, tested, self.previous_action + 1, reward):
            self._context_to_pairs = None  # the pairs were measured again

    def update_working_memory(self, attended: int | None, salient: np.ndarray) -> None:
        """Step 2: decay working memory and add the activity of every attendable feature (the
        larger of trace and activity), so working memory holds conjunctions no single feature
        carries."""
        w = self.decay_working_memory(salient.size)
        np.maximum(w, salient, out=w)

    def update_model(self, action: int, working_memory: np.ndarray, effect: int) -> int:
        """Steps 3.1-3.7: the nearest pair with this effect and this action counts the transition
        when its weighted cause is ``similarity_threshold`` similar; otherwise the transition is
        a new pair, which keeps its raw working memory."""
        model = self.model
        context = working_memory[: self.width]
        matches = model.candidates(action, effect)
        if matches.size:
            known, self._context_to_pairs = self._context_to_pairs, None  # used once at most
            if known is not None and known.size == model.n_pairs:
                similarity = known[matches]
            else:
                similarity = self.contexts.similarity(context, matches)
            best = int(similarity.argmax())
            if similarity[best] >= self.config.similarity_threshold:
                pair = int(matches[best])
                model.count[pair] += 1
                return pair
        pair = model.add(action, 0.0, context, effect)
        self.contexts.added(pair)
        return pair

    def learn_coarse(self, reward: float) -> None:
        """Code the present context for the coarse-coded value, and learn r_hat, how long it
        lasts, and the lookahead from the transition into it."""
        coarse = self.coarse
        coarse.see_reward(reward)
        self._phi = coarse.code(self.working_memory, self.contexts.weights)
        if self._previous_phi is not None:
            coarse.learn_reward(self._previous_phi, reward)
            coarse.learn_persistence(self._previous_phi, self._phi)
            if self.lookahead is not None:
                slot = self.previous_action + 1
                self.lookahead.learn(self._previous_phi, self._phi, slot, self.last_pair, reward)

    def predict_values(self) -> np.ndarray:
        """Steps 4-5.1: the value of each action in the present context, (n_actions + 1,) by
        index + 1. A pair predicts for its action when its cause is at least
        ``similarity_threshold`` similar to the context; an action's value is its predicting
        pairs' count-weighted mean value, blended with the coarse value (:meth:`_coarse_values`)
        or ``unknown_value`` where none predicts without it, plus the lookahead."""
        values = np.empty(self.n_actions + 1)
        values.fill(self.config.unknown_value)  # np.full's overhead is a microsecond
        if self.model.n_pairs == 0:
            self._near[:] = 0.0
            return self._values_of(np.zeros(0, dtype=np.int64), values)
        similarity = self.contexts.similarity(self.working_memory[: self.width])
        self._context_to_pairs = similarity
        predicting = (similarity >= self.config.similarity_threshold).nonzero()[0]
        if self.coarse is not None:
            self._near = self._near_counts(similarity)
        return self._values_of(predicting, values)

    def _values_of(self, predicting: np.ndarray, values: np.ndarray) -> np.ndarray:
        """Each action's value from the ``predicting`` pairs into ``values`` (which holds
        ``unknown_value``), with the coarse value and the lookahead where they are on."""
        model = self.model
        slot = model.cause_action[predicting] + 1
        weight = model.count[predicting]
        total = np.bincount(slot, weights=weight, minlength=self.n_actions + 1)
        self._pair_weight = total
        weighted = np.bincount(
            slot, weights=weight * model.value[predicting], minlength=self.n_actions + 1
        )
        if self.coarse is None:
            known = total > 0
            values[known] = weighted[known] / total[known]
            return values
        self._coarse_values(total, weighted, values)
        if self.lookahead is not None:
            self._lookahead = self.lookahead.of(
                self._phi, slot, weight, predicting, total, self._context_to_pairs
            )
            values += self._lookahead
        return values

    def _coarse_values(
        self, total: np.ndarray, weighted: np.ndarray, values: np.ndarray
    ) -> np.ndarray:
        """Each action's value with the coarse-coded value, into ``values``: (sum count v + k
        q(a)) / (sum count + k), k = ``coarse_weight``, plus the optimism bonus unknown_value /
        (1 + n(a)), n(a) the larger of the counts of the action's pairs near the context and its
        pseudo-count in the coarse code (:meth:`becca.coarse_value.CoarseValue.counts`). The
        bonus is kept in ``_bonus`` so that learning can leave it out."""
        q = self.coarse.values(self._phi)
        k = self.config.coarse_weight
        self._unit = self.coarse.unit_code(self._phi)
        near = np.maximum(self._near, self.coarse.counts(self._unit))
        self._bonus[:] = self.config.unknown_value / (1.0 + near)
        values[:] = (weighted + k * q) / (total + k) + self._bonus
        return values

    def _near_counts(self, similarity: np.ndarray) -> np.ndarray:
        """Per action slot, the counts of its pairs near the context, each times a kernel of its
        similarity: 1 at or above ``similarity_threshold``, falling linearly to 0 at
        ``kernel_floor``."""
        c, model = self.config, self.model
        floor, top = c.kernel_floor, c.similarity_threshold
        near = (similarity > floor).nonzero()[0]  # the kernel is 0 for the others
        kernel = np.minimum((similarity[near] - floor) / max(top - floor, 1e-9), 1.0)
        weight = model.count[near] * kernel
        return np.bincount(
            model.cause_action[near] + 1, weights=weight, minlength=self.n_actions + 1
        )

    def greedy(self, action_values: np.ndarray) -> int:
        """Step 5.2: the action with the highest value (ties broken at random), IDLE included."""
        values = action_values.tolist()
        best = max(values) - 1e-12
        ties = [i for i, value in enumerate(values) if value >= best]  # a few actions: no array
        choice = ties[0] if len(ties) == 1 else int(self.rng.choice(ties))
        return choice - 1

    def update_values(self, reward: float, action: int) -> None:
        """Learn the values of the last step by temporal differences, from the estimates of this
        one (the action values without the optimism and the lookahead, which steer only): the
        pair just counted toward reward + discount x the chosen action's estimate where pairs
        predict for it (the highest elsewhere), the coarse value toward reward + discount x the
        highest estimate."""
        estimates = self.action_values - self._bonus - self._lookahead
        if self.last_pair is not None:
            slot = action + 1
            known = self._pair_weight[slot] > 0
            following = float(estimates[slot]) if known else max(estimates.tolist())
            self.update_value(self.last_pair, reward, following)
        if self.coarse is not None:
            if self._previous_phi is not None:
                target = reward + self.config.discount * max(estimates.tolist())
                self.coarse.update(self._previous_phi, self.previous_action + 1, target)
            self._previous_phi = self._phi
            self.coarse.visit(self._unit, action + 1)

    def update_value(self, pair: int, reward: float, following: float) -> None:
        """Temporal-difference update of ``pair``'s value toward reward + discount x
        ``following`` (its first transition sets it)."""
        target = reward + self.config.discount * following
        model = self.model
        if model.count[pair] == 1.0:
            model.value[pair] = target
        else:
            model.value[pair] += self.config.value_rate * (target - model.value[pair])

    # --- Saving -----------------------------------------------------------------------------------

    def state_arrays(self) -> dict[str, np.ndarray]:
        arrays = super().state_arrays()
        arrays.update(self.contexts.state_arrays())
        arrays.update(previous_features=self.previous_features, action_values=self.action_values)
        coarse, n_slots = self.coarse, self.n_actions + 1
        empty = np.zeros((0, 0))
        arrays.update(
            {
                "coarse.theta": coarse.theta if coarse else empty,
                "coarse.trace": coarse.trace if coarse else empty,
                "coarse.visits": coarse.visits if coarse else empty,
                "coarse.previous_phi": (
                    self._previous_phi
                    if coarse and self._previous_phi is not None
                    else np.zeros(coarse.theta.shape[1] if coarse else 0)
                ),
                "coarse.reward_weights": coarse.reward_weights if coarse else np.zeros(0),
                "coarse.reward_moments": coarse.reward_moments if coarse else np.zeros(3),
                "coarse.persistence_moments": (
                    coarse.persistence_moments if coarse else np.zeros(3)
                ),
                "coarse.scalars": np.array(
                    [coarse.best_reward if coarse else 0.0, float(self._previous_phi is not None)]
                ),
                "one_time_reward": (
                    self.lookahead.one_time_reward if self.lookahead else np.zeros(n_slots)
                ),
                "conjunctions.theta": (
                    self.conjunctions.theta if self.conjunctions is not None else empty
                ),
            }
        )
        return arrays

    def load_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        super().load_arrays(arrays)
        self._context_to_pairs = None
        self.contexts.load_arrays(arrays)
        self.previous_features = np.array(arrays["previous_features"], dtype=np.float64)
        self.action_values = np.array(arrays["action_values"], dtype=np.float64)
        if self.lookahead is not None:
            self.lookahead.code = None
            _restore(self.lookahead, "one_time_reward", arrays, "one_time_reward")
            if self.conjunctions is not None:
                _restore(self.conjunctions, "theta", arrays, "conjunctions.theta")
        coarse = self.coarse
        if coarse is not None:
            for name in ("theta", "trace", "visits", "reward_weights", "reward_moments"):
                _restore(coarse, name, arrays, f"coarse.{name}")
            _restore(coarse, "persistence_moments", arrays, "coarse.persistence_moments")
            coarse.best_reward, has_phi = (float(v) for v in arrays["coarse.scalars"])
            self._previous_phi = (
                np.array(arrays["coarse.previous_phi"], dtype=np.float64) if has_phi else None
            )


def _restore(part, name: str, arrays: dict[str, np.ndarray], key: str) -> None:
    """Set ``part.name`` to a float copy of ``arrays[key]``; an array older files lack keeps
    its initial value (becca.persistence._SINCE says which)."""
    if key in arrays:
        setattr(part, name, np.array(arrays[key], dtype=np.float64))
